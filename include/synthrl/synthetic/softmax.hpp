#pragma once
/// @file synthetic/softmax.hpp
/// The two softmaxes the reference generators use, reproduced operation for operation.
///
/// numpy / sklearn (float64, the DT Markov chain):
///   m = max_j x_j;  e_j = exp(x_j - m);  Z = pairwise_sum(e);  p_j = e_j / Z
///   `pairwise_sum` is numpy's summation of a contiguous float64 row: blocks of 8192 elements
///   added in order, each block summed pairwise (8 accumulators below 128 elements, halves above).
///   numpy's own `np.exp` may use a SIMD kernel whose last bit differs from libm's `exp` for about
///   a quarter of the inputs; the rows then differ by 1 ulp, which moves a sampled token only if a
///   uniform lands within ~1e-16 of a bin edge (never seen in the golden tests).
///
/// torch (float32, the CQL MDP), `torch.softmax(x.float(), dim=0)` on the CPU (AVX2 kernel):
///   x_j = float32(u_j / tau);  m = max_j x_j;  e_j = expf_sleef(x_j - m)
///   Z  = lane sums over 8-wide vectors, then a tree reduction (l_i + l_{i+4}, +2, +1);
///        rows shorter than 8 are summed left to right;
///   p_j = e_j * (1 / Z)
///   `expf_sleef` is SLEEF's expf (1-ulp variant) that torch's vectorised exp calls: Cody–Waite
///   reduction by ln 2 in two parts, a degree-5 polynomial evaluated with fused multiply-adds.
///   Bit-exact against torch 1.13 on every tested input (tests/data/synthetic/mdp.txt).

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "synthrl/core/types.hpp"

namespace synthrl {

/// numpy's float64 sum of a contiguous array (`np.sum(x)` / `x.sum(axis=-1)` per row).
/// (Kept out of line: with a caller-constant n, GCC 12 inlines the recursion and raises false
/// -Warray-bounds warnings on the branches that cannot run.)
[[gnu::noipa]] inline double numpy_sum(const double* a, Index n) {
  struct Pairwise {
    static double sum(const double* x, Index m) {
      if (m < 8) {
        double r = 0.0;
        for (Index i = 0; i < m; ++i) r += x[i];
        return r;
      }
      if (m <= 128) {
        double r[8];
        for (int k = 0; k < 8; ++k) r[k] = x[k];
        Index i = 8;
        for (; i < m - (m % 8); i += 8)
          for (int k = 0; k < 8; ++k) r[k] += x[i + k];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < m; ++i) res += x[i];
        return res;
      }
      Index m2 = m / 2;
      m2 -= m2 % 8;
      return sum(x, m2) + sum(x + m2, m - m2);
    }
  };
  constexpr Index kBuffer = 8192;  // numpy's ufunc buffer size: the reduction is chunked by it
  double s = 0.0;
  for (Index i = 0; i < n; i += kBuffer) {
    const double part = Pairwise::sum(a + i, std::min(kBuffer, n - i));
    s = (i == 0) ? part : s + part;
  }
  return s;
}

/// In-place float64 softmax of `x[0..n)` after dividing by `temperature` (sklearn's softmax of
/// the row `x / temperature`).
inline void softmax_numpy(double* x, Index n, double temperature) {
  for (Index j = 0; j < n; ++j) x[j] = x[j] / temperature;
  double m = x[0];
  for (Index j = 1; j < n; ++j) m = std::max(m, x[j]);
  for (Index j = 0; j < n; ++j) x[j] = std::exp(x[j] - m);
  const double z = numpy_sum(x, n);
  for (Index j = 0; j < n; ++j) x[j] = x[j] / z;
}

/// SLEEF's single-precision exp (u10), as torch's vectorised `exp` computes it.
inline float expf_sleef(float d) {
  constexpr float kLog2e = 1.442695040888963407359924681001892137426645954152985934135449406931f;
  constexpr float kLn2Hi = 0.693145751953125f;
  constexpr float kLn2Lo = 1.428606765330187045e-06f;
  const float qf = std::nearbyint(d * kLog2e);
  const int q = static_cast<int>(qf);
  float s = std::fma(qf, -kLn2Hi, d);
  s = std::fma(qf, -kLn2Lo, s);
  float u = 0.000198527617612853646278381f;
  u = std::fma(u, s, 0.00139304355252534151077271f);
  u = std::fma(u, s, 0.00833336077630519866943359f);
  u = std::fma(u, s, 0.0416664853692054748535156f);
  u = std::fma(u, s, 0.166666671633720397949219f);
  u = std::fma(u, s, 0.5f);
  const float ss = s * s;
  u = 1.0f + std::fma(ss, u, s);
  // u * 2^q, split in two factors so that 2^q never overflows on its own.
  auto pow2 = [](int e) { return std::bit_cast<float>(static_cast<std::uint32_t>(e + 127) << 23); };
  const int h = q >> 1;
  u = u * pow2(h) * pow2(q - h);
  if (d < -104.0f) u = 0.0f;
  if (d > 104.0f) u = INFINITY;
  return u;
}

/// torch's CPU float32 softmax of `float32(u / temperature)`: `out[0..n)` from float64 `u`.
inline void softmax_torch_f32(const double* u, float* out, Index n, double temperature) {
  for (Index j = 0; j < n; ++j) out[j] = static_cast<float>(u[j] / temperature);
  float m = out[0];
  for (Index j = 1; j < n; ++j) m = std::max(m, out[j]);
  for (Index j = 0; j < n; ++j) out[j] = expf_sleef(out[j] - m);
  float z;
  constexpr Index kLanes = 8;
  if (n < kLanes) {
    z = out[0];
    for (Index j = 1; j < n; ++j) z += out[j];
  } else {
    float acc[kLanes];
    for (Index k = 0; k < kLanes; ++k) acc[k] = out[k];
    Index d = kLanes;
    for (; d < n - (n % kLanes); d += kLanes)
      for (Index k = 0; k < kLanes; ++k) acc[k] += out[d + k];
    for (Index k = 0; d + k < n; ++k) acc[k] += out[d + k];  // partial last vector
    for (int k = 0; k < 4; ++k) acc[k] += acc[k + 4];
    for (int k = 0; k < 2; ++k) acc[k] += acc[k + 2];
    z = acc[0] + acc[1];
  }
  const float r = 1.0f / z;
  for (Index j = 0; j < n; ++j) out[j] = out[j] * r;
}

}  // namespace synthrl
