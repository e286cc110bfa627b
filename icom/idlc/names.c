/* icom's idlc plugin: scoped names, the C++ spelling of IDL types and of literal values. */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "generator.h"

void icom_error(icom_gen_t* gen, const void* node, const char* fmt, ...) {
  char message[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(message, sizeof message, fmt, ap);
  va_end(ap);
  idl_error(gen->pstate, idl_location(node), "error: %s", message);
  gen->errors++;
}

static size_t module_chain(const void* node, const void** chain, size_t max) {
  size_t n = 0;
  for (const void* p = idl_parent(node); p != NULL; p = idl_parent(p))
    if (idl_is_module(p) && n < max) chain[n++] = p;
  return n;
}

bool icom_check_name(icom_gen_t* gen, const void* node) {
  static const char* const keywords[] = {
      "alignas",     "alignof",   "and",        "and_eq",    "asm",      "auto",         "bitand",
      "bitor",       "bool",      "break",      "case",      "catch",    "char",         "char8_t",
      "char16_t",    "char32_t",  "class",      "compl",     "concept",  "const",        "consteval",
      "constexpr",   "constinit", "const_cast", "continue",  "co_await", "co_return",    "co_yield",
      "decltype",    "default",   "delete",     "do",        "double",   "dynamic_cast", "else",
      "enum",        "explicit",  "export",     "extern",    "false",    "float",        "for",
      "friend",      "goto",      "if",         "inline",    "int",      "long",         "mutable",
      "namespace",   "new",       "noexcept",   "not",       "not_eq",   "nullptr",      "operator",
      "or",          "or_eq",     "private",    "protected", "public",   "register",     "reinterpret_cast",
      "requires",    "return",    "short",      "signed",    "sizeof",   "static",       "static_assert",
      "static_cast", "struct",    "switch",     "template",  "this",     "thread_local", "throw",
      "true",        "try",       "typedef",    "typeid",    "typename", "union",        "unsigned",
      "using",       "virtual",   "void",       "volatile",  "wchar_t",  "while",        "xor",
      "xor_eq",      "std",       "icom"};
  const char* name = idl_identifier(node);
  for (size_t i = 0; i < sizeof keywords / sizeof keywords[0]; i++) {
    if (strcmp(name, keywords[i]) == 0) {
      icom_error(gen, node,
                 "'%s' cannot be a name in C++ (a keyword, or a namespace the generated code uses)", name);
      return false;
    }
  }
  return true;
}

void icom_print_scoped(FILE* out, const void* node, const char* sep) {
  const void* chain[32];
  size_t n = module_chain(node, chain, 32);
  while (n-- > 0) fprintf(out, "%s%s", idl_identifier(chain[n]), sep);
  fputs(idl_identifier(node), out);
}

bool icom_is_ros2_scope(const void* node) {
  const void* chain[32];
  size_t n = module_chain(node, chain, 32);
  if (n != 2) return false;
  const char* inner = idl_identifier(chain[0]);
  return strcmp(inner, "msg") == 0 || strcmp(inner, "srv") == 0;
}

void icom_print_ros2_name(FILE* out, const void* node) {
  const void* chain[32];
  size_t n = module_chain(node, chain, 32);
  if (n != 2) return;
  fprintf(out, "%s::%s::dds_::%s_", idl_identifier(chain[1]), idl_identifier(chain[0]), idl_identifier(node));
}

/* Appends the declarator's array dimensions (outermost first). */
static bool add_dims(icom_gen_t* gen, const void* where, const void* declarator, icom_resolved_t* out) {
  if (declarator == NULL) return true;
  const idl_literal_t* dim;
  IDL_FOREACH(dim, (const idl_literal_t*)((const idl_declarator_t*)declarator)->const_expr) {
    if (out->ndims == ICOM_IDLC_MAX_DIMS) {
      icom_error(gen, where, "more than %d array dimensions", ICOM_IDLC_MAX_DIMS);
      return false;
    }
    out->dims[out->ndims++] = dim->value.uint32;
  }
  return true;
}

/* Follows typedefs: `typedef T A[3]; A x[2];` is T x[2][3]. */
static const void* strip_aliases(icom_gen_t* gen, const void* where, const void* t, icom_resolved_t* out,
                                 bool arrays_allowed, const char* context) {
  while (t != NULL && idl_is_alias(t)) {
    if (idl_is_array(t) && !arrays_allowed) {
      icom_error(gen, where,
                 "%s of arrays is not supported (collections nest once: an array or a sequence "
                 "of a primitive, a string, an enum or a struct)",
                 context);
      return NULL;
    }
    if (!add_dims(gen, where, t, out)) return NULL;
    t = ((const idl_typedef_t*)idl_parent(t))->type_spec;
  }
  return t;
}

static bool check_base(icom_gen_t* gen, const void* where, const void* t) {
  if (idl_is_struct(t) || idl_is_enum(t)) return true;
  if (idl_is_union(t)) {
    icom_error(gen, where,
               "union members are not supported (icom carries structs, enums, strings, sequences "
               "and arrays)");
    return false;
  }
  if (idl_is_bitmask(t)) {
    icom_error(gen, where, "bitmask types are not supported");
    return false;
  }
  if (idl_is_forward(t)) {
    icom_error(gen, where, "forward-declared types are not supported");
    return false;
  }
  switch (idl_type(t)) {
    case IDL_BOOL:
    case IDL_CHAR:
    case IDL_OCTET:
    case IDL_INT8:
    case IDL_UINT8:
    case IDL_SHORT:
    case IDL_USHORT:
    case IDL_INT16:
    case IDL_UINT16:
    case IDL_LONG:
    case IDL_ULONG:
    case IDL_INT32:
    case IDL_UINT32:
    case IDL_LLONG:
    case IDL_ULLONG:
    case IDL_INT64:
    case IDL_UINT64:
    case IDL_FLOAT:
    case IDL_DOUBLE:
    case IDL_STRING: return true;
    case IDL_WSTRING:
    case IDL_WCHAR:
      icom_error(gen, where, "wstring and wchar are not supported (no common wire form with ROS 2)");
      return false;
    case IDL_LDOUBLE: icom_error(gen, where, "long double is not supported"); return false;
    default: icom_error(gen, where, "type '%s' is not supported", idl_construct(t)); return false;
  }
}

bool icom_resolve(icom_gen_t* gen, const void* where, const void* type_spec, const void* declarator,
                  icom_resolved_t* out) {
  memset(out, 0, sizeof *out);
  if (!add_dims(gen, where, declarator, out)) return false;
  const void* t = strip_aliases(gen, where, type_spec, out, true, "");
  if (t == NULL) return false;
  if (idl_is_sequence(t)) {
    if (out->ndims > 0) {
      icom_error(gen, where,
                 "arrays of sequences are not supported (collections nest once: an array or a "
                 "sequence of a primitive, a string, an enum or a struct)");
      return false;
    }
    const idl_sequence_t* seq = t;
    out->sequence = true;
    out->sequence_bound = seq->maximum;
    t = strip_aliases(gen, where, seq->type_spec, out, false, "a sequence");
    if (t == NULL) return false;
    if (idl_is_sequence(t)) {
      icom_error(gen, where,
                 "sequences of sequences are not supported (collections nest once: an array or a "
                 "sequence of a primitive, a string, an enum or a struct)");
      return false;
    }
  }
  if (!check_base(gen, where, t)) return false;
  if (idl_is_string(t)) out->string_bound = ((const idl_string_t*)t)->maximum;
  out->base = t;
  return true;
}

void icom_print_element_type(FILE* out, const void* t) {
  if (idl_is_struct(t) || idl_is_enum(t)) {
    fputs("::", out);
    icom_print_scoped(out, t, "::");
    return;
  }
  const char* s = "void";
  switch (idl_type(t)) {
    case IDL_BOOL: s = "bool"; break;
    case IDL_CHAR: s = "char"; break;
    case IDL_OCTET:
    case IDL_UINT8: s = "std::uint8_t"; break;
    case IDL_INT8: s = "std::int8_t"; break;
    case IDL_SHORT:
    case IDL_INT16: s = "std::int16_t"; break;
    case IDL_USHORT:
    case IDL_UINT16: s = "std::uint16_t"; break;
    case IDL_LONG:
    case IDL_INT32: s = "std::int32_t"; break;
    case IDL_ULONG:
    case IDL_UINT32: s = "std::uint32_t"; break;
    case IDL_LLONG:
    case IDL_INT64: s = "std::int64_t"; break;
    case IDL_ULLONG:
    case IDL_UINT64: s = "std::uint64_t"; break;
    case IDL_FLOAT: s = "float"; break;
    case IDL_DOUBLE: s = "double"; break;
    case IDL_STRING: s = "std::string"; break;
    default: break;
  }
  fputs(s, out);
}

void icom_print_cpp_type(FILE* out, const icom_resolved_t* type) {
  if (type->sequence) {
    fputs("std::vector<", out);
    icom_print_element_type(out, type->base);
    fputs(">", out);
    return;
  }
  for (size_t i = 0; i < type->ndims; i++) fputs("std::array<", out);
  icom_print_element_type(out, type->base);
  for (size_t i = type->ndims; i-- > 0;) fprintf(out, ", %" PRIu32 ">", type->dims[i]);
}

/* ---- values ----------------------------------------------------------------------------- */

typedef struct number {
  enum { NUM_SIGNED, NUM_UNSIGNED, NUM_FLOAT, NUM_BOOL, NUM_STRING, NUM_CHAR, NUM_NONE } kind;
  int64_t i;
  uint64_t u;
  double d;
  const char* s;
} number_t;

static number_t read_literal(const idl_literal_t* lit) {
  number_t n;
  memset(&n, 0, sizeof n);
  n.kind = NUM_NONE;
  switch (idl_type(lit)) {
    case IDL_BOOL:
      n.kind = NUM_BOOL;
      n.u = lit->value.bln;
      break;
    case IDL_CHAR:
      n.kind = NUM_CHAR;
      n.i = lit->value.chr;
      break;
    case IDL_OCTET:
    case IDL_UINT8:
      n.kind = NUM_UNSIGNED;
      n.u = lit->value.uint8;
      break;
    case IDL_INT8:
      n.kind = NUM_SIGNED;
      n.i = lit->value.int8;
      break;
    case IDL_SHORT:
    case IDL_INT16:
      n.kind = NUM_SIGNED;
      n.i = lit->value.int16;
      break;
    case IDL_USHORT:
    case IDL_UINT16:
      n.kind = NUM_UNSIGNED;
      n.u = lit->value.uint16;
      break;
    case IDL_LONG:
    case IDL_INT32:
      n.kind = NUM_SIGNED;
      n.i = lit->value.int32;
      break;
    case IDL_ULONG:
    case IDL_UINT32:
      n.kind = NUM_UNSIGNED;
      n.u = lit->value.uint32;
      break;
    case IDL_LLONG:
    case IDL_INT64:
      n.kind = NUM_SIGNED;
      n.i = lit->value.int64;
      break;
    case IDL_ULLONG:
    case IDL_UINT64:
      n.kind = NUM_UNSIGNED;
      n.u = lit->value.uint64;
      break;
    case IDL_FLOAT:
      n.kind = NUM_FLOAT;
      n.d = (double)lit->value.flt;
      break;
    case IDL_DOUBLE:
      n.kind = NUM_FLOAT;
      n.d = lit->value.dbl;
      break;
    case IDL_STRING:
      n.kind = NUM_STRING;
      n.s = lit->value.str;
      break;
    default: break;
  }
  if (n.kind == NUM_SIGNED) n.u = (uint64_t)n.i;
  if (n.kind == NUM_UNSIGNED) n.i = (int64_t)n.u;
  return n;
}

static void print_double(FILE* out, double d, bool is_float) {
  char buf[64];
  snprintf(buf, sizeof buf, is_float ? "%.9g" : "%.17g", d);
  for (int precision = 1; precision <= 17; precision++) { /* the shortest form that reads back */
    char shorter[64];
    snprintf(shorter, sizeof shorter, "%.*g", precision, d);
    double back = strtod(shorter, NULL);
    if (is_float ? (float)back == (float)d : back == d) {
      memcpy(buf, shorter, sizeof buf);
      break;
    }
  }
  fputs(buf, out);
  if (strpbrk(buf, ".eEn") == NULL) fputs(".0", out);
  if (is_float) fputs("F", out);
}

static void print_char(FILE* out, int c, char quote) {
  if (c == quote || c == '\\')
    fprintf(out, "\\%c", c);
  else if (c >= 0x20 && c < 0x7f)
    fputc(c, out);
  else
    fprintf(out, "\\%03o", (unsigned)(unsigned char)c);
}

bool icom_print_value(icom_gen_t* gen, FILE* out, const void* where, const void* base, const void* literal) {
  if (idl_is_enum(base)) {
    if (!idl_is_enumerator(literal)) {
      icom_error(gen, where, "an enum value must name one of its enumerators");
      return false;
    }
    icom_print_element_type(out, base);
    fprintf(out, "::%s", idl_identifier(literal));
    return true;
  }
  if (!idl_is_literal(literal)) {
    icom_error(gen, where, "this value cannot be written in C++");
    return false;
  }
  number_t n = read_literal(literal);
  idl_type_t type = idl_type(base);
  if (n.kind == NUM_NONE) {
    icom_error(gen, where, "a literal of this type is not supported");
    return false;
  }
  if (type == IDL_STRING) {
    if (n.kind != NUM_STRING) {
      icom_error(gen, where, "a string needs a string literal");
      return false;
    }
    fputc('"', out);
    for (const char* c = n.s; *c; c++) print_char(out, *c, '"');
    fputc('"', out);
    return true;
  }
  if (n.kind == NUM_STRING) {
    icom_error(gen, where, "a string literal for a member that is not a string");
    return false;
  }
  switch (type) {
    case IDL_BOOL: fputs((n.kind == NUM_FLOAT ? n.d != 0.0 : n.u != 0) ? "true" : "false", out); return true;
    case IDL_CHAR:
      fputc('\'', out);
      print_char(out, (int)n.i, '\'');
      fputc('\'', out);
      return true;
    case IDL_FLOAT:
    case IDL_DOUBLE:
      print_double(out,
                   n.kind == NUM_FLOAT    ? n.d
                   : n.kind == NUM_SIGNED ? (double)n.i
                                          : (double)n.u,
                   type == IDL_FLOAT);
      return true;
    default: break;
  }
  if (n.kind == NUM_FLOAT) {
    if (n.d != floor(n.d)) {
      icom_error(gen, where, "a floating-point value for an integer member");
      return false;
    }
    n.i = (int64_t)n.d;
    n.u = (uint64_t)n.i;
    n.kind = NUM_SIGNED;
  }
  bool is_unsigned = (type & IDL_UNSIGNED) != 0;
  bool wide = type == IDL_LLONG || type == IDL_ULLONG || type == IDL_INT64 || type == IDL_UINT64;
  if (is_unsigned) {
    if (n.kind == NUM_SIGNED && n.i < 0) {
      icom_error(gen, where, "a negative value for an unsigned member");
      return false;
    }
    fprintf(out, "%" PRIu64 "%s", n.u, wide ? "ULL" : "U");
  } else if (n.kind == NUM_SIGNED && n.i == INT64_MIN) {
    fputs("(-9223372036854775807LL - 1)", out);
  } else {
    fprintf(out, "%" PRId64 "%s", n.i, wide ? "LL" : "");
  }
  return true;
}
