#pragma once
/// @file eval/probability_of_improvement.hpp
/// Probability of improvement of a variant X over a baseline Y on T tasks (eval/task_scores.hpp):
///
///   P_t(X > Y) = 1/(n_t m_t) · sum_{i < n_t} sum_{j < m_t} S(x_{t,i}, y_{t,j}),
///                S(x, y) = 1 if x > y, 1/2 if x = y, 0 if x < y     (Mann-Whitney U / (n m))
///   P(X > Y)   = 1/T · sum_t P_t(X > Y)
///
/// the chance that a random run of X beats a random run of Y on a random task (ties count half).
/// P(X > Y) + P(Y > X) = 1, and P = 1/2 when X and Y hold the same scores. Its CI resamples the
/// runs of X and the runs of Y independently within each task (eval/bootstrap.hpp).

#include <cstddef>
#include <span>
#include <string>

#include "synthrl/core/check.hpp"
#include "synthrl/eval/bootstrap.hpp"
#include "synthrl/eval/task_scores.hpp"

namespace synthrl {

namespace improvement_detail {
// 2 U = sum_i sum_j 2 S(x_i, y_j): 2 per win, 1 per tie, an exact integer in double.
inline double mann_whitney_u2(std::span<const double> x, std::span<const double> y) {
  double u2 = 0.0;
  for (double a : x)
    for (double b : y) u2 += a > b ? 2.0 : (a == b ? 1.0 : 0.0);
  return u2;
}
inline double probability(std::span<const double> x, std::span<const double> y) {
  const double pairs = static_cast<double>(x.size()) * static_cast<double>(y.size());
  return mann_whitney_u2(x, y) / (2.0 * pairs);
}
}  // namespace improvement_detail

/// P_t(X > Y) of one task: the Mann-Whitney statistic U / (n m), ties counted 1/2.
inline double mann_whitney_probability(std::span<const double> x, std::span<const double> y) {
  check_task_scores("mann_whitney_probability", {{x.begin(), x.end()}}, "X");
  check_task_scores("mann_whitney_probability", {{y.begin(), y.end()}}, "Y");
  return improvement_detail::probability(x, y);
}

/// P(X > Y): the mean over tasks of P_t(X > Y). X and Y must have the same tasks, in order.
inline double probability_of_improvement(const TaskScores& x, const TaskScores& y) {
  check_task_scores("probability_of_improvement", x, "X");
  check_task_scores("probability_of_improvement", y, "Y");
  require(x.size() == y.size(), "probability_of_improvement", "tasks of X and Y", x.size(),
          std::to_string(y.size()) + " (the tasks of Y)");
  double sum = 0.0;
  for (std::size_t t = 0; t < x.size(); ++t) sum += improvement_detail::probability(x[t], y[t]);
  return sum / static_cast<double>(x.size());
}

/// P(X > Y) with its stratified-bootstrap percentile CI (X and Y resampled independently).
inline Estimate probability_of_improvement_estimate(const TaskScores& x, const TaskScores& y,
                                                    const BootstrapOptions& options = {}) {
  require(x.size() == y.size(), "probability_of_improvement_estimate", "tasks of X and Y", x.size(),
          std::to_string(y.size()) + " (the tasks of Y)");
  return bootstrap_estimate(x, y, probability_of_improvement, options);
}

}  // namespace synthrl
