#pragma once
/// @file eval/bootstrap.hpp
/// Stratified bootstrap confidence intervals of a statistic of a score table
/// (eval/task_scores.hpp).
///
///   resample:  for each task t on its own, n_t runs drawn uniformly with replacement from the
///              n_t runs of task t: x*_{t,i} = x_{t,J}, J ~ U{0, ..., n_t - 1}; tasks never mix
///   replicates: theta*_b = theta(x*_b), b = 0 .. B-1
///   percentile CI at level c: [Q(alpha), Q(1 - alpha)], alpha = (1 - c)/2, with Q the linearly
///              interpolated quantile of the sorted replicates theta*_(0) <= ... <= theta*_(B-1):
///              h = (B - 1) q, i = floor h, Q(q) = theta*_(i) + (h - i)(theta*_(i+1) - theta*_(i))
///
/// Two tables X, Y (a statistic theta(X, Y), e.g. the probability of improvement) are resampled
/// independently, each within its tasks. Draws come from Rng(seed) (core/rng.hpp) in the order
/// b = 0 .. B-1, then (X's tasks, then Y's) t = 0 .. T-1, then i = 0 .. n_t-1, J = below(n_t), so
/// a result depends only on the scores, their order, B and the seed, and is bit-reproducible.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/eval/task_scores.hpp"

namespace synthrl {

struct BootstrapOptions {
  std::size_t resamples = 2000;  ///< B >= 1
  double level = 0.95;           ///< confidence level c in (0, 1)
  std::uint64_t seed = 0;        ///< Rng(seed) draws the resamples
};

/// A point estimate with its percentile confidence interval [lower, upper].
struct Estimate {
  double point = 0.0, lower = 0.0, upper = 0.0;
};

inline void check_bootstrap_options(std::string_view where, const BootstrapOptions& options) {
  require(options.resamples >= 1, where, "bootstrap resamples", options.resamples, ">= 1");
  require(options.level > 0.0 && options.level < 1.0, where, "confidence level", options.level,
          "in (0, 1)");
}

/// Q(q) of ascending `sorted` (linear interpolation between order statistics, q in [0, 1]).
/// The last step is written as numpy's quantile writes it, so the two agree to the bit.
inline double quantile_linear(const std::vector<double>& sorted, double q) {
  require(!sorted.empty(), "quantile_linear", "values", 0, ">= 1 value");
  require(q >= 0.0 && q <= 1.0, "quantile_linear", "q", q, "in [0, 1]");
  const double h = static_cast<double>(sorted.size() - 1) * q;
  const double below = std::floor(h);
  const auto i = static_cast<std::size_t>(below);
  const std::size_t j = std::min(i + 1, sorted.size() - 1);
  const double gamma = h - below, a = sorted[i], b = sorted[j], diff = b - a;
  return gamma >= 0.5 ? b - diff * (1.0 - gamma) : a + diff * gamma;
}

/// [Q(alpha), Q(1 - alpha)] of the replicates, alpha = (1 - level)/2 (sorts `replicates`).
inline std::pair<double, double> percentile_interval(std::vector<double> replicates, double level) {
  require(level > 0.0 && level < 1.0, "percentile_interval", "confidence level", level,
          "in (0, 1)");
  std::sort(replicates.begin(), replicates.end());
  const double alpha = (1.0 - level) / 2.0;
  return {quantile_linear(replicates, alpha), quantile_linear(replicates, 1.0 - alpha)};
}

namespace bootstrap_detail {
// out[t][i] = scores[t][J], J = rng.below(n_t), for every task t and run i in order.
inline void resample_into(const TaskScores& scores, Rng& rng, TaskScores& out) {
  for (std::size_t t = 0; t < scores.size(); ++t)
    for (std::size_t i = 0; i < scores[t].size(); ++i)
      out[t][i] = scores[t][rng.below(scores[t].size())];
}
}  // namespace bootstrap_detail

/// theta*_b of B stratified resamples of `scores`, in draw order.
template <class Statistic>
requires std::invocable<Statistic&, const TaskScores&> std::vector<double> bootstrap_replicates(
    const TaskScores& scores, Statistic statistic, const BootstrapOptions& options = {}) {
  check_task_scores("bootstrap_replicates", scores);
  check_bootstrap_options("bootstrap_replicates", options);
  Rng rng(options.seed);
  TaskScores resample = scores;
  std::vector<double> replicates(options.resamples);
  for (auto& r : replicates) {
    bootstrap_detail::resample_into(scores, rng, resample);
    r = statistic(static_cast<const TaskScores&>(resample));
  }
  return replicates;
}

/// theta*_b of B resamples of X and Y, each stratified by task, independent of each other.
template <class Statistic>
requires std::invocable<Statistic&, const TaskScores&, const TaskScores&> std::vector<double>
bootstrap_replicates(const TaskScores& x, const TaskScores& y, Statistic statistic,
                     const BootstrapOptions& options = {}) {
  check_task_scores("bootstrap_replicates", x, "X");
  check_task_scores("bootstrap_replicates", y, "Y");
  check_bootstrap_options("bootstrap_replicates", options);
  Rng rng(options.seed);
  TaskScores rx = x, ry = y;
  std::vector<double> replicates(options.resamples);
  for (auto& r : replicates) {
    bootstrap_detail::resample_into(x, rng, rx);
    bootstrap_detail::resample_into(y, rng, ry);
    r = statistic(static_cast<const TaskScores&>(rx), static_cast<const TaskScores&>(ry));
  }
  return replicates;
}

/// theta(scores) with its stratified-bootstrap percentile CI.
template <class Statistic>
requires std::invocable<Statistic&, const TaskScores&> Estimate bootstrap_estimate(
    const TaskScores& scores, Statistic statistic, const BootstrapOptions& options = {}) {
  const auto [lower, upper] =
      percentile_interval(bootstrap_replicates(scores, statistic, options), options.level);
  return {statistic(scores), lower, upper};
}

/// theta(X, Y) with its percentile CI from independent stratified resamples of X and Y.
template <class Statistic>
requires std::invocable<Statistic&, const TaskScores&, const TaskScores&> Estimate
bootstrap_estimate(const TaskScores& x, const TaskScores& y, Statistic statistic,
                   const BootstrapOptions& options = {}) {
  const auto [lower, upper] =
      percentile_interval(bootstrap_replicates(x, y, statistic, options), options.level);
  return {statistic(x, y), lower, upper};
}

}  // namespace synthrl
