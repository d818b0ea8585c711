#pragma once
/// @file core/detail/np_common.hpp
/// Building blocks shared by the numpy-compatible RandomState and Generator:
///   kahan_sum           numpy `_common.kahan_sum` (compensated, starts from x[0])
///   check_choice_p      `choice(a, p=p)` validation: NaN sum, negative entries, |sum - 1| > atol
///   searchsorted_cdf    cdf = cumsum(p); cdf /= cdf[-1]; searchsorted(cdf, u, side='right'),
///                       evaluated on the fly: the first i with fl(cumsum_i / cumsum_last) > u
///   bounded integers    numpy `random_bounded_uint64_fill` for [0, rng]: 32-bit draws when
///                       rng < 2^32 (all bits if rng == 2^32-1), 64-bit draws otherwise, either
///                       masked rejection (legacy) or Lemire multiply-shift rejection (Generator)
///   random_interval     shuffle's masked draw in [0, max]

#include <cmath>
#include <cstdint>
#include <limits>

#include "synthrl/core/check.hpp"
#include "synthrl/core/pcg64.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl::np::detail {

/// numpy's Kahan sum of x[0..n) (n >= 1).
inline double kahan_sum(const double* x, Index n) {
  if (n <= 0) return 0.0;
  double sum = x[0], c = 0.0;
  for (Index i = 1; i < n; ++i) {
    const double y = x[i] - c;
    const double t = sum + y;
    c = (t - sum) - y;
    sum = t;
  }
  return sum;
}

/// sqrt(finfo(float64).eps): numpy's tolerance on sum(p) for float64 p.
inline constexpr double kChoiceAtol64 = 1.4901161193847656e-08;
/// sqrt(finfo(float32).eps): the tolerance numpy uses when p is a float32 array.
inline constexpr double kChoiceAtol32 = 3.4526698300124393e-04;

/// Mirrors numpy's `choice` checks on a population size n and probabilities p[0..n).
inline void check_choice_p(const char* where, Index n, const double* p, double atol) {
  require(n > 0, where, "population size n", n, "> 0");
  require(p != nullptr, where, "p", "null", "n probabilities");
  const double s = kahan_sum(p, n);
  if (std::isnan(s)) fail<InvalidArgument>(where, "probabilities contain NaN");
  for (Index i = 0; i < n; ++i)
    if (p[i] < 0.0)
      fail<InvalidArgument>(where, "probability p[" + std::to_string(i) + "]", p[i], ">= 0");
  if (std::abs(s - 1.0) > atol)
    fail<InvalidArgument>(where, "probabilities do not sum to 1: sum(p)", s,
                          "1 within " + std::to_string(atol));
}

/// numpy's cumsum(p)[-1] (plain sequential sum).
inline double cumsum_last(const double* p, Index n) {
  double c = 0.0;
  for (Index i = 0; i < n; ++i) c += p[i];
  return c;
}

/// searchsorted(cumsum(p) / total, u, side='right') for a non-decreasing cdf.
inline Index searchsorted_cdf(const double* p, Index n, double total, double u) {
  double c = 0.0;
  for (Index i = 0; i < n; ++i) {
    c += p[i];
    if (c / total > u) return i;
  }
  return n;  // unreachable for u < 1 since the last entry is total / total = 1
}

/// Smallest all-ones mask >= v.
inline std::uint64_t gen_mask(std::uint64_t v) {
  v |= v >> 1;
  v |= v >> 2;
  v |= v >> 4;
  v |= v >> 8;
  v |= v >> 16;
  v |= v >> 32;
  return v;
}

/// One value in [0, rng], numpy's masked method (legacy RandomState.randint).
template <class G>
std::uint64_t bounded_masked(G& g, std::uint64_t rng) {
  if (rng == 0) return 0;
  if (rng <= 0xFFFFFFFFull) {
    if (rng == 0xFFFFFFFFull) return g.next32();
    const std::uint32_t mask = static_cast<std::uint32_t>(gen_mask(rng));
    std::uint32_t v;
    while ((v = (g.next32() & mask)) > rng) {
    }
    return v;
  }
  if (rng == std::numeric_limits<std::uint64_t>::max()) return g.next64();
  const std::uint64_t mask = gen_mask(rng);
  std::uint64_t v;
  while ((v = (g.next64() & mask)) > rng) {
  }
  return v;
}

/// One value in [0, rng], numpy's Lemire method (Generator.integers).
template <class G>
std::uint64_t bounded_lemire(G& g, std::uint64_t rng) {
  if (rng == 0) return 0;
  if (rng <= 0xFFFFFFFFull) {
    if (rng == 0xFFFFFFFFull) return g.next32();
    const std::uint32_t excl = static_cast<std::uint32_t>(rng) + 1u;
    std::uint64_t m = static_cast<std::uint64_t>(g.next32()) * excl;
    std::uint32_t left = static_cast<std::uint32_t>(m);
    if (left < excl) {
      const std::uint32_t threshold = (0xFFFFFFFFu - static_cast<std::uint32_t>(rng)) % excl;
      while (left < threshold) {
        m = static_cast<std::uint64_t>(g.next32()) * excl;
        left = static_cast<std::uint32_t>(m);
      }
    }
    return m >> 32;
  }
  if (rng == std::numeric_limits<std::uint64_t>::max()) return g.next64();
  const std::uint64_t excl = rng + 1;
  uint128 m = static_cast<uint128>(g.next64()) * excl;
  std::uint64_t left = static_cast<std::uint64_t>(m);
  if (left < excl) {
    const std::uint64_t threshold = (std::numeric_limits<std::uint64_t>::max() - rng) % excl;
    while (left < threshold) {
      m = static_cast<uint128>(g.next64()) * excl;
      left = static_cast<std::uint64_t>(m);
    }
  }
  return static_cast<std::uint64_t>(m >> 64);
}

/// numpy `random_interval`: masked draw in [0, max] (32-bit draws while max < 2^32).
template <class G>
std::uint64_t random_interval(G& g, std::uint64_t max) {
  if (max == 0) return 0;
  const std::uint64_t mask = gen_mask(max);
  std::uint64_t v;
  if (max <= 0xFFFFFFFFull) {
    while ((v = (g.next32() & mask)) > max) {
    }
  } else {
    while ((v = (g.next64() & mask)) > max) {
    }
  }
  return v;
}

}  // namespace synthrl::np::detail
