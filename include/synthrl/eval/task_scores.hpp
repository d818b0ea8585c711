#pragma once
/// @file eval/task_scores.hpp
/// Scores of runs grouped by task, the input of the aggregate metrics (eval/aggregate_metrics.hpp),
/// the stratified bootstrap (eval/bootstrap.hpp) and the probability of improvement
/// (eval/probability_of_improvement.hpp):
///
///   scores[t][i] = score x_{t,i} of run i on task t,   t < T,  i < n_t
///
/// T >= 1 tasks (datasets), n_t >= 1 runs (seeds) each; the run counts may differ between tasks.

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "synthrl/core/check.hpp"

namespace synthrl {

/// scores[t] = the scores of the runs on task t.
using TaskScores = std::vector<std::vector<double>>;

/// Throws InvalidArgument unless `scores` has a task, every task a run, and every score is finite.
inline void check_task_scores(std::string_view where, const TaskScores& scores,
                              std::string_view name = "scores") {
  require(!scores.empty(), where, std::string(name) + " tasks", 0, ">= 1 task");
  for (std::size_t t = 0; t < scores.size(); ++t) {
    const std::string task = std::string(name) + " of task " + std::to_string(t);
    require(!scores[t].empty(), where, task + ": runs", 0, ">= 1 run");
    for (std::size_t i = 0; i < scores[t].size(); ++i)
      require(std::isfinite(scores[t][i]), where, task + ", run " + std::to_string(i), scores[t][i],
              "a finite score");
  }
}

/// N = sum_t n_t.
inline std::size_t total_runs(const TaskScores& scores) {
  std::size_t n = 0;
  for (const auto& task : scores) n += task.size();
  return n;
}

/// All N scores in one list, task 0's runs first.
inline std::vector<double> pooled_scores(const TaskScores& scores) {
  std::vector<double> all;
  all.reserve(total_runs(scores));
  for (const auto& task : scores) all.insert(all.end(), task.begin(), task.end());
  return all;
}

}  // namespace synthrl
