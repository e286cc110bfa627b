#pragma once
// Reads the names a shared object exports, from its ELF dynamic symbol table, without loading
// it: how the registry learns which components a plugin holds before deciding to dlopen it.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace compage::detail {

/// @brief Names of the symbols `file` defines and exports (its .dynsym, defined, global or weak)
/// that start with `prefix`, the prefix removed. nullopt when `file` is not a readable ELF64
/// little-endian shared object with a dynamic symbol table; every offset and size read from the
/// file is checked against the file, so a truncated or corrupt file gives nullopt, never a
/// crash.
std::optional<std::vector<std::string>> exported_symbols(const std::filesystem::path& file,
                                                         std::string_view prefix);

/// @brief Why `file` cannot be handed to dlopen safely, or "" when it can: not an ELF64
/// little-endian shared object, or a loadable segment that lies beyond the end of the file (a
/// truncated copy, which dlopen would map and then crash on with SIGBUS).
std::string unloadable_reason(const std::filesystem::path& file);

}  // namespace compage::detail
