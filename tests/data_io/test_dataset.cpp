// In-memory Dataset: episode boundaries, d4rl.qlearning_dataset semantics, return-to-go,
// observation statistics, fractions and validation (no HDF5 needed).
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "synthrl/data/dataset.hpp"

using namespace synthrl;

namespace {
/// N = 10 steps: obs[i] = (i, 10 + i), act[i] = i / 2, rew[i] = i + 1.
/// terminal at 2; timeout at 5; terminal and timeout at 7; steps 8-9 end with neither.
DatasetArrays hand_built(bool with_timeouts = true) {
  DatasetArrays a;
  const Index n = 10;
  a.observations.resize(n, 2);
  a.actions.resize(n, 1);
  a.rewards.resize(n);
  for (Index i = 0; i < n; ++i) {
    a.observations(i, 0) = static_cast<float>(i);
    a.observations(i, 1) = static_cast<float>(10 + i);
    a.actions(i, 0) = static_cast<float>(i) / 2;
    a.rewards[i] = static_cast<float>(i + 1);
  }
  a.terminals = {0, 0, 1, 0, 0, 0, 0, 1, 0, 0};
  if (with_timeouts) a.timeouts = {0, 0, 0, 0, 0, 1, 0, 1, 0, 0};
  std::vector<std::int32_t> q(n);
  for (Index i = 0; i < n; ++i) q[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(100 * i);
  a.extras.emplace("infos/qpos", NdArray::from(q, {static_cast<std::size_t>(n), 1}));
  a.extras.emplace("metadata/algorithm", NdArray::string("SAC"));
  return a;
}
}  // namespace

TEST_CASE("Dataset: episodes end at terminal or timeout, last may be unterminated", "[data]") {
  const Dataset d(hand_built());
  const auto& e = d.episodes();
  REQUIRE(e.size() == 4);
  CHECK((e[0].start == 0 && e[0].length == 3 && e[0].terminal && !e[0].timeout));
  CHECK((e[1].start == 3 && e[1].length == 3 && !e[1].terminal && e[1].timeout));
  CHECK((e[2].start == 6 && e[2].length == 2 && e[2].terminal && e[2].timeout));
  CHECK((e[3].start == 8 && e[3].length == 2 && !e[3].complete()));
  CHECK(d.episode_returns() == std::vector<double>{6, 15, 15, 19});
  CHECK(d.episode_lengths() == std::vector<Index>{3, 3, 2, 2});
  CHECK(d.complete_steps() == 8);
  REQUIRE(d.problems().size() == 2);  // both flags at step 7; unterminated tail
  CHECK_THAT(d.problems()[0], Catch::Contains("both terminal and timeout"));
  CHECK_THAT(d.problems()[1], Catch::Contains("neither"));
}

TEST_CASE("Dataset: qlearning_transitions matches d4rl.qlearning_dataset", "[data]") {
  const Dataset d(hand_built());
  // i = 0..N-2 = 0..8, skipping timeouts[i] (5 and 7); done = terminals[i].
  const auto q = d.qlearning_transitions();
  CHECK(q.rows() == std::vector<Index>{0, 1, 2, 3, 4, 6, 8});
  std::vector<int> done;
  for (Index k = 0; k < q.size(); ++k) done.push_back(q.done(k));
  CHECK(done == std::vector<int>{0, 0, 1, 0, 0, 0, 0});
  // transition of step 2 (terminal) points at the next episode's first observation, like D4RL.
  CHECK(q.next_observation(2)(0) == 3.0f);
  CHECK(q.observation(6)(1) == 18.0f);
  CHECK(q.next_observation(6)(1) == 19.0f);  // the unterminated tail keeps 8 -> 9
  CHECK(q.action(5)(0) == 3.0f);
  CHECK(q.reward(5) == 7.0f);
  const auto keep = d.qlearning_transitions(/*terminate_on_end=*/true);
  CHECK(keep.rows() == std::vector<Index>{0, 1, 2, 3, 4, 5, 6, 7, 8});
  CHECK(keep.done(7));
}

TEST_CASE("Dataset: missing timeouts are synthesized like D4RL's step counter", "[data]") {
  auto a = hand_built(false);
  a.max_episode_steps = 3;
  const Dataset d(std::move(a));
  CHECK_FALSE(d.has_timeouts());
  // counter: steps 0,1,2 (terminal at 2 resets), 3,4,5 (final at 5), 6,7 (terminal), 8,9.
  CHECK(d.timeouts() == std::vector<std::uint8_t>{0, 0, 1, 0, 0, 1, 0, 0, 0, 0});
  CHECK(d.qlearning_transitions().rows() == std::vector<Index>{0, 1, 3, 4, 6, 7, 8});
  const Dataset plain(hand_built(false));
  CHECK(plain.episodes().size() == 3);  // terminals only
}

TEST_CASE("Dataset: return-to-go restarts at every episode", "[data]") {
  const Dataset d(hand_built());
  const Vec<float> rtg = d.returns_to_go();
  const std::vector<float> want{6, 5, 3, 15, 11, 6, 15, 8, 19, 10};
  for (Index i = 0; i < 10; ++i) CHECK(rtg[i] == want[static_cast<std::size_t>(i)]);
  const Vec<float> g = d.returns_to_go(0.5);
  CHECK(g[0] == 2.75f);  // 1 + 0.5 * (2 + 0.5 * 3)
  CHECK(g[2] == 3.0f);
  CHECK_THROWS_AS(d.returns_to_go(1.5), InvalidArgument);
}

TEST_CASE("Dataset: observation mean and std", "[data]") {
  const Dataset d(hand_built());
  const auto s = d.obs_stats(0.0f);
  CHECK(s.mean[0] == Approx(4.5));
  CHECK(s.mean[1] == Approx(14.5));
  CHECK(s.std[0] == Approx(std::sqrt(8.25)).epsilon(1e-6));
  const auto c = d.obs_stats(1e-6f, true);  // complete episodes: rows 0..7
  CHECK(c.mean[0] == Approx(3.5));
  CHECK(c.std[0] == Approx(std::sqrt(5.25) + 1e-6).epsilon(1e-6));
}

TEST_CASE("Dataset: fraction keeps the first or a seeded random share of episodes", "[data]") {
  const Dataset d(hand_built());
  const Dataset half = d.fraction(0.5);
  CHECK(half.size() == 6);
  CHECK(half.episodes().size() == 2);
  CHECK(half.extras().at("infos/qpos").shape == std::vector<std::size_t>{6, 1});
  CHECK(half.extras().at("infos/qpos").as_double(5) == 500.0);
  CHECK(half.extras().at("metadata/algorithm").text == "SAC");
  CHECK(d.fraction(0.01).episodes().size() == 1);
  CHECK(d.fraction(1.0).size() == 10);
  std::set<std::vector<double>> seen;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Dataset r = d.fraction(0.5, FractionMode::Random, seed);
    CHECK(r.episodes().size() == 2);
    const Dataset again = d.fraction(0.5, FractionMode::Random, seed);
    CHECK(r.episode_returns() == again.episode_returns());
    seen.insert(r.episode_returns());
  }
  CHECK(seen.size() > 2);
  CHECK_THROWS_AS(d.fraction(0.0), InvalidArgument);
  CHECK_THROWS_AS(d.fraction(1.5), InvalidArgument);
  CHECK_THROWS_AS(d.select_episodes({3, 1}), InvalidArgument);
  CHECK_THROWS_AS(d.select_episodes({9}), OutOfRange);
}

TEST_CASE("Dataset: invalid arrays throw DataError naming key and index", "[data]") {
  {
    auto a = hand_built();
    a.observations(3, 1) = std::nanf("");
    CHECK_THROWS_WITH(Dataset(std::move(a)), Catch::Contains("observations entry (3, 1)"));
  }
  {
    auto a = hand_built();
    a.rewards[4] = INFINITY;
    CHECK_THROWS_WITH(Dataset(std::move(a)), Catch::Contains("rewards[4]"));
  }
  {
    auto a = hand_built();
    a.rewards.resize(9);
    CHECK_THROWS_WITH(Dataset(std::move(a)), Catch::Contains("rewards length (got 9, expected 10"));
  }
  {
    auto a = hand_built();
    a.terminals[1] = 2;
    CHECK_THROWS_AS(Dataset(std::move(a)), DataError);
  }
  {
    auto a = hand_built();
    a.next_observations = Mat<float>::Zero(10, 3);
    CHECK_THROWS_WITH(Dataset(std::move(a)), Catch::Contains("next_observations columns"));
  }
  CHECK_THROWS_WITH(Dataset(DatasetArrays{}), Catch::Contains("empty dataset"));
  const Dataset d(hand_built());
  CHECK_THROWS_AS(d.next_observations(), LogicError);
}

TEST_CASE("reference_subset: the authors' np.random.seed(0) choice, equal to numpy", "[data]") {
  // tests/data/datasets/reference_subset.txt from tools/gen_fraction_golden.py (numpy 1.24).
  std::ifstream in(std::string(SYNTHRL_TEST_DATA_DIR) + "/datasets/reference_subset.txt");
  REQUIRE(in.good());
  std::string line;
  int cases = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    Index n = 0, k = 0;
    double x = 0;
    ls >> n >> x >> k;
    std::vector<Index> want(static_cast<std::size_t>(k));
    for (auto& id : want) ls >> id;
    INFO("n = " << n << ", x = " << x);
    CHECK(reference_subset(n, x) == want);
    ++cases;
  }
  CHECK(cases == 7);
  CHECK_THROWS_AS(reference_subset(9, 0.1), InvalidArgument);  // int(0.9) = 0 items
  CHECK_THROWS_AS(reference_subset(10, 0.0), InvalidArgument);
  CHECK_THROWS_AS(reference_subset(10, 1.5), InvalidArgument);
  CHECK(parse_fraction_mode("reference") == FractionMode::Reference);
  CHECK(fraction_mode_name(FractionMode::Reference) == "reference");
  CHECK_THROWS_AS(parse_fraction_mode("ref"), InvalidArgument);
}

TEST_CASE("Dataset: the reference fraction keeps int(x E) episodes, the same for every seed",
          "[data]") {
  const Dataset d(hand_built());  // 4 episodes; obs(:, 0) is the row number
  const auto E = static_cast<Index>(d.episodes().size());
  const std::vector<Index> ids = reference_subset(E, 0.5);
  REQUIRE(ids.size() == 2);
  const Dataset a = d.fraction(0.5, FractionMode::Reference, 1);
  const Dataset b = d.fraction(0.5, FractionMode::Reference, 2);
  std::vector<float> want;
  for (const Index id : ids) {
    const auto& e = d.episodes()[static_cast<std::size_t>(id)];
    for (Index t = e.start; t < e.end(); ++t) want.push_back(static_cast<float>(t));
  }
  auto rows_of = [](const Dataset& x) {
    std::vector<float> r;
    for (Index i = 0; i < x.size(); ++i) r.push_back(x.observations()(i, 0));
    return r;
  };
  CHECK(rows_of(a) == want);
  CHECK(rows_of(b) == want);  // the seed does not enter
}
