/* icom's idlc plugin: the C++ types of one IDL file and their traits, in source order. */
#include <inttypes.h>
#include <string.h>

#include "generator.h"
#include "idl/visit.h"

static const char* extensibility_name(idl_extensibility_t e) {
  return e == IDL_APPENDABLE ? "@appendable" : e == IDL_MUTABLE ? "@mutable" : "@final";
}

/* `const T NAME = value;` as `<prefix> T NAME = value;` */
static void emit_const(icom_gen_t* gen, FILE* out, const char* indent, const char* prefix,
                       const idl_const_t* c) {
  icom_resolved_t type;
  if (!icom_check_name(gen, c) || !icom_resolve(gen, c, c->type_spec, NULL, &type)) return;
  fprintf(out, "%s%s ", indent, prefix);
  if (idl_is_string(type.base))
    fputs("std::string_view", out);
  else
    icom_print_element_type(out, type.base);
  fprintf(out, " %s = ", idl_identifier(c));
  icom_print_value(gen, out, c, type.base, c->const_expr);
  fputs(";\n", out);
}

/* rosidl puts the constants of struct X in `module X_Constants` beside it: they also become
 * static members of X (sensor_msgs::msg::PointField::FLOAT32). */
static void emit_member_constants(icom_gen_t* gen, const idl_struct_t* s) {
  const void* parent = idl_parent(s);
  const void* first = parent != NULL ? ((const idl_module_t*)parent)->definitions : gen->pstate->root;
  char wanted[256];
  snprintf(wanted, sizeof wanted, "%s_Constants", idl_identifier(s));
  for (const void* d = first; d != NULL; d = idl_next(d)) {
    if (!idl_is_module(d) || strcmp(idl_identifier(d), wanted) != 0) continue;
    for (const void* c = ((const idl_module_t*)d)->definitions; c != NULL; c = idl_next(c))
      if (idl_is_const(c)) emit_const(gen, gen->types, "  ", "static constexpr", c);
  }
}

static idl_retcode_t on_module(const idl_pstate_t* pstate, bool revisit, const idl_path_t* path,
                               const void* node, void* user) {
  (void)pstate;
  (void)path;
  icom_gen_t* gen = user;
  if (revisit) {
    fprintf(gen->types, "}  // namespace %s\n", idl_identifier(node));
    return IDL_RETCODE_OK;
  }
  icom_check_name(gen, node);
  fprintf(gen->types, "namespace %s {\n", idl_identifier(node));
  return IDL_VISIT_REVISIT;
}

static idl_retcode_t on_const(const idl_pstate_t* pstate, bool revisit, const idl_path_t* path,
                              const void* node, void* user) {
  (void)pstate;
  (void)revisit;
  (void)path;
  emit_const(user, ((icom_gen_t*)user)->types, "", "inline constexpr", node);
  return IDL_RETCODE_OK;
}

static idl_retcode_t on_typedef(const idl_pstate_t* pstate, bool revisit, const idl_path_t* path,
                                const void* node, void* user) {
  (void)pstate;
  (void)revisit;
  (void)path;
  icom_gen_t* gen = user;
  const idl_typedef_t* t = node;
  const idl_declarator_t* d;
  IDL_FOREACH(d, t->declarators) {
    icom_resolved_t type;
    if (!icom_check_name(gen, d) || !icom_resolve(gen, d, t->type_spec, d, &type)) continue;
    fprintf(gen->types, "using %s = ", idl_identifier(d));
    icom_print_cpp_type(gen->types, &type);
    fputs(";\n", gen->types);
  }
  return IDL_RETCODE_OK;
}

static idl_retcode_t on_enum(const idl_pstate_t* pstate, bool revisit, const idl_path_t* path,
                             const void* node, void* user) {
  (void)pstate;
  (void)revisit;
  (void)path;
  icom_gen_t* gen = user;
  const idl_enum_t* e = node;
  if (e->bit_bound.annotation != NULL && e->bit_bound.value != 32) {
    icom_error(gen, e, "@bit_bound on enum '%s' is not supported (enums are 32 bits on the wire)",
               idl_identifier(e));
    return IDL_RETCODE_OK;
  }
  if (e->extensibility.annotation != NULL && e->extensibility.value != IDL_FINAL) {
    icom_error(gen, e, "%s on enum '%s' is not supported (needs XCDR2; icom speaks XCDR1)",
               extensibility_name(e->extensibility.value), idl_identifier(e));
    return IDL_RETCODE_OK;
  }
  const idl_enumerator_t* en;
  size_t count = 0;
  bool names_ok = icom_check_name(gen, e);
  IDL_FOREACH(en, e->enumerators) names_ok = icom_check_name(gen, en) && names_ok;
  if (!names_ok) return IDL_RETCODE_OK;
  fprintf(gen->types, "enum class %s : std::uint32_t {", idl_identifier(e));
  IDL_FOREACH(en, e->enumerators) {
    fprintf(gen->types, "%s %s = %" PRIu32, count ? "," : "", idl_identifier(en), en->value.value);
    count++;
  }
  fputs(" };\n", gen->types);

  FILE* tr = gen->traits;
  fputs("template <>\nstruct icom::idl::EnumTraits<::", tr);
  icom_print_scoped(tr, e, "::");
  fputs("> {\n  static constexpr std::string_view name = \"", tr);
  icom_print_scoped(tr, e, "::");
  fprintf(tr, "\";\n  static constexpr std::array<::icom::idl::Enumerator, %zu> values{{", count);
  count = 0;
  IDL_FOREACH(en, e->enumerators) {
    fprintf(tr, "%s{\"%s\", %" PRIu32 "}", count ? ", " : "", idl_identifier(en), en->value.value);
    count++;
  }
  fputs("}};\n};\n", tr);
  return IDL_RETCODE_OK;
}

/* The inside of a member's braces for an enum, or an array of them, all set to `first`:
 * `E x[2][3]` is std::array<std::array<E, 3>, 2> x{{{{f, f, f}}, {{f, f, f}}}}. */
static void print_enum_elements(FILE* out, const icom_resolved_t* type, const idl_enumerator_t* first,
                                size_t level) {
  if (level == type->ndims) {
    icom_print_element_type(out, type->base);
    fprintf(out, "::%s", idl_identifier(first));
    return;
  }
  fputs("{", out); /* the std::array's C array */
  for (uint32_t i = 0; i < type->dims[level]; i++) {
    if (i > 0) fputs(", ", out);
    if (level + 1 < type->ndims) fputs("{", out); /* a nested std::array */
    print_enum_elements(out, type, first, level + 1);
    if (level + 1 < type->ndims) fputs("}", out);
  }
  fputs("}", out);
}

static bool check_struct(icom_gen_t* gen, const idl_struct_t* s) {
  if (s->inherit_spec != NULL) {
    icom_error(gen, s, "struct '%s': inheritance is not supported (ROS 2 and XCDR1 types are flat)",
               idl_identifier(s));
    return false;
  }
  if (s->extensibility.value != IDL_FINAL) {
    icom_error(gen, s, "struct '%s': %s is not supported (needs XCDR2; icom speaks XCDR1, as ROS 2 does)",
               idl_identifier(s), extensibility_name(s->extensibility.value));
    return false;
  }
  bool ok = icom_check_name(gen, s);
  const idl_member_t* m;
  IDL_FOREACH(m, s->members) {
    const idl_declarator_t* d;
    IDL_FOREACH(d, m->declarators) ok = icom_check_name(gen, d) && ok;
    if (m->optional.value) {
      icom_error(gen, m, "@optional members are not supported (needs XCDR2; icom speaks XCDR1)");
      ok = false;
    }
    if (m->external.value) {
      icom_error(gen, m, "@external members are not supported");
      ok = false;
    }
    if (m->key.value)
      idl_warning(gen->pstate, IDL_WARN_GENERIC, idl_location(m),
                  "warning: @key ignored: icom topics are keyless (as ROS 2 topics are)");
  }
  return ok;
}

static idl_retcode_t on_struct(const idl_pstate_t* pstate, bool revisit, const idl_path_t* path,
                               const void* node, void* user) {
  (void)pstate;
  (void)revisit;
  (void)path;
  icom_gen_t* gen = user;
  const idl_struct_t* s = node;
  if (!check_struct(gen, s)) return IDL_RETCODE_OK;
  const char* name = idl_identifier(s);
  FILE *ty = gen->types, *tr = gen->traits;

  fprintf(ty, "struct %s {\n", name);
  emit_member_constants(gen, s);
  fputs("template <>\nstruct icom::idl::Traits<::", tr);
  icom_print_scoped(tr, s, "::");
  fputs("> {\n  static constexpr std::string_view name = \"", tr);
  icom_print_scoped(tr, s, "::");
  fputs("\";\n  static constexpr std::string_view ros2_name = \"", tr);
  icom_print_ros2_name(tr, s);
  fputs(
      "\";\n  template <class Visitor, class Self>\n  static constexpr void fields(Visitor&& visit, Self& "
      "self) {\n",
      tr);

  const idl_member_t* m;
  IDL_FOREACH(m, s->members) {
    const idl_declarator_t* d;
    IDL_FOREACH(d, m->declarators) {
      icom_resolved_t type;
      if (!icom_resolve(gen, d, m->type_spec, d, &type)) continue;
      fputs("  ", ty);
      icom_print_cpp_type(ty, &type);
      fprintf(ty, " %s{", idl_identifier(d));
      if (m->value.value != NULL) {
        if (type.sequence || type.ndims > 0)
          icom_error(gen, m, "@default on an array or a sequence is not supported");
        else
          icom_print_value(gen, ty, m, type.base, m->value.value);
      } else if (idl_is_enum(type.base) && !type.sequence) {
        /* an IDL enum defaults to its first (or @default_literal) enumerator, which need not be 0 */
        const idl_enumerator_t* first = ((const idl_enum_t*)type.base)->default_enumerator;
        if (first != NULL && first->value.value != 0) print_enum_elements(ty, &type, first, 0);
      }
      fputs("};\n", ty);

      fprintf(tr, "    visit(::icom::idl::Field{\"%s\"", idl_identifier(d));
      if (type.sequence_bound != 0 || type.string_bound != 0)
        fprintf(tr, ", %" PRIu32 ", %" PRIu32, type.sequence_bound, type.string_bound);
      fprintf(tr, "}, self.%s);\n", idl_identifier(d));
    }
  }
  fprintf(ty, "  friend bool operator==(const %s&, const %s&) = default;\n};\n", name, name);
  fputs("  }\n};\n", tr);

  fputs("ICOM_IDL_REGISTER(::", gen->regs);
  icom_print_scoped(gen->regs, s, "::");
  fputs(", ", gen->regs);
  icom_print_scoped(gen->regs, s, "__");
  fputs(")\n", gen->regs);
  return IDL_RETCODE_OK;
}

static idl_retcode_t on_refused(const idl_pstate_t* pstate, bool revisit, const idl_path_t* path,
                                const void* node, void* user) {
  (void)pstate;
  (void)revisit;
  (void)path;
  icom_gen_t* gen = user;
  if (idl_is_union(node))
    icom_error(gen, node,
               "union '%s' is not supported (icom carries structs, enums, strings, sequences and "
               "arrays)",
               idl_identifier(node));
  else if (idl_is_bitmask(node))
    icom_error(gen, node, "bitmask '%s' is not supported", idl_identifier(node));
  else
    icom_error(gen, node, "forward declaration '%s' is not supported", idl_identifier(node));
  return IDL_VISIT_DONT_RECURSE;
}

idl_retcode_t icom_emit_file(icom_gen_t* gen) {
  idl_visitor_t visitor;
  memset(&visitor, 0, sizeof visitor);
  visitor.visit =
      IDL_MODULE | IDL_CONST | IDL_TYPEDEF | IDL_STRUCT | IDL_UNION | IDL_ENUM | IDL_BITMASK | IDL_FORWARD;
  visitor.accept[IDL_ACCEPT_MODULE] = on_module;
  visitor.accept[IDL_ACCEPT_CONST] = on_const;
  visitor.accept[IDL_ACCEPT_TYPEDEF] = on_typedef;
  visitor.accept[IDL_ACCEPT_STRUCT] = on_struct;
  visitor.accept[IDL_ACCEPT_ENUM] = on_enum;
  visitor.accept[IDL_ACCEPT_UNION] = on_refused;
  visitor.accept[IDL_ACCEPT_BITMASK] = on_refused;
  visitor.accept[IDL_ACCEPT_FORWARD] = on_refused;
  const char* sources[] = {gen->pstate->sources->path->name, NULL};
  visitor.sources = sources; /* only the main file's declarations, not the #include'd ones */
  return idl_visit(gen->pstate, gen->pstate->root, &visitor, gen);
}
