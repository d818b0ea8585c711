#include <catch2/catch.hpp>

#include "synthrl/eval/report.hpp"

using namespace synthrl;

TEST_CASE("ResultTable: mean ± std over seeds, Average row, best marked", "[eval]") {
  std::vector<RunRecord> runs = {
      {"hopper-medium", "CQL", 0, 60}, {"hopper-medium", "CQL", 1, 70},
      {"hopper-medium", "CQL+MDP", 0, 80}, {"hopper-medium", "CQL+MDP", 1, 90},
      {"walker2d-medium", "CQL", 0, 50}, {"walker2d-medium", "CQL+MDP", 0, 40},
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
