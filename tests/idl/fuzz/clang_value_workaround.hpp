#pragma once
// WORKAROUND, force-included (-include) into the clang build of the fuzz target only: with
// clang 14 and libstdc++ 12, idl/dynamic.hpp's Value (a variant holding
// std::vector<std::pair<std::string, Value>>) does not compile wherever a Value::Members is
// default-constructed: instantiating std::pair<std::string, Value> evaluates
// __is_implicitly_default_constructible<Value> for pair's conditionally explicit default
// constructor, which needs ~Value, hence ~vector<pair<...>>, while that pair is still
// incomplete ("template argument must be a complete class"). GCC accepts it. Value is
// implicitly default-constructible (an aggregate whose first alternative is std::monostate),
// so the answer is given up front. The real fix (a Value that clang accepts as is) is open
// work of issue 16 (the `compage topic` tools, which will use Value).
#include <type_traits>

namespace icom::idl {
struct Value;
}
template <>
struct std::__is_implicitly_default_constructible<icom::idl::Value> : std::true_type {};
