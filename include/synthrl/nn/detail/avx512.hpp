#pragma once
/// @file nn/detail/avx512.hpp
/// How synthrl's AVX-512 code is compiled and chosen, the same way in every translation unit.
///
/// The float GEMM kernel (sgemm_avx512.hpp) and the 16-lane epilogues (gemm_epilogue.hpp) are
/// compiled for AVX-512F through a function attribute, whatever flags the translation unit has,
/// and detail::gemm picks them at run time (cpu_has_avx512f()). No inline function or class
/// layout depends on `__AVX512F__`, so two translation units built with different flags (one
/// with -march=native, one without) define every inline function and class identically and
/// cannot break the one-definition rule; the choice lives in the CPU, not in the flags.
/// SYNTHRL_HAVE_AVX512_KERNEL depends only on the compiler and the target architecture, which
/// all translation units of one program share.

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#define SYNTHRL_HAVE_AVX512_KERNEL 1
/// Compiles the function it marks for AVX-512F (in addition to the translation unit's ISA).
#define SYNTHRL_AVX512_TARGET __attribute__((target("avx512f")))
#include <immintrin.h>
#endif

namespace synthrl::detail {

/// Whether the CPU and the operating system run AVX-512F code (asked once).
inline bool cpu_has_avx512f() {
#if defined(SYNTHRL_HAVE_AVX512_KERNEL)
  static const bool yes = __builtin_cpu_supports("avx512f");
  return yes;
#else
  return false;
#endif
}

}  // namespace synthrl::detail
