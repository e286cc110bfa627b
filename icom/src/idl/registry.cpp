// The process-wide registry of generated types (idl/registry.hpp).
//
// Descriptions are deep-copied: a plugin's describe<T>() objects (and the code of their
// shared_ptr control blocks) go away when the plugin is unloaded, the registry's copies stay.

#include "icom/idl/registry.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <utility>

namespace icom::idl {
namespace {

struct Registry {
  std::mutex mutex;
  std::vector<std::shared_ptr<const TypeInfo>> types;  // in registration order
};

Registry& registry() {
  // Never destroyed: plugins and static destructors may still look types up at exit.
  static auto* instance = new Registry;
  return *instance;
}

std::shared_ptr<const TypeInfo> exact_locked(const Registry& r, std::string_view name, std::uint64_t hash) {
  for (const auto& type : r.types)
    if (type->name == name && type->hash == hash) return type;
  return nullptr;
}

// Copies `type` and everything it refers to into objects owned by libicom; a nested struct
// already registered (same name and hash) is shared instead of copied.
std::shared_ptr<const TypeInfo> copy_locked(
    const Registry& r, const TypeInfo& type,
    std::map<const TypeInfo*, std::shared_ptr<const TypeInfo>>& types,
    std::map<const EnumInfo*, std::shared_ptr<const EnumInfo>>& enums) {
  auto copy = std::make_shared<TypeInfo>();
  copy->name = type.name;
  copy->ros2_name = type.ros2_name;
  copy->fixed_size = type.fixed_size;
  copy->hash = type.hash;
  copy->members.reserve(type.members.size());
  for (const MemberInfo& member : type.members) {
    MemberInfo m;
    m.name = member.name;
    m.kind = member.kind;
    m.shape = member.shape;
    m.length = member.length;
    m.dimensions = member.dimensions;
    m.string_bound = member.string_bound;
    if (member.type) {
      auto& slot = types[member.type.get()];
      if (!slot) slot = exact_locked(r, member.type->name, member.type->hash);
      if (!slot) slot = copy_locked(r, *member.type, types, enums);
      m.type = slot;
    }
    if (member.enumeration) {
      auto& slot = enums[member.enumeration.get()];
      if (!slot)
        slot =
            std::make_shared<const EnumInfo>(EnumInfo{member.enumeration->name, member.enumeration->values});
      m.enumeration = slot;
    }
    copy->members.push_back(std::move(m));
  }
  return copy;
}

}  // namespace

void register_description(const TypeInfo& type) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  if (exact_locked(r, type.name, type.hash)) return;
  std::map<const TypeInfo*, std::shared_ptr<const TypeInfo>> types;
  std::map<const EnumInfo*, std::shared_ptr<const EnumInfo>> enums;
  r.types.push_back(copy_locked(r, type, types, enums));
}

std::shared_ptr<const TypeInfo> find_type(std::string_view name) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (const auto& type : r.types)
    if (type->name == name || (!type->ros2_name.empty() && type->ros2_name == name)) return type;
  return nullptr;
}

std::shared_ptr<const TypeInfo> find_type(std::string_view name, std::uint64_t hash) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (const auto& type : r.types)
    if ((type->name == name || (!type->ros2_name.empty() && type->ros2_name == name)) && type->hash == hash)
      return type;
  return nullptr;
}

std::vector<std::shared_ptr<const TypeInfo>> registered_types() {
  Registry& r = registry();
  std::vector<std::shared_ptr<const TypeInfo>> out;
  {
    std::lock_guard lock(r.mutex);
    out = r.types;
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a->name < b->name; });
  return out;
}

}  // namespace icom::idl
