#pragma once
// The message of the demo components: one numbered reading.

#include <cstdint>

#include <icom/message_traits.hpp>

namespace demo {

struct Reading {
  std::uint64_t index = 0;     ///< counts from 0 at the generator
  std::int64_t created_ns = 0;  ///< CLOCK_MONOTONIC when the generator made it
  double value = 0;
  std::uint32_t hops = 0;      ///< relays it passed through
};

}  // namespace demo

ICOM_MESSAGE(demo::Reading, "demo::Reading");
