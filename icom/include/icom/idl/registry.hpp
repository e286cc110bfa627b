#pragma once
/// @file idl/registry.hpp
/// @brief The generated types a process knows: every generated header registers its structs
/// when the program or plugin including it loads (ICOM_IDL_REGISTER), so tools such as
/// `compage topic echo` find a topic's type by the name a segment or a DDS peer gives.
///
/// CONTRACT (issue 16, step 1): these declarations are fixed. Thread-safe.

#include <memory>
#include <string_view>
#include <vector>

#include "icom/idl/type_info.hpp"

namespace icom::idl {

/// @brief Adds a description (a copy is kept: the registry outlives unloaded plugins).
/// A second registration of the same name and hash is a no-op; of the same name and another
/// hash is kept too (find_type returns the first, find_type(name, hash) the exact one).
void register_description(const TypeInfo& type);
/// @brief By IDL scoped name or by ROS 2 DDS name; null when unknown.
std::shared_ptr<const TypeInfo> find_type(std::string_view name);
std::shared_ptr<const TypeInfo> find_type(std::string_view name, std::uint64_t hash);
/// @brief Every registered description, sorted by name.
std::vector<std::shared_ptr<const TypeInfo>> registered_types();

template <class T>
bool register_type() noexcept {
  try {
    register_description(*describe<T>());
    return true;
  } catch (...) {
    return false;
  }
}

}  // namespace icom::idl
