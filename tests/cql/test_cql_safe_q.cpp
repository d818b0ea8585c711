// Safe Q (docs/reference.md section 6.2): the bound max(r_max, 0) / (1 - discount) equals the
// reference's 100 r_max on D4RL-like data, is set by CqlTrainer for bounded target rules only,
// and, on a task with terminals and negative rewards, trains like no clamp at all, where the
// old 100 r_max clamp sits below every true Q value and breaks the learned policy.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "synthrl/algo/cql/trainer.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/env/env.hpp"

using namespace synthrl;

TEST_CASE("safe_q_bound: max(r_max, 0) / (1 - discount)", "[cql][safe_q]") {
  CHECK(safe_q_bound(2.0, 0.5) == 4.0);
  CHECK(safe_q_bound(3.0, 0.0) == 3.0);
  CHECK(safe_q_bound(-1.0, 0.99) == 0.0);  // no positive reward: Q <= 0
  CHECK(safe_q_bound(-1.0, 1.0) == 0.0);   // ... for any discount
  CHECK(safe_q_bound(0.0, 1.0) == 0.0);
  CHECK_THROWS_AS(safe_q_bound(1.0, 1.0), InvalidArgument);  // no finite bound
  CHECK_THROWS_AS(safe_q_bound(std::nan(""), 0.9), InvalidArgument);
  CHECK_THROWS_AS(safe_q_bound(1.0, 1.5), InvalidArgument);
}

TEST_CASE("safe_q_bound at discount 0.99 is the reference's 100 x max reward, bit for bit",
          "[cql][safe_q]") {
  // 1 - 0.99 is 0.010000000000000009 in double, so r / (1 - 0.99) = 99.99999999999991 r, a few
  // double ulps below 100 r, which as a float differs from float(100 r) whenever 100 r lies
  // exactly halfway between two floats; the bound reads 0.99 as a decimal and gives 100 r.
  CHECK(detail::one_minus_decimal(0.99) == 0.01);
  CHECK(detail::one_minus_decimal(0.999) == 0.001);
  CHECK(detail::one_minus_decimal(0.5) == 0.5);
  CHECK(detail::one_minus_decimal(0.0) == 1.0);
  CHECK(detail::one_minus_decimal(std::nextafter(1.0, 0.0)) == 1e-16);  // "0.9999999999999999"
  // Maxima of the kind D4RL rewards have (float32), and the hopper-medium-replay maximum.
  for (const float r : {0.001f, 0.01f, 0.1f, 0.5f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 10.0f, 13.2f,
                        100.0f, 1000.0f, 5.8377370834350586f}) {
    CAPTURE(r);
    CHECK(safe_q_bound(r, 0.99) == 100.0 * static_cast<double>(r));
  }
  // A sweep of 200,000 float maxima, log-uniform in [0.01, 100): the double bound is 100 r
  // exactly (so the float clamp is too); r / (1 - 0.99) misses the float clamp for ~2% of them.
  Rng rng(17);
  int exact = 0, naive_float_misses = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const float r = static_cast<float>(std::exp(rng.uniform(std::log(0.01), std::log(100.0))));
    const double old = 100.0 * static_cast<double>(r);  // exact in double
    exact += safe_q_bound(r, 0.99) == old ? 1 : 0;
    const double naive = static_cast<double>(r) / (1.0 - 0.99);
    naive_float_misses += static_cast<float>(naive) != static_cast<float>(old) ? 1 : 0;
  }
  INFO("naive float misses " << naive_float_misses << " of " << n);
  CHECK(exact == n);
  CHECK(naive_float_misses > n / 100);
  // Never below the bound of the stored double discount.
  for (const double g : {0.9, 0.95, 0.99, 0.995, 0.999, 0.3, std::nextafter(0.99, 1.0)})
    CHECK(safe_q_bound(1.5, g) >= 1.5 / (1.0 - g));
}

namespace {

// A 1-D reaching task with terminals and rewards below -1: x' = clip(x + 0.2 u, -1.5, 1.5),
// r = -1 - 0.5 (1 - |x'| / 1.5) (in [-1.5, -1]: each step costs less far from the goal),
// terminal when |x'| < 0.1, timeout after 25 steps; starts |x| ~ U[lo, hi] on a random side.
// From |x| in [0.6, 1] the goal takes 3-5 steps (return about -6); a one-step-greedy policy
// drifts to a wall and times out (-25 to -35).
class Reach {
 public:
  Reach(double start_lo, double start_hi) : lo_(start_lo), hi_(start_hi) {}
  Index obs_dim() const { return 1; }
  Index act_dim() const { return 1; }
  Index max_steps() const { return 25; }
  Vec<double> action_low() const { return Vec<double>::Constant(1, -1.0); }
  Vec<double> action_high() const { return Vec<double>::Constant(1, 1.0); }
  Vec<double> reset(std::uint64_t seed) {
    Rng rng(seed);
    const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
    x_ = side * rng.uniform(lo_, hi_);
    t_ = 0;
    return Vec<double>::Constant(1, x_);
  }
  StepResult step(std::span<const double> action) {
    const double u = std::clamp(action[0], -1.0, 1.0);
    x_ = std::clamp(x_ + 0.2 * u, -1.5, 1.5);
    ++t_;
    return {Vec<double>::Constant(1, x_), -1.0 - 0.5 * (1.0 - std::abs(x_) / 1.5),
            std::abs(x_) < 0.1, t_ >= max_steps()};
  }

 private:
  double lo_, hi_;
  double x_ = 0;
  Index t_ = 0;
};
static_assert(Environment<Reach>);

// Episodes of uniformly random actions from starts |x| in [0.1, 1.5] and, per stored step, the
// discounted return to the episode's end (the behaviour policy's Q on terminated episodes).
struct ReachData {
  Dataset dataset;
  std::vector<double> returns;   // (N)
  std::vector<bool> terminated;  // (N) the step's episode ends at a terminal
};
ReachData reach_dataset(Index episodes, double discount) {
  Reach env(0.1, 1.5);
  Rng behaviour(3);
  std::vector<float> obs, act, rew;
  std::vector<std::uint8_t> term, tout;
  for (Index e = 0; e < episodes; ++e) {
    Vec<double> o = env.reset(episode_seed(5, static_cast<std::uint64_t>(e)));
    for (StepResult r; !r.done();) {
      const Vec<double> a = Vec<double>::Constant(1, behaviour.uniform(-1.0, 1.0));
      r = env.step(as_span(a));
      obs.push_back(static_cast<float>(o(0)));
      act.push_back(static_cast<float>(a(0)));
      rew.push_back(static_cast<float>(r.reward));
      term.push_back(r.terminated);
      tout.push_back(!r.terminated && r.truncated);
      o = r.obs;
    }
  }
  const Index N = static_cast<Index>(obs.size());
  DatasetArrays arr;
  arr.observations = Eigen::Map<Mat<float>>(obs.data(), N, 1);
  arr.actions = Eigen::Map<Mat<float>>(act.data(), N, 1);
  arr.rewards = Eigen::Map<Vec<float>>(rew.data(), N);
  arr.terminals = term;
  arr.timeouts = tout;
  ReachData out{Dataset(std::move(arr)), std::vector<double>(static_cast<std::size_t>(N)),
                std::vector<bool>(static_cast<std::size_t>(N))};
  double g = 0;
  bool ends_terminal = false;
  for (Index i = N; i-- > 0;) {
    const auto k = static_cast<std::size_t>(i);
    if (term[k] || tout[k]) {
      g = 0;
      ends_terminal = term[k] != 0;
    }
    g = static_cast<double>(rew[k]) + discount * g;
    out.returns[k] = g;
    out.terminated[k] = ends_terminal;
  }
  return out;
}

struct Learned {
  double ret = 0;     // mean return of 20 evaluation episodes
  double q_data = 0;  // mean min(Q1, Q2) over the dataset's transitions
  double q_max = 0;   // the clamp in use
};

// Trains `updates` updates with target rule Target (q_max: the clamp to set, NaN: the
// trainer's own) and evaluates.
template <class Target>
Learned train_reach(const CqlConfig& cfg, const CqlData<float>& data, std::int64_t updates,
                    double q_max = std::nan("")) {
  CqlTrainer<float, CqlH, Target> tr(cfg, data);
  if constexpr (BoundedTargetRule<Target>) {
    if (!std::isnan(q_max)) tr.learner().set_q_max(q_max);
  }
  for (std::int64_t u = 0; u < updates; ++u) tr.step();
  Learned out;
  Reach env(0.6, 1.0);
  out.ret = tr.evaluate(env, 20, 0);
  Mat<float> x(data.size(), 2), q1, q2;
  x << data.obs, data.act;
  tr.learner().critic(0).predict(x, q1);
  tr.learner().critic(1).predict(x, q2);
  out.q_data = static_cast<double>(q1.cwiseMin(q2).mean());
  out.q_max = tr.q_max();
  return out;
}

}  // namespace

TEST_CASE("CqlTrainer sets Safe Q for bounded target rules only", "[cql][safe_q]") {
  static_assert(BoundedTargetRule<SafeQTarget>);
  static_assert(!BoundedTargetRule<PlainTarget>);
  CqlConfig cfg;
  cfg.obs_dim = 1;
  cfg.act_dim = 1;
  cfg.critic_hidden = cfg.actor_hidden = {8, 8};
  cfg.batch = 4;
  CqlData<float> data;
  data.obs.setZero(3, 1);
  data.next_obs.setZero(3, 1);
  data.act.setZero(3, 1);
  data.rew = Vec<float>{{0.5f, 5.8377370834350586f, -2.0f}};
  data.done.setZero(3);
  CHECK(static_cast<float>(CqlTrainer<float>(cfg, data).q_max()) == 583.77370834350586f);
  CHECK(std::isinf(CqlTrainer<float, CqlH, PlainTarget>(cfg, data).q_max()));
  CqlConfig off = cfg;
  off.safe_q = false;
  CHECK(std::isinf(CqlTrainer<float>(off, data).q_max()));
  CqlConfig undiscounted = cfg;
  undiscounted.discount = 1.0;
  CHECK_THROWS_AS(CqlTrainer<float>(undiscounted, data), InvalidArgument);
  data.rew.array() -= 10.0f;  // every reward negative: Q <= 0
  CHECK(CqlTrainer<float>(cfg, data).q_max() == 0.0);
  CHECK(CqlTrainer<float>(undiscounted, data).q_max() == 0.0);
}

TEST_CASE("Safe Q on negative rewards with terminals: like no clamp; 100 x max reward fails",
          "[cql][safe_q]") {
  CqlConfig cfg;
  cfg.obs_dim = 1;
  cfg.act_dim = 1;
  cfg.critic_hidden = cfg.actor_hidden = {32, 32};
  cfg.batch = 64;
  cfg.qf_lr = cfg.policy_lr = cfg.alpha_lr = 1e-3;
  cfg.soft_target_tau = 0.02;  // values travel the 3-5 steps to the goal in 2000 updates
  cfg.threads = 1;             // small networks: one lane (the same bits as two)
  cfg.seed = 2;
  const ReachData rd = reach_dataset(150, cfg.discount);
  Reach env(0.6, 1.0);
  const auto data = make_cql_data<float>(rd.dataset, env.action_low(), env.action_high(), cfg);
  // The true Q of the behaviour policy (discounted returns of terminated episodes) lies in
  // (-100, 0): the new clamp 0 is above all of it, the old 100 r_max (r_max ~ -1) below all.
  const double old_q_max = 100.0 * data.max_reward();
  double q_lo = 0, q_hi = -1e9;
  for (std::size_t k = 0; k < rd.returns.size(); ++k) {
    if (!rd.terminated[k]) continue;
    q_lo = std::min(q_lo, rd.returns[k]);
    q_hi = std::max(q_hi, rd.returns[k]);
  }
  INFO("behaviour Q on terminated episodes in [" << q_lo << ", " << q_hi << "], old q_max "
                                                 << old_q_max);
  CHECK(data.max_reward() < 0.0);
  CHECK(q_hi <= safe_q_bound(data.max_reward(), cfg.discount));
  CHECK(old_q_max < q_lo);

  const std::int64_t updates = 2000;
  const Learned safe = train_reach<SafeQTarget>(cfg, data, updates);
  const Learned plain = train_reach<PlainTarget>(cfg, data, updates);
  const Learned old = train_reach<SafeQTarget>(cfg, data, updates, old_q_max);
  INFO("return / mean Q on data: new Safe Q " << safe.ret << " / " << safe.q_data << ", no clamp "
                                              << plain.ret << " / " << plain.q_data
                                              << ", old clamp " << old.ret << " / " << old.q_data);
  // Measured (seed 2): new Safe Q -5.90 / -27.93, no clamp -5.82 / -27.92, old clamp
  // -30.1 / -103.4 (seeds 0-4: new and no clamp within 0.08 of each other, old -27 to -34).
  CHECK(safe.q_max == 0.0);
  CHECK(std::isinf(plain.q_max));
  CHECK(std::abs(safe.ret - plain.ret) < 0.5);
  CHECK(std::abs(safe.q_data - plain.q_data) < 0.05 * std::abs(plain.q_data));
  CHECK(plain.ret > -9.0);                // the goal is reached
  CHECK(plain.q_data > 0.5 * old_q_max);  // learned values near the true ones, above -50
  // The old clamp: every non-terminal target at most -1 + 0.99 (-100), so Q sits below the
  // clamp, carries only the next reward, and the policy drifts to a wall.
  CHECK(old.q_data < old_q_max);
  CHECK(old.ret < plain.ret - 10.0);
}
