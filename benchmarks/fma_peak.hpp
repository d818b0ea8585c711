#pragma once
// The machine's single-core FMA peak, measured in the same run as a benchmark so its output can
// state the fraction of peak reached. Register-blocked loops of kAcc independent vector FMAs
// (enough to cover 2 FMA ports x 4-6 cycles latency), in the best ISA the CPU has (AVX-512 or
// AVX2+FMA) and in the ISA the build compiled Eigen for (SSE without -march flags).
#include <benchmark/benchmark.h>
#include <immintrin.h>
#include <time.h>

#include <Eigen/Core>
#include <algorithm>

namespace synthrl::bench {

inline constexpr int kAcc = 12;

// Each function runs `iters` rounds of kAcc vector FMAs and returns the flops done.
__attribute__((target("avx512f"), noinline)) inline double fma_avx512(long iters) {
  __m512 acc[kAcc];
  for (int i = 0; i < kAcc; ++i) acc[i] = _mm512_set1_ps(1.0f + 0.001f * static_cast<float>(i));
  const __m512 a = _mm512_set1_ps(0.999999f), b = _mm512_set1_ps(1e-7f);
  for (long it = 0; it < iters; ++it)
    for (int i = 0; i < kAcc; ++i) acc[i] = _mm512_fmadd_ps(acc[i], a, b);
  __m512 s = acc[0];
  for (int i = 1; i < kAcc; ++i) s = _mm512_add_ps(s, acc[i]);
  benchmark::DoNotOptimize(s);
  return 2.0 * 16.0 * kAcc * static_cast<double>(iters);
}
__attribute__((target("avx2,fma"), noinline)) inline double fma_avx2(long iters) {
  __m256 acc[kAcc];
  for (int i = 0; i < kAcc; ++i) acc[i] = _mm256_set1_ps(1.0f + 0.001f * static_cast<float>(i));
  const __m256 a = _mm256_set1_ps(0.999999f), b = _mm256_set1_ps(1e-7f);
  for (long it = 0; it < iters; ++it)
    for (int i = 0; i < kAcc; ++i) acc[i] = _mm256_fmadd_ps(acc[i], a, b);
  __m256 s = acc[0];
  for (int i = 1; i < kAcc; ++i) s = _mm256_add_ps(s, acc[i]);
  benchmark::DoNotOptimize(s);
  return 2.0 * 8.0 * kAcc * static_cast<double>(iters);
}
// The compiled ISA: Eigen's packet type for float (SSE, 4 lanes, without -march flags).
__attribute__((noinline)) inline double fma_compiled(long iters) {
  using P = Eigen::internal::packet_traits<float>::type;
  constexpr int lanes = Eigen::internal::packet_traits<float>::size;
  P acc[kAcc];
  for (int i = 0; i < kAcc; ++i)
    acc[i] = Eigen::internal::pset1<P>(1.0f + 0.001f * static_cast<float>(i));
  const P a = Eigen::internal::pset1<P>(0.999999f), b = Eigen::internal::pset1<P>(1e-7f);
  for (long it = 0; it < iters; ++it)
    for (int i = 0; i < kAcc; ++i) acc[i] = Eigen::internal::pmadd(acc[i], a, b);
  P s = acc[0];
  for (int i = 1; i < kAcc; ++i) s = Eigen::internal::padd(s, acc[i]);
  benchmark::DoNotOptimize(s);
  return 2.0 * lanes * kAcc * static_cast<double>(iters);
}

enum class Isa { kNative, kCompiled };
inline double run_peak(Isa isa, long iters) {
  if (isa == Isa::kCompiled) return fma_compiled(iters);
  if (__builtin_cpu_supports("avx512f")) return fma_avx512(iters);
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return fma_avx2(iters);
  return fma_compiled(iters);
}

inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Peak GFLOP/s per CPU second of one thread, measured once (best of 5 short runs).
inline double peak_gflops(Isa isa = Isa::kNative) {
  static double cache[2] = {0, 0};
  double& c = cache[isa == Isa::kNative ? 0 : 1];
  if (c > 0) return c;
  for (int rep = 0; rep < 5; ++rep) {
    const double t0 = process_cpu_seconds();
    const double flops = run_peak(isa, 2'000'000);
    c = std::max(c, flops / (process_cpu_seconds() - t0) * 1e-9);
  }
  return c;
}

/// Eigen's GEMM threads; more than one needs OpenMP (link synthrl::openmp).
inline void set_threads(benchmark::State& state, int threads) {
#ifdef _OPENMP
  (void)state;
  Eigen::setNbThreads(threads);
#else
  if (threads > 1) state.SkipWithError("built without OpenMP: link synthrl::openmp");
#endif
}

}  // namespace synthrl::bench
