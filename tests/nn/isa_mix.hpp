#pragma once
// Two translation units of one program, test_isa_mix.cpp with the build's flags and
// isa_mix_generic.cpp without AVX-512 (-mno-avx512f), run the same FusedMlp<float>: its inline
// functions and its layout must not depend on the flags (nn/detail/avx512.hpp).
#include <cstddef>
#include <cstdint>

#include "synthrl/core/types.hpp"

namespace synthrl::test {

/// Output, then input gradient, of FusedMlp<float>(7, {300, 40}, 3, Rng(seed)) at x, dy
/// (N, 7), (N, 3), in the translation unit without AVX-512 flags.
Mat<float> generic_fused_mlp(const Mat<float>& x, const Mat<float>& dy, std::uint64_t seed);
/// sizeof(FusedMlp<float>) there.
std::size_t generic_fused_mlp_size();

}  // namespace synthrl::test
