// Plug a user-defined environment and a user-defined synthetic transition source into synthrl:
//   1. `PointMass`, a 1-D reaching task written here, satisfies `synthrl::Environment`;
//   2. an offline dataset from a noisy PD controller on it (D4RL semantics: timeouts at the
//      horizon) becomes a `synthrl::Dataset`;
//   3. `RingMdp`, a user-defined `synthrl::TransitionSource` (s' = s + a mod S), pre-trains both
//      CQL critics with the forward-dynamics objective, through the paper's index-to-vector tables;
//   4. CQL fine-tunes on the dataset and is evaluated in `PointMass`.
//
//   example_custom_env_cql [--smoke]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <synthrl/algo/cql/trainer.hpp>
#include <synthrl/algo/pretrain/forward_dynamics.hpp>
#include <synthrl/data/dataset.hpp>
#include <synthrl/env/env.hpp>
#include <synthrl/env/policy.hpp>
#include <synthrl/env/rollout.hpp>
#include <synthrl/eval/scores.hpp>
#include <synthrl/synthetic/concepts.hpp>
#include <synthrl/synthetic/transitions.hpp>

using namespace synthrl;

// x'' = u, reward -(x^2 + 0.1 v^2 + 0.01 u^2), start x ~ U(-1, 1), 100 steps, never terminates.
class PointMass {
 public:
  Index obs_dim() const { return 2; }
  Index act_dim() const { return 1; }
  Index max_steps() const { return 100; }
  Vec<double> action_low() const { return Vec<double>::Constant(1, -1.0); }
  Vec<double> action_high() const { return Vec<double>::Constant(1, 1.0); }
  Vec<double> reset(std::uint64_t seed) {
    Rng rng(seed);
    x_ = rng.uniform(-1.0, 1.0);
    v_ = 0.0;
    t_ = 0;
    return obs();
  }
  StepResult step(std::span<const double> action) {
    const double u = std::clamp(action[0], -1.0, 1.0);
    v_ += 0.1 * u;
    x_ += 0.1 * v_;
    ++t_;
    return {obs(), -(x_ * x_ + 0.1 * v_ * v_ + 0.01 * u * u), false, t_ >= max_steps()};
  }

 private:
  Vec<double> obs() const { return Vec<double>{{x_, v_}}; }
  double x_ = 0, v_ = 0;
  Index t_ = 0;
};
static_assert(Environment<PointMass>);

// s' = (s + a) mod S: a synthetic MDP with deterministic dynamics, uniform random actions.
class RingMdp {
 public:
  RingMdp(Index states, Index actions, std::uint64_t seed) : S_(states), A_(actions), rng_(seed) {}
  Index state_count() const { return S_; }
  Index action_count() const { return A_; }
  void next(std::span<std::int32_t> s, std::span<std::int32_t> a, std::span<std::int32_t> s2) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      s[i] = state_;
      a[i] = static_cast<std::int32_t>(rng_.below(static_cast<std::uint64_t>(A_)));
      state_ = static_cast<std::int32_t>((state_ + a[i]) % S_);
      s2[i] = state_;
    }
  }
  void seek(Index) { state_ = 0; }

 private:
  Index S_, A_;
  Rng rng_;
  std::int32_t state_ = 0;
};
static_assert(TransitionSource<RingMdp>);

// Noisy PD controller, the behaviour policy of the dataset.
struct NoisyPd {
  Rng rng{7};
  Vec<double> operator()(const Vec<double>& o) {
    return Vec<double>::Constant(
        1, std::clamp(-2.0 * o[0] - 1.5 * o[1] + 0.5 * rng.normal(), -1.0, 1.0));
  }
};

int main(int argc, char** argv) {
  const bool smoke = argc > 1 && !std::strcmp(argv[1], "--smoke");
  PointMass env;
  // 1-2. Offline dataset: E episodes of the noisy controller, stored as D4RL arrays.
  const Index E = smoke ? 10 : 100, T = env.max_steps(), N = E * T;
  DatasetArrays arr;
  arr.observations.resize(N, 2);
  arr.actions.resize(N, 1);
  arr.rewards.resize(N);
  arr.terminals.assign(static_cast<std::size_t>(N), 0);
  arr.timeouts.assign(static_cast<std::size_t>(N), 0);
  NoisyPd behaviour;
  Index i = 0;
  for (Index e = 0; e < E; ++e) {
    Vec<double> o = env.reset(episode_seed(1, static_cast<std::uint64_t>(e)));
    for (StepResult r; !r.truncated; ++i) {
      const Vec<double> a = behaviour(o);
      r = env.step(as_span(a));
      arr.observations.row(i) = o.transpose().cast<float>();
      arr.actions(i, 0) = static_cast<float>(a[0]);
      arr.rewards(i) = static_cast<float>(r.reward);
      arr.timeouts[static_cast<std::size_t>(i)] = r.truncated;
      o = r.obs;
    }
  }
  const Dataset ds(std::move(arr));

  // Reference returns for a normalised score: uniform random = 0, the noise-free controller = 100.
  UniformPolicy random = UniformPolicy::for_env(env, 3);
  auto pd = [](const Vec<double>& o) {
    return Vec<double>::Constant(1, std::clamp(-2.0 * o[0] - 1.5 * o[1], -1.0, 1.0));
  };
  const double r_min = mean_return(run_episodes(env, random, 50, 11));
  const double r_max = mean_return(run_episodes(env, pd, 50, 11));
  auto score = [&](double r) { return 100.0 * (r - r_min) / (r_max - r_min); };

  // 3. CQL, its critics pre-trained on the user's synthetic source.
  CqlConfig cfg;
  cfg.obs_dim = 2;
  cfg.act_dim = 1;
  cfg.critic_hidden = cfg.actor_hidden = {64, 64};
  cfg.batch = 128;
  cfg.threads = 1;
  const CqlData<float> data = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
  CqlTrainer<float> tr(cfg, data);
  RingMdp ring(50, 5, 0);
  std::vector<std::int32_t> s(20000), a(s.size()), s2(s.size());
  ring.next(s, a, s2);
  const IndexTables tables(50, 5, cfg.obs_dim, cfg.act_dim, 0);  // np.random.seed(0), U(-1, 1)
  ForwardDynamicsConfig pc;
  pc.batch = 128;
  pc.updates = smoke ? 50 : 2000;
  ForwardDynamicsPretrainer<float> pre(tr.learner().critic(0), tr.learner().critic(1),
                                       tr.learner().q_optimizer(),
                                       {s, a, s2, &tables.states(), &tables.actions()}, pc);
  double first = 0, last = 0;
  for (std::int64_t k = 0; k < pc.updates; ++k) {
    last = pre.step();
    if (k == 0) first = last;
  }
  tr.learner().hard_update_targets();
  std::printf("forward-dynamics pre-training on the ring MDP: loss %.4f -> %.4f\n", first, last);

  // 4. Fine-tune and evaluate in the user's environment.
  const std::int64_t updates = smoke ? 40 : 4000, every = smoke ? 20 : 500;
  std::vector<double> scores;
  for (std::int64_t u = 1; u <= updates; ++u) {
    tr.step();
    if (u % every == 0) {
      scores.push_back(score(tr.evaluate(env, 5, u / every)));
      std::printf("update %5lld  normalised score %6.1f\n", static_cast<long long>(u),
                  scores.back());
    }
  }
  std::printf("random %.1f, controller %.1f; final (last four) %.1f, best %.1f\n", r_min, r_max,
              final_score(scores), best_score(scores));
  return (last < first && std::isfinite(scores.back())) ? 0 : 1;
}
