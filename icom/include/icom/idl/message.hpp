#pragma once
/// @file idl/message.hpp
/// @brief What a generated header includes: the traits protocol, the run-time description,
/// the registry and the CDR codec of generated types.

#include "icom/idl/cdr.hpp"
#include "icom/idl/registry.hpp"
#include "icom/idl/traits.hpp"
#include "icom/idl/type_info.hpp"
