#pragma once
/// @file
/// @brief Instruction-set selection for the vectorised kernels (runtime dispatch).

#include <string>
#include <string_view>
#include <vector>

namespace stereo {

/// @brief Which kernel implementation runs. `automatic` picks the best the CPU supports;
/// the others force a path (tests compare each one with `scalar`).
enum class Isa {
  automatic,
  scalar,         ///< plain C++ reference path
  avx2,           ///< AVX2, 16 x 16-bit lanes
  avx512,         ///< AVX-512 BW/VL, 32 x 16-bit lanes, popcount by vpshufb
  avx512_bitalg,  ///< avx512 plus BITALG/VPOPCNTDQ (vpopcntb/w) and VBMI (vpermb): Ice Lake and later
};

/// @brief The best ISA of this CPU.  @note Thread-safe.
Isa detect_isa();
/// @brief Whether this CPU can run `isa` (automatic and scalar: always).  @note Thread-safe.
bool isa_supported(Isa isa);
/// @brief `automatic` -> detect_isa(); other values are returned unchanged.
/// @throws Error when the CPU does not support the forced ISA.
Isa resolve_isa(Isa isa);
/// @brief The ISAs this CPU supports, scalar first (for tests).
std::vector<Isa> supported_isas();
/// @brief "automatic", "scalar", "avx2", "avx512", "avx512_bitalg".
std::string to_string(Isa isa);
/// @brief Inverse of to_string().  @throws Error naming the unknown value.
Isa parse_isa(std::string_view name);

}  // namespace stereo
