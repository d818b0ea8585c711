// eval/trimmed_mean.hpp, aggregate_metrics.hpp, bootstrap.hpp and probability_of_improvement.hpp
// against numpy (tools/stats_oracle.py -> tests/data/eval/stats_golden.txt): point estimates to
// 1e-12, bootstrap distributions within the oracle's Monte Carlo brackets, plus the properties a
// wrong bootstrap breaks (stratification, collapse on identical runs, 1/sqrt(n) widths).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "synthrl/core/rng.hpp"
#include "synthrl/eval/aggregate_metrics.hpp"
#include "synthrl/eval/bootstrap.hpp"
#include "synthrl/eval/probability_of_improvement.hpp"
#include "synthrl/eval/trimmed_mean.hpp"

using namespace synthrl;

namespace {

// One "<kind> <name> [args]" ... "end" block of the golden file.
struct Block {
  std::string kind, name;
  std::vector<std::string> args;
  TaskScores x, y;
  std::vector<std::pair<std::string, std::vector<double>>> entries;  // "<key> <numbers...>"

  std::vector<double> get(const std::string& key) const {
    for (const auto& [k, v] : entries)
      if (k == key) return v;
    FAIL("golden block " << name << " has no entry " << key);
    return {};
  }
};

std::vector<Block> read_golden() {
  std::ifstream in(std::string(SYNTHRL_TEST_DATA_DIR) + "/eval/stats_golden.txt");
  REQUIRE(in.good());
  std::vector<Block> blocks;
  std::string line;
  Block* open = nullptr;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (!open) {
      blocks.push_back({key, "", {}, {}, {}, {}});
      open = &blocks.back();
      ls >> open->name;
      for (std::string a; ls >> a;) open->args.push_back(a);
      continue;
    }
    if (key == "end") {
      open = nullptr;
      continue;
    }
    std::vector<double> values;
    for (std::string v; ls >> v;) values.push_back(std::stod(v));
    if (key == "x")
      open->x.push_back(values);
    else if (key == "y")
      open->y.push_back(values);
    else
      open->entries.emplace_back(key, values);
  }
  REQUIRE(open == nullptr);
  return blocks;
}

std::vector<Block> blocks_of(const std::string& kind) {
  std::vector<Block> out;
  for (const auto& b : read_golden())
    if (b.kind == kind) out.push_back(b);
  REQUIRE(!out.empty());
  return out;
}

// |got - want| <= 1e-12 max(1, |want|).
bool close(double got, double want) {
  return std::abs(got - want) <= 1e-12 * std::max(1.0, std::abs(want));
}

double sorted_quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return quantile_linear(v, q);
}

// Replicates of the statistic named in a bootstrap block ("iqm", "mean" or "poi").
std::vector<double> replicates_of(const Block& b, const BootstrapOptions& o) {
  const std::string& statistic = b.args.at(0);
  if (statistic == "iqm") return bootstrap_replicates(b.x, aggregate_iqm, o);
  if (statistic == "mean") return bootstrap_replicates(b.x, aggregate_mean, o);
  REQUIRE(statistic == "poi");
  return bootstrap_replicates(b.x, b.y, probability_of_improvement, o);
}

// Population mean and variance of the replicates and the standard error of that variance,
// sqrt((m4 - var^2) / B) with m4 the fourth central moment.
struct Moments {
  double mean = 0, var = 0, var_se = 0;
};
Moments moments(const std::vector<double>& r) {
  Moments m;
  const double n = static_cast<double>(r.size());
  for (double v : r) m.mean += v / n;
  double m4 = 0;
  for (double v : r) {
    m.var += (v - m.mean) * (v - m.mean) / n;
    m4 += std::pow(v - m.mean, 4) / n;
  }
  m.var_se = std::sqrt((m4 - m.var * m.var) / n);
  return m;
}

double width(const Estimate& e) { return e.upper - e.lower; }

TaskScores replicate_runs(const TaskScores& s, int times) {
  TaskScores out;
  for (const auto& task : s) {
    std::vector<double> runs;
    for (int k = 0; k < times; ++k) runs.insert(runs.end(), task.begin(), task.end());
    out.push_back(runs);
  }
  return out;
}

}  // namespace

TEST_CASE("stats: IQM, trimmed means, mean, median, optimality gap and P(X > Y) match numpy",
          "[eval][stats]") {
  const auto cases = blocks_of("point");
  CHECK(cases.size() == 7);
  for (const auto& c : cases) {
    INFO("case " << c.name);
    CHECK(close(aggregate_iqm(c.x), c.get("iqm")[0]));
    CHECK(close(interquartile_mean(pooled_scores(c.x)), c.get("iqm")[0]));
    for (const auto& [key, v] : c.entries)
      if (key == "trimmed_mean") {
        INFO("proportion " << v[0]);
        CHECK(close(trimmed_mean(pooled_scores(c.x), v[0]), v[1]));
      } else if (key == "optimality_gap") {
        INFO("gamma " << v[0]);
        CHECK(close(optimality_gap(c.x, v[0]), v[1]));
      }
    CHECK(close(aggregate_mean(c.x), c.get("mean")[0]));
    CHECK(close(aggregate_median(c.x), c.get("median")[0]));
    CHECK(close(probability_of_improvement(c.x, c.y), c.get("poi")[0]));
    CHECK(close(probability_of_improvement(c.y, c.x), 1.0 - c.get("poi")[0]));
  }
}

TEST_CASE("stats: trimmed mean drops whole scores, floor(p n) from each end", "[eval][stats]") {
  // n = 5: k = 1, mean of the middle 3; n = 6: k = 1, middle 4; n = 7: k = 1; n = 8: k = 2.
  CHECK(interquartile_mean(std::vector<double>{5, 1, 4, 2, 3}) == 3.0);
  CHECK(interquartile_mean(std::vector<double>{1, 2, 3, 4, 5, 100}) == 3.5);
  CHECK(interquartile_mean(std::vector<double>{0, 1, 2, 3, 4, 5, 600}) == 3.0);
  CHECK(interquartile_mean(std::vector<double>{-50, 0, 1, 2, 3, 4, 5, 600}) == 2.5);
  CHECK(interquartile_mean(std::vector<double>{7, 9, 20}) == 12.0);  // n = 3: k = 0, all three
}

TEST_CASE("stats: quantile_linear is numpy's linear quantile to the bit", "[eval][stats]") {
  for (const auto& c : blocks_of("quantile")) {
    INFO("case " << c.name);
    REQUIRE(std::is_sorted(c.x.at(0).begin(), c.x.at(0).end()));
    for (const auto& [key, v] : c.entries) {
      INFO("q " << v[0]);
      CHECK(quantile_linear(c.x[0], v[0]) == v[1]);
    }
  }
}

TEST_CASE("stats: bootstrap quantiles lie in numpy's Monte Carlo brackets", "[eval][stats]") {
  // The brackets are numpy's (or the exact distribution's) quantiles at q -/+ 5 sigma with
  // sigma^2 = q (1 - q) (1/B_cpp + 1/B_numpy): a matching bootstrap lands outside with
  // probability ~6e-7 per check (tools/stats_oracle.py).
  const auto cases = blocks_of("bootstrap");
  CHECK(cases.size() == 5);
  for (const auto& c : cases) {
    INFO("case " << c.name);
    BootstrapOptions o;
    o.resamples = std::stoul(c.args.at(1));
    o.seed = 7;
    auto reps = replicates_of(c, o);
    REQUIRE(reps.size() == o.resamples);
    std::sort(reps.begin(), reps.end());
    for (const auto& [key, v] : c.entries) {
      if (key != "bracket") continue;
      INFO("q " << v[0] << " in [" << v[1] << ", " << v[2] << "]");
      const double q = quantile_linear(reps, v[0]);
      CHECK(q >= v[1]);
      CHECK(q <= v[2]);
    }
  }
}

TEST_CASE("stats: the bootstrap is stratified (a pooled bootstrap misses the brackets)",
          "[eval][stats]") {
  Block strat;
  for (const auto& b : blocks_of("bootstrap"))
    if (b.name == "iqm_stratified") strat = b;
  REQUIRE(strat.x.size() == 2);
  // A bootstrap that mixes tasks: N runs drawn from all N pooled scores.
  const std::vector<double> all = pooled_scores(strat.x);
  Rng rng(7);
  std::vector<double> mixed;
  for (int b = 0; b < 20000; ++b) {
    TaskScores r = strat.x;
    for (auto& task : r)
      for (auto& v : task) v = all[rng.below(all.size())];
    mixed.push_back(aggregate_iqm(r));
  }
  const auto lo = strat.get("bracket");  // first bracket: q = 0.025
  REQUIRE(lo[0] == 0.025);
  CHECK(sorted_quantile(mixed, 0.025) < lo[1] - 10.0);

  // Mean of the per-task means: the stratified bootstrap variance is exactly
  // 1/T^2 sum_t sigma_t^2 / n_t (sigma^2 population variances) = 1/4 (8/5 + 8/5) = 0.8; mixing
  // tasks gives 1/T^2 sum_t sigma_pool^2 / n_t = 1/4 * 2 * 2124 / 5 = 212.4.
  BootstrapOptions o;
  o.resamples = 20000;
  o.seed = 11;
  const auto m = moments(bootstrap_replicates(strat.x, aggregate_mean, o));
  CHECK(std::abs(m.var - 0.8) < 5 * m.var_se);
  CHECK(std::abs(m.mean - 50.0) < 5 * std::sqrt(0.8 / 20000));
  CHECK(m.var < 2.0);
}

TEST_CASE("stats: the CI holds the point estimate and brackets the resample quantiles",
          "[eval][stats]") {
  BootstrapOptions o;
  o.resamples = 2000;
  for (const auto& c : blocks_of("point")) {
    INFO("case " << c.name);
    for (std::uint64_t seed : {0, 1, 2}) {
      o.seed = seed;
      const auto iqm = bootstrap_estimate(c.x, aggregate_iqm, o);
      const auto poi = probability_of_improvement_estimate(c.x, c.y, o);
      CHECK(iqm.point == aggregate_iqm(c.x));
      CHECK(poi.point == probability_of_improvement(c.x, c.y));
      CHECK(iqm.lower <= iqm.point);
      CHECK(iqm.point <= iqm.upper);
      CHECK(poi.lower <= poi.point);
      CHECK(poi.point <= poi.upper);
      const auto reps = bootstrap_replicates(c.x, aggregate_iqm, o);
      const double alpha = (1.0 - 0.95) / 2.0;
      CHECK(iqm.lower == sorted_quantile(reps, alpha));
      CHECK(iqm.upper == sorted_quantile(reps, 1.0 - alpha));
    }
  }
  // A nontrivial interval on a table with spread.
  const TaskScores s = {{10, 20, 30, 40, 50}, {60, 65, 70, 75, 80}};
  const auto e = bootstrap_estimate(s, aggregate_iqm, o);
  CHECK(e.lower < e.point - 1.0);
  CHECK(e.upper > e.point + 1.0);
  o.level = 0.5;
  const auto narrow = bootstrap_estimate(s, aggregate_iqm, o);
  CHECK(width(narrow) < 0.6 * width(e));
}

TEST_CASE("stats: identical runs collapse the CI to the point", "[eval][stats]") {
  const TaskScores x = {{30, 30, 30}, {70, 70, 70, 70}};
  const TaskScores y = {{20, 20}, {70, 70, 70}};
  BootstrapOptions o;
  o.resamples = 500;
  for (auto metric : {aggregate_iqm, aggregate_mean, aggregate_median}) {
    const auto e = bootstrap_estimate(x, metric, o);
    CHECK(e.lower == e.point);
    CHECK(e.upper == e.point);
  }
  const auto p = probability_of_improvement_estimate(x, y, o);
  CHECK(p.point == 0.75);  // task 0: 30 > 20 always (1); task 1: ties (1/2)
  CHECK(p.lower == 0.75);
  CHECK(p.upper == 0.75);
}

TEST_CASE("stats: CI width shrinks as 1/sqrt(n) when runs are replicated", "[eval][stats]") {
  const TaskScores s = {
      {12, 55, 31, 80, 47, 66}, {5, 90, 42, 61, 33, 70}, {25, 38, 77, 59, 84, 10}};
  BootstrapOptions o;
  o.resamples = 20000;
  o.seed = 3;
  const auto base_mean = bootstrap_estimate(s, aggregate_mean, o);
  const auto base_iqm = bootstrap_estimate(s, aggregate_iqm, o);
  // Replicating every run 4 (16) times keeps the point and the per-run spread and multiplies
  // n by 4 (16): the bootstrap std of the mean scales by exactly 1/2 (1/4).
  for (int times : {4, 16}) {
    INFO("runs replicated " << times << " times");
    const double expect = 1.0 / std::sqrt(static_cast<double>(times));
    const auto rep = replicate_runs(s, times);
    const auto mean = bootstrap_estimate(rep, aggregate_mean, o);
    const auto iqm = bootstrap_estimate(rep, aggregate_iqm, o);
    CHECK(mean.point == Approx(base_mean.point).epsilon(1e-12));
    CHECK(width(mean) / width(base_mean) == Approx(expect).epsilon(0.1));
    CHECK(width(iqm) / width(base_iqm) == Approx(expect).epsilon(0.2));
  }
}

TEST_CASE("stats: resamples follow the documented draw order, bit-reproducibly", "[eval][stats]") {
  const TaskScores s = {{1, 2, 3}, {10, 20}};
  BootstrapOptions o;
  o.resamples = 3;
  o.seed = 42;
  // Replicate b: task 0's 3 draws below(3), then task 1's 2 draws below(2), from Rng(42).
  Rng rng(42);
  std::vector<double> expect;
  for (int b = 0; b < 3; ++b) {
    double sum0 = 0, sum1 = 0;
    for (int i = 0; i < 3; ++i) sum0 += s[0][rng.below(3)];
    for (int i = 0; i < 2; ++i) sum1 += s[1][rng.below(2)];
    expect.push_back((sum0 / 3 + sum1 / 2) / 2);
  }
  CHECK(bootstrap_replicates(s, aggregate_mean, o) == expect);
  o.resamples = 2000;
  CHECK(bootstrap_replicates(s, aggregate_iqm, o) == bootstrap_replicates(s, aggregate_iqm, o));
  auto other = o;
  other.seed = 43;
  CHECK(bootstrap_replicates(s, aggregate_iqm, o) != bootstrap_replicates(s, aggregate_iqm, other));
}

TEST_CASE("stats: P(X > Y) is the tie-aware Mann-Whitney probability", "[eval][stats]") {
  CHECK(mann_whitney_probability(std::vector<double>{1, 2}, std::vector<double>{0}) == 1.0);
  CHECK(mann_whitney_probability(std::vector<double>{1, 2}, std::vector<double>{2, 3}) == 0.125);
  CHECK(mann_whitney_probability(std::vector<double>{5}, std::vector<double>{5}) == 0.5);
  // Task 0: 1 of 1 pairs won; task 1: 0 of 2 -> (1 + 0) / 2.
  CHECK(probability_of_improvement({{3}, {1}}, {{2}, {4, 5}}) == 0.5);
}

TEST_CASE("stats: invalid inputs throw InvalidArgument", "[eval][stats]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const TaskScores ok = {{1, 2}, {3}};
  CHECK_THROWS_AS(aggregate_iqm({}), InvalidArgument);
  CHECK_THROWS_AS(aggregate_mean({{1, 2}, {}}), InvalidArgument);
  CHECK_THROWS_AS(aggregate_median({{1, nan}}), InvalidArgument);
  CHECK_THROWS_AS(optimality_gap({{1, INFINITY}}), InvalidArgument);
  CHECK_THROWS_AS(interquartile_mean(std::vector<double>{}), InvalidArgument);
  CHECK_THROWS_AS(interquartile_mean(std::vector<double>{1, nan}), InvalidArgument);
  CHECK_THROWS_AS(trimmed_mean(std::vector<double>{1, 2}, 0.5), InvalidArgument);
  CHECK_THROWS_AS(trimmed_mean(std::vector<double>{1, 2}, -0.1), InvalidArgument);
  CHECK_THROWS_AS(probability_of_improvement(ok, {{1}}), InvalidArgument);
  CHECK_THROWS_AS(probability_of_improvement(ok, {{1}, {}}), InvalidArgument);
  CHECK_THROWS_AS(mann_whitney_probability(std::vector<double>{}, std::vector<double>{1}),
                  InvalidArgument);
  CHECK_THROWS_AS(mann_whitney_probability(std::vector<double>{1}, std::vector<double>{nan}),
                  InvalidArgument);
  CHECK_THROWS_AS(quantile_linear({}, 0.5), InvalidArgument);
  CHECK_THROWS_AS(quantile_linear({1.0}, 1.5), InvalidArgument);
  BootstrapOptions o;
  o.resamples = 0;
  CHECK_THROWS_AS(bootstrap_estimate(ok, aggregate_iqm, o), InvalidArgument);
  for (double level : {0.0, 1.0, -0.5, nan}) {
    INFO("level " << level);
    o.resamples = 10;
    o.level = level;
    CHECK_THROWS_AS(bootstrap_estimate(ok, aggregate_iqm, o), InvalidArgument);
    CHECK_THROWS_AS(probability_of_improvement_estimate(ok, ok, o), InvalidArgument);
  }
  o.level = 0.95;
  CHECK_THROWS_AS(bootstrap_estimate({}, aggregate_iqm, o), InvalidArgument);
  CHECK_THROWS_AS(probability_of_improvement_estimate(ok, {{1}}, o), InvalidArgument);
  CHECK_NOTHROW(bootstrap_estimate(ok, aggregate_iqm, o));
  try {
    aggregate_iqm({{1, 2}, {}});
    FAIL("no exception");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()).find("task 1") != std::string::npos);
  }
}
