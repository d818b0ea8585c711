#pragma once
/// @file core/run_metrics.hpp
/// The paper's two metrics of one run, over its evaluation scores e_1..e_n in order
/// (docs/reference.md section 6.4):
///   final = mean(e_{n-3..n})   (the mean of the last four; of all when n < 4)
///   best  = max_i e_i

#include <algorithm>
#include <span>

#include "synthrl/core/check.hpp"

namespace synthrl {

/// Mean of the last four evaluations (fewer if the run has fewer).
inline double final_score(std::span<const double> evaluations) {
  require(!evaluations.empty(), "final_score", "evaluations", 0, ">= 1");
  const std::size_t n = std::min<std::size_t>(4, evaluations.size());
  double s = 0;
  for (std::size_t i = evaluations.size() - n; i < evaluations.size(); ++i) s += evaluations[i];
  return s / static_cast<double>(n);
}

/// Best evaluation.
inline double best_score(std::span<const double> evaluations) {
  require(!evaluations.empty(), "best_score", "evaluations", 0, ">= 1");
  return *std::max_element(evaluations.begin(), evaluations.end());
}

}  // namespace synthrl
