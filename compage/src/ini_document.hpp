#pragma once
// The raw content of an .ini file, parsed by inih, with the line of every section and key.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace compage::detail {

struct IniEntry {
  std::string key;
  std::string value;  // continuation lines joined with '\n'
  int line = 0;
};

struct IniSection {
  std::string name;
  int line = 0;
  std::vector<IniEntry> entries;
};

struct IniDocument {
  std::string file;
  std::vector<IniSection> sections;
};

/// Longest line inih accepts (its buffer is 200 bytes including "\r\n\0").
inline constexpr std::size_t max_ini_line = 196;
/// Longest section and key names inih keeps without truncating them.
inline constexpr std::size_t max_ini_name = 49;

/// Reads and parses a file. Throws compage::Error: missing, unreadable, binary or oversized
/// files, and every syntax problem (each with file:line).
IniDocument read_ini_file(const std::filesystem::path& file);
/// Parses text; `name` stands for the file in messages.
IniDocument parse_ini(std::string_view text, const std::string& name);

}  // namespace compage::detail
