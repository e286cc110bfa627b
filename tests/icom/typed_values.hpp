#pragma once
// Values of the generated test type t::Sample (tests/idl/handwritten_sample.hpp) that both
// sides of a multi-process test compute from a number: strings and sequences whose lengths
// grow with it, a bounded string at its bound.

#include <cstdint>
#include <string>

#include "../idl/handwritten_sample.hpp"

namespace icom_test {

inline t::Sample typed_value(std::uint64_t i) {
  t::Sample s;
  s.o = static_cast<std::uint8_t>(i);
  s.d = static_cast<double>(i) / 4;
  s.name = "sample-" + std::to_string(i) + std::string(i * 37 % 5000, 'x');
  for (std::uint64_t k = 0; k < i * 11 % 3000; ++k) s.v.push_back(static_cast<std::int32_t>(k * i));
  s.b = i % 2 == 0;
  s.in = {static_cast<std::int16_t>(i), -static_cast<double>(i)};
  s.arr = {1, 2, static_cast<float>(i)};
  s.c = static_cast<t::Color>(i % 3);
  s.bs = std::string(8, static_cast<char>('a' + i % 26));
  s.inners.resize(i % 3);
  for (auto& inner : s.inners) inner = {static_cast<std::int16_t>(i), 0.5};
  s.last = 0x77;
  return s;
}

// What the typed replier answers.
inline t::Sample typed_reply(const t::Sample& request) {
  t::Sample reply = request;
  reply.name = "re: " + request.name;
  reply.v.push_back(-1);
  return reply;
}

}  // namespace icom_test
