#pragma once
/// @file synthetic/detail/numpy_draws.hpp
/// numpy's `Generator.multinomial(1, p)` and `Generator.choice(V, p=p)` on a PCG64 stream,
/// consuming exactly the doubles numpy consumes, with precomputed row data.
///
/// multinomial(1, p) (numpy random_multinomial + random_binomial for n = 1):
///   rem = 1
///   for j = 0 .. V-2:
///     c_j = p_j / rem                        (conditional probability, float64)
///     X   = Binomial(1, c_j)                 (no draw when c_j == 0)
///     if X == 1: return j
///     rem = rem - p_j
///   return V-1
/// Binomial(1, c) is numpy's inversion algorithm: for c <= 1/2 with c' = c, for c > 1/2 with
/// c' = 1 - c and the result flipped. With q = 1 - c', qn = exp(log q), r = c' qn / q and one
/// uniform U: X' = 0 if U <= qn; X' = 1 if U - qn <= r; otherwise a fresh U (qn + r ~ 1).
/// Since qn = q and r = c' up to ~2e-16, a draw farther than 1e-12 from q and from 1 is decided
/// by comparing with q alone; closer draws take the exact libm path (probability ~4e-12 each).
///
/// The conditional probabilities c_j depend only on the row, so rows are stored as c (V doubles).

#include <cmath>
#include <cstdint>
#include <limits>

#include "synthrl/core/check.hpp"
#include "synthrl/core/detail/np_common.hpp"
#include "synthrl/core/pcg64.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl::detail {

/// c_j = p_j / rem_j with rem_0 = 1, rem_{j+1} = rem_j - p_j (numpy's evaluation order).
/// c has V entries; c[V-1] is unused and set to 1.
inline void multinomial_conditionals(const double* p, double* c, Index V) {
  double rem = 1.0;
  for (Index j = 0; j + 1 < V; ++j) {
    c[j] = p[j] / rem;
    rem -= p[j];
  }
  c[V - 1] = 1.0;
}

/// numpy's binomial inversion for n = 1 at probability `pin` with first uniform `U` already drawn.
inline int binomial1_exact(double pin, double U, Pcg64& g) {
  const double q = 1.0 - pin;
  const double qn = std::exp(std::log(q));  // exp(n * log(q)) with n = 1
  const double r = (pin * qn) / q;          // ((n - X + 1) * p * px) / (X * q) at X = 1
  for (;;) {
    if (!(U > qn)) return 0;
    if (!(U - qn > r)) return 1;
    U = g.next_double();  // X = 2 exceeds the bound 1: numpy starts again with a new uniform
  }
}

/// One `Binomial(1, c)` draw exactly as numpy's random_binomial makes it (c > 0).
inline bool binomial1(double c, Pcg64& g) {
  constexpr double kEps = 1e-12;
  const double U = g.next_double();
  if (c <= 0.5) {
    const double q = 1.0 - c;
    if (U < q - kEps) return false;
    if (U > q + kEps && U < 1.0 - kEps) return true;
    return binomial1_exact(c, U, g) == 1;
  }
  if (!(c == c)) fail<NumericalError>("MarkovChain::sample", "conditional probability is NaN");
  const double cq = 1.0 - c;  // numpy: q = 1 - p, then n - inversion(n, q)
  const double a = 1.0 - cq;
  if (U < a - kEps) return true;
  if (U > a + kEps && U < 1.0 - kEps) return false;
  return binomial1_exact(cq, U, g) == 0;
}

/// Index of the 1 in `multinomial(1, p)` for the row with conditionals `c` (V entries).
inline std::int32_t multinomial1(const double* c, Index V, Pcg64& g) {
  for (Index j = 0; j + 1 < V; ++j) {
    const double cj = c[j];
    if (cj == 0.0) continue;  // numpy returns 0 without a draw
    if (binomial1(cj, g)) return static_cast<std::int32_t>(j);
  }
  return static_cast<std::int32_t>(V - 1);
}

/// numpy `choice(V, p=p)` tables: cdf = cumsum(p) (left to right), cdf /= cdf[-1].
inline void choice_cdf(const double* p, double* cdf, Index V) {
  double s = 0.0;
  for (Index j = 0; j < V; ++j) {
    s += p[j];
    cdf[j] = s;
  }
  const double last = cdf[V - 1];
  for (Index j = 0; j < V; ++j) cdf[j] /= last;
}

/// searchsorted(cdf, u, side='right'): the number of entries <= u (binary search).
inline std::int32_t searchsorted_right(const double* cdf, Index V, double u) {
  Index lo = 0, hi = V;
  while (lo < hi) {
    const Index mid = (lo + hi) / 2;
    if (cdf[mid] <= u)
      lo = mid + 1;
    else
      hi = mid;
  }
  return static_cast<std::int32_t>(lo);
}

}  // namespace synthrl::detail
