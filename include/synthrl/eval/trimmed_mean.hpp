#pragma once
/// @file eval/trimmed_mean.hpp
/// Trimmed mean and interquartile mean (IQM) of n scores. With x_(0) <= ... <= x_(n-1) sorted,
///
///   k = floor(p n)                       (the double product p·n truncated: whole scores only)
///   trimmed_mean_p(x) = 1/(n - 2k) · sum_{i=k}^{n-k-1} x_(i),    0 <= p < 1/2
///   IQM(x) = trimmed_mean_{1/4}(x)
///
/// A fractional boundary is never split: k scores are dropped from each end, so the IQM of
/// n = 5 averages 3 scores (k = 1), of n = 6 averages 4, of n = 3 averages all 3 (k = 0). This is
/// the rule tools/stats_oracle.py uses (tests/data/eval/stats_golden.txt).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "synthrl/core/check.hpp"

namespace synthrl {

/// Mean of the scores left after dropping floor(p n) of the lowest and of the highest.
inline double trimmed_mean(std::span<const double> x, double proportion_to_cut) {
  constexpr const char* where = "trimmed_mean";
  require(!x.empty(), where, "scores", 0, ">= 1 score");
  require(proportion_to_cut >= 0.0 && proportion_to_cut < 0.5, where, "proportion_to_cut",
          proportion_to_cut, "in [0, 0.5)");
  for (std::size_t i = 0; i < x.size(); ++i)
    require(std::isfinite(x[i]), where, "score " + std::to_string(i), x[i], "a finite score");
  std::vector<double> sorted(x.begin(), x.end());
  std::sort(sorted.begin(), sorted.end());
  const auto k = static_cast<std::size_t>(proportion_to_cut * static_cast<double>(x.size()));
  double sum = 0.0;
  for (std::size_t i = k; i < sorted.size() - k; ++i) sum += sorted[i];
  return sum / static_cast<double>(sorted.size() - 2 * k);
}

/// IQM = trimmed_mean_{0.25}: the mean of the middle 50% of the scores (whole scores only).
inline double interquartile_mean(std::span<const double> x) { return trimmed_mean(x, 0.25); }

}  // namespace synthrl
