#include "stereo/isa.hpp"

#include <algorithm>
#include <cctype>

#include "stereo/error.hpp"

namespace stereo {

bool isa_supported(Isa isa) {
  switch (isa) {
    case Isa::automatic:
    case Isa::scalar: return true;
    case Isa::avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi2");
    case Isa::avx512:
      return isa_supported(Isa::avx2) && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
    case Isa::avx512_bitalg:
      return isa_supported(Isa::avx512) && __builtin_cpu_supports("avx512bitalg") &&
             __builtin_cpu_supports("avx512vpopcntdq") && __builtin_cpu_supports("avx512vbmi");
  }
  return false;
}

Isa detect_isa() {
  static const Isa best = [] {
    for (Isa isa : {Isa::avx512_bitalg, Isa::avx512, Isa::avx2}) {
      if (isa_supported(isa)) return isa;
    }
    return Isa::scalar;
  }();
  return best;
}

Isa resolve_isa(Isa isa) {
  if (isa == Isa::automatic) return detect_isa();
  if (!isa_supported(isa)) throw Error("isa: this CPU does not support '" + to_string(isa) + "'");
  return isa;
}

std::vector<Isa> supported_isas() {
  std::vector<Isa> out;
  for (Isa isa : {Isa::scalar, Isa::avx2, Isa::avx512, Isa::avx512_bitalg}) {
    if (isa_supported(isa)) out.push_back(isa);
  }
  return out;
}

std::string to_string(Isa isa) {
  switch (isa) {
    case Isa::automatic: return "automatic";
    case Isa::scalar: return "scalar";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
    case Isa::avx512_bitalg: return "avx512_bitalg";
  }
  return "?";
}

Isa parse_isa(std::string_view name) {
  std::string lower(name);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (Isa isa : {Isa::automatic, Isa::scalar, Isa::avx2, Isa::avx512, Isa::avx512_bitalg}) {
    if (lower == to_string(isa)) return isa;
  }
  throw Error("isa: unknown value '" + std::string(name) + "' (automatic, scalar, avx2, avx512, avx512_bitalg)");
}

}  // namespace stereo
