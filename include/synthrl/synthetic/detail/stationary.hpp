#pragma once
/// @file synthetic/detail/stationary.hpp
/// Stationary distribution pi of a finite Markov chain: pi T = pi, sum pi = 1 (float64).
///
///   gth_stationary(T)   T: (m, m) row-stochastic, dense. Grassmann-Taksar-Heyman state
///                       reduction (no subtractions, accurate for nearly reducible chains):
///                         for k = m-1 .. 1:  s_k = sum_{j<k} T[k, j];  for i, j < k:
///                                            T[i, k] /= s_k;  T[i, j] += T[i, k] T[k, j]
///                         x_0 = 1;  x_k = sum_{i<k} x_i T[i, k];  pi = x / sum x
///                       O(m^3) time, m^2 memory. s_k = 0: states >= k cannot reach the others
///                       (no unique pi): NumericalError.
///   power_stationary    lazy power iteration pi <- (pi + pi T) / 2 from the uniform pi, for chains
///                       too large to hold densely; `apply(pi, out)` computes out = pi T. Stops at
///                       ||pi T - pi||_1 <= tolerance (the halving makes periodic chains converge).
/// Both return pi; `residual` is ||pi T - pi||_1 of the returned pi.

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl::detail {

/// sum_i |x_i - y_i|. x, y: (m,)
inline double l1_distance(std::span<const double> x, std::span<const double> y) {
  double d = 0;
  for (std::size_t i = 0; i < x.size(); ++i) d += std::abs(x[i] - y[i]);
  return d;
}

/// pi of the dense chain `T` (m, m), taken by value (the reduction works in place).
inline std::vector<double> gth_stationary(Mat<double> T, std::string_view where) {
  const Index m = T.rows();
  for (Index k = m - 1; k >= 1; --k) {
    double s = 0;
    for (Index j = 0; j < k; ++j) s += T(k, j);
    if (!(s > 0))
      fail<NumericalError>(where,
                           "probability of leaving context " + std::to_string(k) +
                               " for a lower one after reduction",
                           s, "> 0 (an irreducible chain with one stationary distribution)");
    for (Index i = 0; i < k; ++i) T(i, k) /= s;
    for (Index i = 0; i < k; ++i) {
      const double t = T(i, k);
      if (t != 0) T.row(i).head(k) += t * T.row(k).head(k);
    }
  }
  std::vector<double> x(static_cast<std::size_t>(m), 0.0);
  x[0] = 1;
  double total = 1;
  for (Index k = 1; k < m; ++k) {
    double v = 0;
    for (Index i = 0; i < k; ++i) v += x[static_cast<std::size_t>(i)] * T(i, k);
    x[static_cast<std::size_t>(k)] = v;
    total += v;
  }
  for (double& v : x) v /= total;
  return x;
}

/// pi by lazy power iteration; `apply(pi, out)` sets out = pi T (both (m,)). Returns pi and
/// its residual; NumericalError when `max_iterations` do not reach `tolerance`.
template <class Apply>
std::vector<double> power_stationary(Index m, Apply&& apply, double tolerance, Index max_iterations,
                                     double& residual, std::string_view where) {
  std::vector<double> pi(static_cast<std::size_t>(m), 1.0 / static_cast<double>(m));
  std::vector<double> next(pi.size());
  for (Index it = 0; it <= max_iterations; ++it) {
    apply(std::span<const double>(pi), std::span<double>(next));
    residual = l1_distance(pi, next);
    if (residual <= tolerance) return pi;
    for (std::size_t i = 0; i < pi.size(); ++i) pi[i] = 0.5 * (pi[i] + next[i]);
  }
  fail<NumericalError>(where,
                       "||pi T - pi||_1 after " + std::to_string(max_iterations) +
                           " power iterations (raise FloorLimits::max_power_iterations or "
                           "max_direct_contexts)",
                       residual, "<= " + std::to_string(tolerance));
}

}  // namespace synthrl::detail
