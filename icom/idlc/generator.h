/* icom's idlc generator plugin (libcycloneddsidlicom.so): what its files share.
 *
 * For each IDL file idlc hands over, the plugin writes one C++ header in the shape of
 * icom/include/icom/idl/traits.hpp: the types in their namespaces, then the Traits and
 * EnumTraits specialisations, then one ICOM_IDL_REGISTER per struct. What icom cannot carry
 * (see traits.hpp) is refused with idl_error at the construct's file:line. */
#ifndef ICOM_IDLC_GENERATOR_H
#define ICOM_IDLC_GENERATOR_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "idl/processor.h"

#define ICOM_IDLC_MAX_DIMS 16

/* One output header being written: three streams joined at the end. */
typedef struct icom_gen {
  const idl_pstate_t* pstate;
  FILE* types;  /* namespaces with the C++ types */
  FILE* traits; /* Traits / EnumTraits specialisations (global scope) */
  FILE* regs;   /* ICOM_IDL_REGISTER lines */
  int errors;   /* idl_error calls so far */
} icom_gen_t;

/* A member's (or typedef's) type with every alias resolved. */
typedef struct icom_resolved {
  const void* base;                  /* element type: base type, string, enum or struct */
  uint32_t dims[ICOM_IDLC_MAX_DIMS]; /* array dimensions, outermost first */
  size_t ndims;
  bool sequence;
  uint32_t sequence_bound; /* 0: unbounded */
  uint32_t string_bound;   /* string<N> (of the element); 0: unbounded or not a string */
} icom_resolved_t;

/* names.c: scoped names and the C++ spelling of types and values. */
void icom_error(icom_gen_t* gen, const void* node, const char* fmt, ...) idl_attribute_format_printf(3, 4);
/* false (after an error) when the node's name is a C++ keyword or std/icom. */
bool icom_check_name(icom_gen_t* gen, const void* node);
/* "a::b::Name" (sep "::") or "a__b__Name" (sep "__"): the node's modules, then its name. */
void icom_print_scoped(FILE* out, const void* node, const char* sep);
/* true when the struct sits in exactly two modules `pkg::msg` or `pkg::srv`. */
bool icom_is_ros2_scope(const void* node);
void icom_print_ros2_name(FILE* out, const void* node);
/* Resolves type_spec (+ the declarator's dimensions, may be NULL); false after an error. */
bool icom_resolve(icom_gen_t* gen, const void* where, const void* type_spec, const void* declarator,
                  icom_resolved_t* out);
void icom_print_cpp_type(FILE* out, const icom_resolved_t* type);
void icom_print_element_type(FILE* out, const void* base);
/* A literal (or an enumerator) as a C++ value of the (resolved, single) type; false if it
 * cannot be written. */
bool icom_print_value(icom_gen_t* gen, FILE* out, const void* where, const void* base, const void* literal);

/* emit.c: the types (modules, structs, enums, constants, typedefs) and their traits. */
idl_retcode_t icom_emit_file(icom_gen_t* gen);

#endif /* ICOM_IDLC_GENERATOR_H */
