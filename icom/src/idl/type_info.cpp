// The canonical spelling of a description and its hash (idl/type_info.hpp).

#include "icom/idl/type_info.hpp"

#include <string_view>

namespace icom::idl {
namespace {

std::string_view kind_name(Kind kind) {
  switch (kind) {
    case Kind::boolean: return "boolean";
    case Kind::char8: return "char";
    case Kind::octet_or_uint8: return "uint8";
    case Kind::int8: return "int8";
    case Kind::int16: return "int16";
    case Kind::uint16: return "uint16";
    case Kind::int32: return "int32";
    case Kind::uint32: return "uint32";
    case Kind::int64: return "int64";
    case Kind::uint64: return "uint64";
    case Kind::float32: return "float32";
    case Kind::float64: return "float64";
    case Kind::string: return "string";
    case Kind::enumeration: return "enum";
    case Kind::structure: return "struct";
  }
  return "?";
}

void append_struct(std::string& out, const TypeInfo& type);

// The element type of a member: its kind and bound, with nested enums and structs spelled out
// in full (so that a change anywhere inside changes the outer spelling, hence its hash).
void append_element(std::string& out, const MemberInfo& member) {
  if (member.kind == Kind::structure) {
    if (member.type)
      append_struct(out, *member.type);
    else
      out += "struct ?{}";
    return;
  }
  out += kind_name(member.kind);
  if (member.kind == Kind::string && member.string_bound != 0) {
    out += '<';
    out += std::to_string(member.string_bound);
    out += '>';
  }
  if (member.kind == Kind::enumeration) {
    out += ' ';
    if (member.enumeration) {
      out += member.enumeration->name;
      out += '{';
      bool first = true;
      for (const auto& [name, value] : member.enumeration->values) {
        if (!first) out += ',';
        first = false;
        out += name;
        out += '=';
        out += std::to_string(value);
      }
      out += '}';
    } else {
      out += "?{}";
    }
  }
}

void append_struct(std::string& out, const TypeInfo& type) {
  out += "struct ";
  out += type.name;
  out += '{';
  for (const MemberInfo& member : type.members) {
    if (member.shape == Shape::sequence) {
      out += "sequence<";
      append_element(out, member);
      if (member.length != 0) {
        out += ',';
        out += std::to_string(member.length);
      }
      out += '>';
    } else {
      append_element(out, member);
    }
    out += ' ';
    out += member.name;
    if (member.shape == Shape::array) {
      if (member.dimensions.empty()) {
        out += '[';
        out += std::to_string(member.length);
        out += ']';
      }
      for (std::uint32_t dimension : member.dimensions) {
        out += '[';
        out += std::to_string(dimension);
        out += ']';
      }
    }
    out += ';';
  }
  out += '}';
}

std::uint64_t fnv1a64(std::string_view text) {
  std::uint64_t hash = 14695981039346656037ull;
  for (char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  return hash;
}

}  // namespace

std::string TypeInfo::canonical() const {
  std::string out;
  append_struct(out, *this);
  return out;
}

namespace detail {

void finish_description(TypeInfo& type) {
  bool fixed = true;
  for (const MemberInfo& member : type.members) {
    if (member.kind == Kind::string || member.shape == Shape::sequence) fixed = false;
    if (member.kind == Kind::structure && (!member.type || !member.type->fixed_size)) fixed = false;
  }
  type.fixed_size = fixed;
  type.hash = fnv1a64(type.canonical());
}

}  // namespace detail
}  // namespace icom::idl
