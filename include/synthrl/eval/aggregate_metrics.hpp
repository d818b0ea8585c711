#pragma once
/// @file eval/aggregate_metrics.hpp
/// Aggregate metrics of a score table over T tasks x n_t runs (eval/task_scores.hpp). With
/// m_t = 1/n_t · sum_i x_{t,i} the mean score of task t and N = sum_t n_t:
///
///   IQM             = IQM of the N scores pooled over tasks and runs (eval/trimmed_mean.hpp)
///   mean            = 1/T · sum_t m_t
///   median          = median over tasks of m_t (the mean of the two middle ones for even T)
///   optimality gap  = 1/T · sum_t 1/n_t · sum_i max(gamma - x_{t,i}, 0)
///
/// With equal run counts n_t = n, the IQM, mean and optimality gap are those of the T·n pooled
/// scores; with unequal counts the IQM weighs a task by its runs, the mean and gap weigh tasks
/// equally. gamma is the score that counts as optimal (100 for normalised scores).

#include <algorithm>
#include <cmath>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/eval/task_scores.hpp"
#include "synthrl/eval/trimmed_mean.hpp"

namespace synthrl {

namespace aggregate_detail {
inline std::vector<double> task_means(const TaskScores& scores) {
  std::vector<double> means;
  for (const auto& task : scores) {
    double sum = 0.0;
    for (double x : task) sum += x;
    means.push_back(sum / static_cast<double>(task.size()));
  }
  return means;
}
}  // namespace aggregate_detail

/// IQM of all scores pooled over tasks and runs.
inline double aggregate_iqm(const TaskScores& scores) {
  check_task_scores("aggregate_iqm", scores);
  return interquartile_mean(pooled_scores(scores));
}

/// Mean over tasks of the per-task mean scores.
inline double aggregate_mean(const TaskScores& scores) {
  check_task_scores("aggregate_mean", scores);
  double sum = 0.0;
  for (double m : aggregate_detail::task_means(scores)) sum += m;
  return sum / static_cast<double>(scores.size());
}

/// Median over tasks of the per-task mean scores.
inline double aggregate_median(const TaskScores& scores) {
  check_task_scores("aggregate_median", scores);
  auto means = aggregate_detail::task_means(scores);
  std::sort(means.begin(), means.end());
  const std::size_t t = means.size();
  return t % 2 ? means[t / 2] : 0.5 * (means[t / 2 - 1] + means[t / 2]);
}

/// Mean over tasks of the per-task mean shortfall max(gamma - x, 0) below the optimal score.
inline double optimality_gap(const TaskScores& scores, double gamma = 100.0) {
  check_task_scores("optimality_gap", scores);
  require(std::isfinite(gamma), "optimality_gap", "gamma", gamma, "a finite score");
  double sum = 0.0;
  for (const auto& task : scores) {
    double gap = 0.0;
    for (double x : task) gap += std::max(gamma - x, 0.0);
    sum += gap / static_cast<double>(task.size());
  }
  return sum / static_cast<double>(scores.size());
}

}  // namespace synthrl
