#include "ini_document.hpp"

#include <ini.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <fmt/format.h>

#include "compage/error.hpp"
#include "text.hpp"

namespace compage::detail {
namespace {

constexpr std::size_t max_file_size = 4 * 1024 * 1024;

struct Parser {
  std::string name;
  std::vector<std::string_view> lines;
  std::size_t next = 0;        // index of the next line the reader hands to inih
  IniDocument document;
  std::vector<std::string> errors;
  bool key_since_header = false;

  int current_line() const { return static_cast<int>(next); }  // 1-based line just handed out

  // inih reads through this, one line at a time, so we always know the current line number;
  // section headers are recorded here because inih reports keys only.
  static char* read_line(char* buffer, int size, void* stream) {
    auto* self = static_cast<Parser*>(stream);
    if (self->next >= self->lines.size()) return nullptr;
    const std::string_view line = self->lines[self->next++];
    self->observe(line);
    const std::size_t n = std::min(line.size(), static_cast<std::size_t>(size - 2));
    std::memcpy(buffer, line.data(), n);
    buffer[n] = '\n';
    buffer[n + 1] = '\0';
    return buffer;
  }

  void observe(std::string_view raw) {
    const std::string_view text = trim(raw);
    const bool indented = !raw.empty() && (raw.front() == ' ' || raw.front() == '\t');
    if (text.empty() || text.front() == ';' || text.front() == '#') return;
    if (indented && key_since_header) return;  // a continuation line, as inih sees it
    if (text.front() != '[') {
      key_since_header = true;
      return;
    }
    const auto close = text.find(']');
    if (close == std::string_view::npos) return;  // inih reports the syntax error
    const std::string section(text.substr(1, close - 1));
    if (section.size() > max_ini_name) {
      errors.push_back(fmt::format("{}:{}: section name '{}' is longer than {} characters", name,
                                   current_line(), section, max_ini_name));
    }
    for (const auto& s : document.sections) {
      if (s.name == section) {
        errors.push_back(fmt::format("{}:{}: section [{}] appears twice (first at line {})", name,
                                     current_line(), section, s.line));
      }
    }
    document.sections.push_back({section, current_line(), {}});
    key_since_header = false;
  }

  static int on_value(void* user, const char* section, const char* key, const char* value) {
    auto* self = static_cast<Parser*>(user);
    self->add(section, key, value);
    return 1;
  }

  void add(std::string_view section, std::string_view key, std::string_view value) {
    const int line = current_line();
    if (document.sections.empty() || section.empty()) {
      errors.push_back(fmt::format("{}:{}: key '{}' is outside any section (start with e.g. [system])",
                                   name, line, key));
      return;
    }
    if (key.empty()) {
      errors.push_back(fmt::format("{}:{}: syntax error: the key before '=' is missing", name, line));
      return;
    }
    IniSection& current = document.sections.back();
    const std::string_view raw = lines[static_cast<std::size_t>(line - 1)];
    const bool continuation = !raw.empty() && (raw.front() == ' ' || raw.front() == '\t') &&
                              !current.entries.empty() && current.entries.back().key == key;
    if (continuation) {
      if (trim(raw).find('=') != std::string_view::npos) {
        errors.push_back(fmt::format("{}:{}: this indented line continues the value of '{}' above it; "
                                     "remove the indentation if it is meant as a key of its own",
                                     name, line, key));
        return;
      }
      current.entries.back().value += '\n';
      current.entries.back().value += value;
      return;
    }
    if (key.size() > max_ini_name) {
      errors.push_back(fmt::format("{}:{}: key '{}' is longer than {} characters", name, line, key,
                                   max_ini_name));
    }
    for (const auto& e : current.entries) {
      if (e.key == key) {
        errors.push_back(fmt::format("{}:{}: key '{}' is set twice in [{}] (first at line {})", name,
                                     line, key, current.name, e.line));
        return;
      }
    }
    current.entries.push_back({std::string(key), std::string(value), line});
  }
};

}  // namespace

IniDocument parse_ini(std::string_view text, const std::string& name) {
  Parser parser;
  parser.name = name;
  parser.document.file = name;

  // A UTF-8 byte order mark (as some editors write) is not part of the first line.
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  if (text.size() > max_file_size) {
    throw Error(fmt::format("{}: {} bytes is too large for a configuration file (limit {} bytes)", name,
                            text.size(), max_file_size));
  }
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == 0 || (c < 0x20 && c != '\n' && c != '\r' && c != '\t' && c != '\f' && c != '\v')) {
      throw Error(fmt::format("{}: not a text file (control byte 0x{:02x} at offset {}); is it a binary file?",
                              name, c, i));
    }
  }
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    parser.lines.push_back(line);
    begin = end + 1;
  }
  for (std::size_t i = 0; i < parser.lines.size(); ++i) {
    if (parser.lines[i].size() > max_ini_line) {
      parser.errors.push_back(fmt::format(
          "{}:{}: line is {} characters long, the limit is {} (continue a long value on indented lines)",
          name, i + 1, parser.lines[i].size(), max_ini_line));
    }
  }
  if (!parser.errors.empty()) throw Error(join(parser.errors, "\n"));

  const int result = ini_parse_stream(&Parser::read_line, &parser, &Parser::on_value, &parser);
  if (result > 0) {
    parser.errors.insert(parser.errors.begin(),
                         fmt::format("{}:{}: syntax error: expected '[section]', 'key = value' or a comment",
                                     name, result));
  } else if (result < 0) {
    parser.errors.push_back(fmt::format("{}: the ini parser failed ({})", name, result));
  }
  if (!parser.errors.empty()) throw Error(join(parser.errors, "\n"));
  return std::move(parser.document);
}

IniDocument read_ini_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    throw Error(fmt::format("{}: is a directory, not a configuration file", file.string()));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw Error(fmt::format("{}: cannot open: {}", file.string(), std::strerror(errno)));
  }
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) throw Error(fmt::format("{}: read error: {}", file.string(), std::strerror(errno)));
  return parse_ini(content.str(), file.string());
}

}  // namespace compage::detail
