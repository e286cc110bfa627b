#include "elf_symbols.hpp"

#include <elf.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>

namespace compage::detail {
namespace {

class File {
 public:
  explicit File(const std::filesystem::path& path) : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {
    struct stat st {};
    if (fd_ >= 0 && ::fstat(fd_, &st) == 0) size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~File() {
    if (fd_ >= 0) ::close(fd_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  bool ok() const { return fd_ >= 0; }
  std::uint64_t size() const { return size_; }
  // Reads `size` bytes at `offset`, only when they lie inside the file.
  bool read(std::uint64_t offset, void* out, std::uint64_t size) const {
    if (offset > size_ || size > size_ - offset) return false;
    auto* bytes = static_cast<char*>(out);
    while (size > 0) {
      const ssize_t n = ::pread(fd_, bytes, size, static_cast<off_t>(offset));
      if (n <= 0) return false;
      bytes += n;
      offset += static_cast<std::uint64_t>(n);
      size -= static_cast<std::uint64_t>(n);
    }
    return true;
  }

 private:
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

}  // namespace

std::optional<std::vector<std::string>> exported_symbols(const std::filesystem::path& path, std::string_view prefix) {
  const File file(path);
  if (!file.ok()) return std::nullopt;
  Elf64_Ehdr header{};
  if (!file.read(0, &header, sizeof header)) return std::nullopt;
  if (std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0 || header.e_ident[EI_CLASS] != ELFCLASS64 ||
      header.e_ident[EI_DATA] != ELFDATA2LSB || header.e_type != ET_DYN || header.e_shentsize != sizeof(Elf64_Shdr) ||
      header.e_shnum == 0 || header.e_shnum > 4096) {
    return std::nullopt;
  }
  std::vector<Elf64_Shdr> sections(header.e_shnum);
  if (!file.read(header.e_shoff, sections.data(), sizeof(Elf64_Shdr) * sections.size())) return std::nullopt;
  for (const auto& section : sections) {
    if (section.sh_type != SHT_DYNSYM) continue;
    if (section.sh_entsize != sizeof(Elf64_Sym) || section.sh_link >= sections.size()) return std::nullopt;
    const Elf64_Shdr& strings = sections[section.sh_link];
    if (strings.sh_type != SHT_STRTAB || strings.sh_size > (64u << 20) || section.sh_size > (64u << 20)) {
      return std::nullopt;
    }
    std::string table(strings.sh_size, '\0');
    std::vector<Elf64_Sym> symbols(section.sh_size / sizeof(Elf64_Sym));
    if (!file.read(strings.sh_offset, table.data(), table.size()) ||
        !file.read(section.sh_offset, symbols.data(), symbols.size() * sizeof(Elf64_Sym))) {
      return std::nullopt;
    }
    std::vector<std::string> names;
    for (const auto& symbol : symbols) {
      const unsigned bind = ELF64_ST_BIND(symbol.st_info);
      if (symbol.st_shndx == SHN_UNDEF || (bind != STB_GLOBAL && bind != STB_WEAK)) continue;
      if (symbol.st_name >= table.size()) return std::nullopt;
      const std::string_view name(table.c_str() + symbol.st_name, ::strnlen(table.c_str() + symbol.st_name,
                                                                           table.size() - symbol.st_name));
      if (name.substr(0, prefix.size()) == prefix && name.size() > prefix.size()) {
        names.emplace_back(name.substr(prefix.size()));
      }
    }
    return names;
  }
  return std::nullopt;  // no dynamic symbol table
}

std::string unloadable_reason(const std::filesystem::path& path) {
  const File file(path);
  if (!file.ok()) return "cannot be opened";
  Elf64_Ehdr header{};
  if (!file.read(0, &header, sizeof header) || std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0) {
    return "not an ELF file";
  }
  if (header.e_ident[EI_CLASS] != ELFCLASS64 || header.e_ident[EI_DATA] != ELFDATA2LSB || header.e_type != ET_DYN) {
    return "not a 64-bit little-endian shared object";
  }
  if (header.e_phentsize != sizeof(Elf64_Phdr) || header.e_phnum == 0 || header.e_phnum > 4096) {
    return "no valid program headers";
  }
  std::vector<Elf64_Phdr> segments(header.e_phnum);
  if (!file.read(header.e_phoff, segments.data(), sizeof(Elf64_Phdr) * segments.size())) {
    return "truncated (its program headers lie beyond the end of the file)";
  }
  for (const auto& segment : segments) {
    if (segment.p_type != PT_LOAD) continue;
    if (segment.p_offset > file.size() || segment.p_filesz > file.size() - segment.p_offset) {
      return "truncated (a loadable segment lies beyond the end of the file)";
    }
  }
  return {};
}

}  // namespace compage::detail
