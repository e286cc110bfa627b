/* icom's idlc generator plugin (libcycloneddsidlicom.so): the entry point idlc calls.
 *
 *   idlc -f case-sensitive -x final -l /abs/libcycloneddsidlicom.so -I <dir> -b <base> -o <out> file.idl
 *
 * writes <out>/<file relative to base>.hpp (std_msgs/msg/Header.idl -> std_msgs/msg/Header.hpp).
 * cmake/IcomMessages.cmake (icom_add_messages) runs it. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "generator.h"
#include "idl/file.h"
#include "idl/stream.h"
#include "idlc/generator.h"

#define ICOM_IDLC_EXPORT __attribute__((visibility("default")))

static void print_include(FILE* out, const char* idl_name) {
  size_t n = strlen(idl_name);
  if (n > 4 && strcmp(idl_name + n - 4, ".idl") == 0) n -= 4;
  fprintf(out, "#include \"%.*s.hpp\"\n", (int)n, idl_name);
}

static void append(FILE* out, char* text, size_t size) {
  if (size > 0) fwrite(text, 1, size, out);
}

ICOM_IDLC_EXPORT int generate(const idl_pstate_t* pstate, const idlc_generator_config_t* config);

ICOM_IDLC_EXPORT int generate(const idl_pstate_t* pstate, const idlc_generator_config_t* config) {
  icom_gen_t gen;
  memset(&gen, 0, sizeof gen);
  gen.pstate = pstate;
  char *types = NULL, *traits = NULL, *regs = NULL;
  size_t types_size = 0, traits_size = 0, regs_size = 0;
  gen.types = open_memstream(&types, &types_size);
  gen.traits = open_memstream(&traits, &traits_size);
  gen.regs = open_memstream(&regs, &regs_size);
  if (gen.types == NULL || gen.traits == NULL || gen.regs == NULL) {
    fprintf(stderr, "icom idlc plugin: out of memory\n");
    return IDL_RETCODE_NO_MEMORY;
  }
  idl_retcode_t rc = icom_emit_file(&gen);
  fclose(gen.types);
  fclose(gen.traits);
  fclose(gen.regs);

  int result = 0;
  char* path = NULL;
  if (rc < 0 || gen.errors > 0) {
    result = rc < 0 ? (int)rc : IDL_RETCODE_SEMANTIC_ERROR;
  } else if (idl_generate_out_file(pstate->sources->path->name, config->output_dir, config->base_dir, "hpp",
                                   &path, 0) != IDL_RETCODE_OK) {
    fprintf(stderr, "%s: cannot make the output path\n", pstate->sources->path->name);
    result = IDL_RETCODE_NO_MEMORY;
  } else {
    FILE* out = idl_fopen(path, "wb");
    if (out == NULL) {
      fprintf(stderr, "%s: cannot write %s\n", pstate->sources->path->name, path);
      result = IDL_RETCODE_NO_ACCESS;
    } else {
      char* relative = NULL;
      const char* source = pstate->sources->path->name;
      if (config->base_dir != NULL &&
          idl_relative_path(config->base_dir, source, &relative) == IDL_RETCODE_OK && relative != NULL &&
          strncmp(relative, "..", 2) != 0)
        source = relative;
      fprintf(out, "// Generated from %s by icom's idlc plugin (icom_add_messages). Do not edit.\n", source);
      free(relative);
      fputs("#pragma once\n\n#include <icom/idl/message.hpp>\n", out);
      for (const idl_source_t* inc = pstate->sources->includes; inc != NULL; inc = inc->next)
        print_include(out, inc->file->name);
      fputs("\n", out);
      append(out, types, types_size);
      fputs("\n", out);
      append(out, traits, traits_size);
      append(out, regs, regs_size);
      if (fclose(out) != 0) {
        fprintf(stderr, "%s: cannot write %s\n", pstate->sources->path->name, path);
        result = IDL_RETCODE_NO_ACCESS;
      }
    }
  }
  free(path);
  free(types);
  free(traits);
  free(regs);
  return result;
}
