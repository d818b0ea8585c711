// CQL's policy seams: a user-written regulariser and a target rule, passed in as objects, are
// the ones the update uses (algo/cql/policies.hpp, learner.hpp). Checked by exact equality with
// the built-in CQL(H) runs they must reproduce, update by update.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "synthrl/algo/cql/trainer.hpp"

using namespace synthrl;

namespace {

// No conservative term: loss 0, out-of-distribution rows get no gradient, the data rows keep
// their TD gradient. The same update as CQL(H) at min-Q weight 0.
struct NoPenalty {
  int* calls = nullptr;
  template <class T>
  T operator()(const CqlRegInput<T>& in, Mat<T>& dq) const {
    if (calls) ++*calls;
    const Index B = in.batch;
    dq.middleRows(B, in.blocks * B).setZero();
    return T(0);
  }
};
static_assert(ConservativeRegulariser<NoPenalty, float>);

// CQL(H) with its own weight, counting its calls: a stateful user object.
struct CountedCqlH {
  CqlH inner;
  int* calls = nullptr;
  template <class T>
  T operator()(const CqlRegInput<T>& in, Mat<T>& dq) const {
    ++*calls;
    return inner(in, dq);
  }
};

// A clamp of the bootstrapped target at a fixed bound of the user's.
struct ClampAt {
  double bound = 0;
  template <class T>
  void apply(Vec<T>& y) const {
    y = y.cwiseMin(static_cast<T>(bound));
  }
};
static_assert(TargetRule<ClampAt, float> && !BoundedTargetRule<ClampAt>);

CqlConfig small_config() {
  CqlConfig cfg;
  cfg.obs_dim = 3;
  cfg.act_dim = 2;
  cfg.critic_hidden = cfg.actor_hidden = {16, 16};
  cfg.batch = 8;
  cfg.cql_n_actions = 2;
  cfg.threads = 1;
  cfg.seed = 11;
  return cfg;
}

// 64 random transitions, rewards in [0, 2), a terminal every 9th.
CqlData<float> transitions() {
  Rng rng(5);
  CqlData<float> d;
  const Index M = 64;
  d.obs.resize(M, 3);
  d.next_obs.resize(M, 3);
  d.act.resize(M, 2);
  d.rew.resize(M);
  d.done.resize(M);
  for (Index i = 0; i < M; ++i) {
    for (Index j = 0; j < 3; ++j) {
      d.obs(i, j) = static_cast<float>(rng.uniform(-1.0, 1.0));
      d.next_obs(i, j) = static_cast<float>(rng.uniform(-1.0, 1.0));
    }
    for (Index j = 0; j < 2; ++j) d.act(i, j) = static_cast<float>(rng.uniform(-0.99, 0.99));
    d.rew(i) = static_cast<float>(rng.uniform(0.0, 2.0));
    d.done(i) = i % 9 == 8 ? 1.0f : 0.0f;
  }
  return d;
}

// Every update's statistics and the final critics' values on the data, for exact comparison.
struct Course {
  std::vector<double> stats;
  Mat<float> q1, q2;
};
template <class Trainer>
Course run(Trainer& tr, const CqlData<float>& data, int updates) {
  Course c;
  for (int u = 0; u < updates; ++u) {
    const CqlStats s = tr.step();
    for (double v : {s.alpha_loss, s.policy_loss, s.qf1_loss, s.qf2_loss, s.cql1, s.cql2, s.alpha,
                     s.q1_data, s.target_q})
      c.stats.push_back(v);
  }
  Mat<float> x(data.size(), 5);
  x << data.obs, data.act;
  tr.learner().critic(0).predict(x, c.q1);
  tr.learner().critic(1).predict(x, c.q2);
  return c;
}

void check_same(const Course& a, const Course& b) {
  REQUIRE(a.stats.size() == b.stats.size());
  for (std::size_t i = 0; i < a.stats.size(); ++i) {
    CAPTURE(i);
    CHECK(a.stats[i] == b.stats[i]);
  }
  CHECK(a.q1 == b.q1);
  CHECK(a.q2 == b.q2);
}

}  // namespace

TEST_CASE("A user regulariser with PlainTarget trains as CQL(H) at weight 0", "[cql][policies]") {
  const CqlData<float> data = transitions();
  CqlConfig cfg = small_config();
  int calls = 0;
  CqlTrainer<float, NoPenalty, PlainTarget> user(cfg, data, NoPenalty{&calls});
  const Course mine = run(user, data, 40);
  CHECK(calls == 2 * 40);  // one call per critic per update: the object passed in is used

  CqlConfig zero = cfg;
  zero.min_q_weight = 0.0;
  CqlTrainer<float, CqlH, PlainTarget> builtin(zero, data);
  check_same(mine, run(builtin, data, 40));

  // And the penalty matters: at the default weight 5 the course differs.
  CqlTrainer<float, CqlH, PlainTarget> penalised(cfg, data);
  const Course five = run(penalised, data, 40);
  CHECK(five.q1 != mine.q1);
}

TEST_CASE("A regulariser object carries its own settings; the config's are not used",
          "[cql][policies]") {
  const CqlData<float> data = transitions();
  CqlConfig cfg = small_config();
  cfg.min_q_weight = 0.0;  // ignored: the object says 2.5 and temperature 0.5
  int calls = 0;
  CqlTrainer<float, CountedCqlH> user(cfg, data, CountedCqlH{CqlH{2.5, 0.5, true}, &calls});
  const Course mine = run(user, data, 30);
  CHECK(calls == 2 * 30);

  CqlConfig same = cfg;
  same.min_q_weight = 2.5;
  same.cql_temp = 0.5;
  CqlTrainer<float> builtin(same, data);
  check_same(mine, run(builtin, data, 30));
}

TEST_CASE("A user target rule is applied to the bootstrapped target", "[cql][policies]") {
  const CqlData<float> data = transitions();
  CqlConfig cfg = small_config();
  cfg.safe_q = false;
  // A clamp at -0.5 (below the initial targets, near 0, so it binds from the first update)
  // equals Safe Q set to -0.5 by hand ...
  CqlTrainer<float, CqlH, ClampAt> user(cfg, data, CqlH{5.0, 1.0, true}, ClampAt{-0.5});
  CHECK(std::isinf(user.q_max()));  // not a bounded rule: the trainer has no q_max for it
  const Course mine = run(user, data, 30);
  CqlTrainer<float> safe(cfg, data);
  safe.learner().set_q_max(-0.5);
  check_same(mine, run(safe, data, 30));
  // ... and differs from no clamp.
  CqlTrainer<float, CqlH, PlainTarget> plain(cfg, data);
  CHECK(run(plain, data, 30).q1 != mine.q1);
}
