#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

#include "synthrl/eval/aggregate_metrics.hpp"
#include "synthrl/eval/escape.hpp"
#include "synthrl/eval/probability_of_improvement.hpp"
#include "synthrl/eval/report.hpp"
#include "synthrl/eval/speed_table.hpp"
#include "synthrl/eval/stats_table.hpp"

using namespace synthrl;

TEST_CASE("ResultTable: mean ± std over seeds, Average row, best marked", "[eval]") {
  std::vector<RunRecord> runs = {
      {"hopper-medium", "CQL", 0, 60},     {"hopper-medium", "CQL", 1, 70},
      {"hopper-medium", "CQL+MDP", 0, 80}, {"hopper-medium", "CQL+MDP", 1, 90},
      {"walker2d-medium", "CQL", 0, 50},   {"walker2d-medium", "CQL+MDP", 0, 40},
  };
  ResultTable t(runs, {"CQL", "CQL+MDP"});
  REQUIRE(t.variants() == std::vector<std::string>{"CQL", "CQL+MDP"});
  CHECK(t.cell("hopper-medium", "CQL").mean == 65);
  CHECK(t.cell("hopper-medium", "CQL").std == 5);  // population std (ddof = 0)
  CHECK(t.average("CQL+MDP").mean == Approx((85 + 40) / 2.0));
  const auto md = t.render("markdown", "Final");
  CHECK(md.find("| hopper-medium | 65.0 ± 5.0 | **85.0** ± 5.0 |") != std::string::npos);
  CHECK(md.find("| walker2d-medium | **50.0** ± 0.0 | 40.0 ± 0.0 |") != std::string::npos);
  CHECK(md.find("| Average | 57.5 ± 2.5 | **62.5** ± 2.5 |") != std::string::npos);
  const auto tex = t.render("latex", "Final");
  CHECK(tex.find("\\textbf{85.0} $\\pm$ 5.0") != std::string::npos);
  const auto csv = t.render("csv", "Final");
  CHECK(csv.find("hopper-medium,CQL+MDP,85,5,2,1") != std::string::npos);
  CHECK_THROWS_AS(t.render("html", "Final"), InvalidArgument);
}

TEST_CASE("updates_to_reach: first evaluation at or above the target", "[eval]") {
  std::vector<std::pair<std::int64_t, double>> c = {{1000, 10}, {2000, 45}, {3000, 44}, {4000, 60}};
  CHECK(updates_to_reach(c, 45) == 2000);
  CHECK(updates_to_reach(c, 61) == -1);
}

TEST_CASE("default_baseline: the first variant without '+', else the first", "[eval]") {
  CHECK(default_baseline({"CQL", "CQL+IID", "CQL+MDP"}) == "CQL");
  CHECK(default_baseline({"CQL+MDP", "DT", "DT frac0.5"}) == "DT");
  CHECK(default_baseline({"A+x", "B+y"}) == "A+x");
  CHECK(default_baseline({}).empty());
}

TEST_CASE("escape: LaTeX, markdown and CSV labels", "[eval]") {
  CHECK(latex_escape("a_b%c&d#e$f{g}h~i^j\\k") ==
        "a\\_b\\%c\\&d\\#e\\$f\\{g\\}h\\textasciitilde{}i\\textasciicircum{}j\\textbackslash{}k");
  CHECK(latex_escape("CQL+MDP frac0.5\nx") == "CQL+MDP frac0.5 x");
  CHECK(markdown_cell("a|b") == "a\\|b");
  CHECK(csv_field("plain") == "plain");
  CHECK(csv_field("a,\"b\"") == "\"a,\"\"b\"\"\"");
  const std::vector<RunRecord> runs = {{"hop_per", "CQL&co", 0, 1}, {"hop_per", "CQL&co", 1, 2}};
  const auto tex = ResultTable(runs).render("latex", "Final 100%");
  CHECK(tex.find("Final 100\\% & CQL\\&co \\\\") != std::string::npos);
  CHECK(tex.find("hop\\_per & \\textbf{1.5} $\\pm$ 0.5") != std::string::npos);
  const std::vector<RunRecord> fr = {{"hop_per", "CQL&co", 0, 1, 0.5}};
  const auto ratio = RatioTable(fr).render("latex", "Final");
  CHECK(ratio.find("\\multicolumn{1}{c}{CQL\\&co}") != std::string::npos);
  CHECK(ratio.find("hop\\_per & ") != std::string::npos);
}

TEST_CASE("StatsTable: every cell is its runs' sorted scores through the library", "[eval]") {
  // Two datasets; B on "b" has 3 runs, A on "a" has 4 listed out of order.
  const std::vector<RunRecord> runs = {
      {"a", "A", 0, 40},   {"a", "A", 1, 10},   {"a", "A", 2, 30},   {"a", "A", 3, 20},
      {"a", "A+x", 0, 35}, {"a", "A+x", 1, 45}, {"a", "A+x", 2, 25}, {"b", "A", 0, 70},
      {"b", "A", 1, 90},   {"b", "A+x", 0, 80}, {"b", "A+x", 1, 95}, {"b", "A+x", 2, 60},
      {"c", "A", 0, 5}};
  BootstrapOptions o;
  o.resamples = 300;
  o.seed = 9;
  const StatsTable t(runs, "A", o);
  REQUIRE(t.variants() == std::vector<std::string>{"A", "A+x"});
  REQUIRE(t.rows().size() == 3 * 2 + 2);
  const TaskScores a_a = {{10, 20, 30, 40}}, a_x = {{25, 35, 45}};
  const auto& ax = t.row("a", "A+x");
  CHECK(ax.runs == 3);
  const auto iqm = bootstrap_estimate(a_x, aggregate_iqm, o);
  REQUIRE(ax.iqm);
  CHECK(ax.iqm->point == 35);  // n = 3: nothing dropped
  CHECK(ax.iqm->lower == iqm.lower);
  CHECK(ax.iqm->upper == iqm.upper);
  REQUIRE(ax.improvement);
  // P(A+x > A) on a: 25 beats 2, 35 beats 3, 45 beats 4 of 4 -> 9/12.
  CHECK(ax.improvement->point == 0.75);
  CHECK(ax.improvement->lower == probability_of_improvement_estimate(a_x, a_a, o).lower);
  CHECK(t.row("a", "A").iqm->point == 25);  // n = 4: (20 + 30)/2
  CHECK(!t.row("a", "A").improvement);
  CHECK(!t.row("c", "A+x").iqm);
  CHECK(t.row("c", "A+x").runs == 0);
  // A+x lacks c: no aggregate; A's aggregate pools a, b, c: {5,10,20,30,40,70,90} -> k = 1.
  CHECK(!t.all_datasets("A+x").iqm);
  CHECK(t.all_datasets("A").runs == 7);
  CHECK(t.all_datasets("A").iqm->point == Approx((10 + 20 + 30 + 40 + 70) / 5.0));
  const TaskScores all_a = {{10, 20, 30, 40}, {70, 90}, {5}};
  CHECK(t.all_datasets("A").iqm->upper == bootstrap_estimate(all_a, aggregate_iqm, o).upper);
  // The same runs in another order give the same table, to the byte.
  auto reversed = runs;
  std::reverse(reversed.begin(), reversed.end());
  CHECK(StatsTable(reversed, "A", o).render("csv", "Final") == t.render("csv", "Final"));
  CHECK(t.render("markdown", "Final").find("| a | A+x | 3 | 35.0 [") != std::string::npos);
  CHECK_THROWS_AS(StatsTable(runs, "B", o), InvalidArgument);
  CHECK_THROWS_AS(t.render("html", "Final"), InvalidArgument);
  CHECK_THROWS_AS(StatsTable({{"a", "A", 0, std::nan("")}}, "A", o), InvalidArgument);
  o.resamples = 0;
  CHECK_THROWS_AS(StatsTable(runs, "A", o), InvalidArgument);
}

TEST_CASE("SpeedTable: first update of the mean curve at 90% of the baseline's final", "[eval]") {
  // Baseline finals 40 and 60 -> target 0.9 * 50 = 45. B's mean curve: (30+40)/2 = 35 at 100,
  // (50+42)/2 = 46 at 200 -> 200; C never gets there; A's mean 20, 50 -> 200.
  const std::vector<CurveRecord> runs = {
      {"d", "A", {{100, 10}, {200, 40}}, 40}, {"d", "A", {{100, 30}, {200, 60}}, 60},
      {"d", "B", {{100, 30}, {200, 50}}, 0},  {"d", "B", {{100, 40}, {200, 42}}, 0},
      {"d", "C", {{100, 44.9}}, 0},           {"e", "B", {{100, 1}}, 0}};
  const SpeedTable t(runs, "A");
  CHECK(*t.target("d") == Approx(45));
  CHECK(!t.target("e"));
  CHECK(t.entry("d", "B").updates == std::optional<std::int64_t>(200));
  CHECK(t.entry("d", "A").updates == std::optional<std::int64_t>(200));
  CHECK(!t.entry("d", "C").updates);
  CHECK(t.entry("d", "C").has_runs);
  CHECK(!t.entry("e", "A").has_runs);
  const auto md = t.render("markdown");
  CHECK(md.find("| updates to 90% of A final | A | B | C |") != std::string::npos);
  CHECK(md.find("| d | 200 | 200 | not reached |") != std::string::npos);
  CHECK(md.find("| e | - | - | - |") != std::string::npos);
  CHECK(t.render("csv").find("d,C,45,,0\n") != std::string::npos);
  CHECK(t.render("latex").find("d & 200 & 200 & not reached \\\\") != std::string::npos);
  CHECK(SpeedTable(runs, "B", 0.5).entry("d", "C").updates == std::optional<std::int64_t>(100));
  CHECK_THROWS_AS(SpeedTable(runs, "Z"), InvalidArgument);
  CHECK_THROWS_AS(SpeedTable(runs, "A", 0.0), InvalidArgument);
}
