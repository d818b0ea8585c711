// D4RL normalised scores, reference lookup by env/dataset name, final and best summaries.
#include <catch2/catch.hpp>

#include <vector>

#include "synthrl/eval/scores.hpp"

using namespace synthrl;

TEST_CASE("Scores: D4RL reference table by env and dataset name", "[eval]") {
  const auto h = reference_scores("hopper-medium-v2");
  CHECK(h.min == -20.272305);
  CHECK(h.max == 3234.3);
  CHECK(reference_scores("halfcheetah").min == -280.178953);
  CHECK(reference_scores("HalfCheetah-v3").max == 12135.0);
  CHECK(reference_scores("walker2d-medium-replay-v2").min == 1.629008);
  CHECK(reference_scores("ant-expert-v2").max == 3879.7);
  CHECK(reference_scores("antmaze-large-diverse-v2").max == 1.0);
  CHECK(reference_scores("maze2d-umaze-v1").min == 23.85);
  CHECK(reference_scores("maze2d-umaze-dense-v1").min == 68.537689);
  CHECK(reference_scores("maze2d-large-dense-v1").max == 303.4857382709002);
  CHECK(reference_scores("pen-human-v1").min == 96.262799);
  CHECK(reference_scores("door-cloned-v0").min == -56.512833);
  CHECK(reference_scores("kitchen-mixed-v0").max == 4.0);
  CHECK(reference_scores("minigrid-fourrooms-v0").min == 0.01442);
  CHECK(reference_scores("Pendulum-v1").min == -1239.75);  // our measured random / expert returns
  CHECK(reference_scores("pendulum").max == -148.73);
  CHECK(reference_scores("MountainCarContinuous-v0").max == reference_scores("mountaincar").max);
  CHECK_FALSE(find_reference_scores("cartpole-v1").has_value());
  CHECK_FALSE(find_reference_scores("maze2d-huge-v1").has_value());
  CHECK_THROWS_AS(reference_scores("nonsense"), InvalidArgument);
}

TEST_CASE("Scores: normalisation maps min to 0 and max to 100", "[eval]") {
  CHECK(normalized_score(-20.272305, "hopper") == 0.0);
  CHECK(normalized_score(3234.3, "hopper") == Approx(100.0).epsilon(1e-14));
  // A hand-checked value: 100 * (1000 + 280.178953) / (12135 + 280.178953).
  CHECK(normalized_score(1000.0, "halfcheetah-medium-v2") ==
        Approx(100.0 * 1280.178953 / 12415.178953).epsilon(1e-14));
  CHECK(normalized_score(5.0, ReferenceScores{0.0, 10.0}) == 50.0);
  CHECK_THROWS_AS(normalized_score(1.0, ReferenceScores{1.0, 1.0}), InvalidArgument);
}

TEST_CASE("Scores: final is the mean of the last four, best the maximum", "[eval]") {
  const std::vector<double> ev{10, 80, 20, 30, 40, 50};
  CHECK(final_score(ev) == Approx(35.0));
  CHECK(best_score(ev) == 80.0);
  const std::vector<double> two{3, 5};
  CHECK(final_score(two) == 4.0);
  const std::vector<double> none;
  CHECK_THROWS_AS(final_score(none), InvalidArgument);
  CHECK_THROWS_AS(best_score(none), InvalidArgument);
}
