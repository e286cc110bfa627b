#pragma once
// CdrReader: reads CDR bytes (XCDR1 or XCDR2, either byte order), every length checked against
// the bytes there are. No Cyclone dependency: the decoders of received samples use it
// (dds/decode.cpp), which the fuzz target drives on arbitrary bytes.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <utility>

#include "dds/decode.hpp"

namespace icom::internal::dds {

template <class T>
inline T byteswap(T value) noexcept {
  std::array<unsigned char, sizeof(T)> raw;
  std::memcpy(raw.data(), &value, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
  std::memcpy(&value, raw.data(), sizeof(T));
  return value;
}

// A bounds-checked CDR reader. Offsets are relative to the end of the encapsulation header;
// XCDR1 aligns primitives to their size (at most 8), XCDR2 to at most 4.
class CdrReader {
 public:
  static DecodeError open(std::span<const std::byte> cdr, CdrReader& out) noexcept {
    if (cdr.size() < 4) return DecodeError::truncated;
    if (cdr[0] != std::byte{0}) return DecodeError::encoding;
    // 0 CDR_BE, 1 CDR_LE, 6 CDR2_BE, 7 CDR2_LE: bit 0 is the byte order, XCDR2 aligns to 4.
    const unsigned kind = std::to_integer<unsigned>(cdr[1]);
    if (kind != 0 && kind != 1 && kind != 6 && kind != 7) return DecodeError::encoding;
    out.swap_ = std::endian::native != ((kind & 1u) != 0 ? std::endian::little : std::endian::big);
    out.max_align_ = kind >= 6 ? 4 : 8;
    out.data_ = cdr.data() + 4;
    out.size_ = cdr.size() - 4;
    out.pos_ = 0;
    return DecodeError::ok;
  }

  template <class T>
  bool read(T& value) noexcept {
    if (!align(sizeof(T) < max_align_ ? sizeof(T) : max_align_)) return false;
    if (size_ - pos_ < sizeof(T)) return false;
    std::memcpy(&value, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    if constexpr (sizeof(T) > 1) {
      if (swap_) value = byteswap(value);
    }
    return true;
  }
  // A sequence<octet>: its length, then a view of the bytes.
  bool bytes(const std::byte*& data, std::size_t& size) noexcept {
    std::uint32_t length = 0;
    if (!read(length)) return false;
    if (size_ - pos_ < length) return false;
    data = data_ + pos_;
    size = length;
    pos_ += length;
    return true;
  }
  // A string: length including the terminating NUL, at most `limit` characters.
  DecodeError string(std::string_view& text, std::size_t limit) noexcept {
    std::uint32_t length = 0;
    if (!read(length)) return DecodeError::truncated;
    if (length == 0 || length - 1 > limit) return DecodeError::bad_string;
    if (size_ - pos_ < length) return DecodeError::truncated;
    const char* chars = reinterpret_cast<const char*>(data_ + pos_);
    if (chars[length - 1] != '\0') return DecodeError::bad_string;
    text = std::string_view(chars, length - 1);
    if (text.find('\0') != std::string_view::npos) return DecodeError::bad_string;
    pos_ += length;
    return DecodeError::ok;
  }
  // Only padding to a 4-byte boundary may follow the last field.
  bool at_end() const noexcept { return size_ - pos_ < 4; }
  // `count` octets (an octet array: no alignment, never byte-swapped); nullptr if fewer are left.
  const std::byte* octets(std::size_t count) noexcept {
    if (size_ - pos_ < count) return nullptr;
    const std::byte* at = data_ + pos_;
    pos_ += count;
    return at;
  }

 private:
  bool align(std::size_t alignment) noexcept {
    const std::size_t padded = (pos_ + alignment - 1) / alignment * alignment;
    if (padded > size_) return false;
    pos_ = padded;
    return true;
  }
  const std::byte* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t pos_ = 0;
  std::size_t max_align_ = 8;
  bool swap_ = false;
};

}  // namespace icom::internal::dds
