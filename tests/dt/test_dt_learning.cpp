// Learning checks with known answers:
//   - a Decision Transformer conditions on the return: on a task whose return the policy writes
//     (tests/dt/action_reward_env.hpp), trained on episodes of five constant-action behaviours,
//     the achieved return follows the target return;
//   - next-token pre-training on a streamed Mapping task learns the deterministic map.
// (The next-token loss reaching the Markov chain's floor is tests/pretrain/test_floor_learning.)
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "action_reward_env.hpp"
#include "synthrl/algo/dt/evaluate.hpp"
#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/trainer.hpp"
#include "synthrl/algo/dt/trajectories.hpp"
#include "synthrl/algo/pretrain/next_token.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/nn/gpt_lm.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/token_tasks.hpp"

using namespace synthrl;

TEST_CASE("DT: a higher target return gives a higher achieved return",
          "[dt][learning][.learning]") {
  // 60 episodes of H = 20 steps; episode e plays c_e + N(0, 0.1^2) (clipped) with c_e cycling
  // through -1, -0.55, -0.1, 0.35, 0.8: returns about -20, -11, -2, 7 and 16.
  // Measured (1-layer, C = 32, K = 5, 500 updates, 0.5 s), targets -18, -10, -2, 7, 16:
  //   seed 0: -17.9, -10.3, -2.1, 8.3, 16.1;  seed 1: -17.6, -10.6, -2.0, 7.5, 15.4;
  //   seed 2: -17.8, -10.8, -2.5, 6.7, 16.0.  Untrained, the five returns lie within 0.01.
  // Checks: returns rise with the target, each within 3 of its target, and the range spans > 25.
  const Index E = 60, H = 20;
  dttest::ActionRewardEnv env(H);
  Rng noise(3);
  DatasetArrays a;
  a.observations.resize(E * H, 1);
  a.actions.resize(E * H, 1);
  a.rewards.resize(E * H);
  Index i = 0;
  for (Index e = 0; e < E; ++e) {
    const double c = -1.0 + 0.45 * static_cast<double>(e % 5);
    Vec<double> obs = env.reset(0);
    for (;;) {
      const double act = std::clamp(c + 0.1 * noise.normal(), -1.0, 1.0);
      const StepResult r = env.step(std::span<const double>(&act, 1));
      a.observations(i, 0) = static_cast<float>(obs(0));
      a.actions(i, 0) = static_cast<float>(act);
      a.rewards(i) = static_cast<float>(r.reward);
      a.terminals.push_back(0);
      a.timeouts.push_back(r.truncated ? 1 : 0);
      ++i;
      if (r.done()) break;
      obs = r.obs;
    }
  }
  const double rtg_scale = 10.0;
  const Vec<float>& rew = a.rewards;
  const DtTrajectories<float> data(a.observations, a.actions,
                                   std::span<const float>(rew.data(), rew.size()), a.terminals,
                                   a.timeouts, rtg_scale);
  DtTrainConfig tc;
  tc.batch = 32;
  tc.context = 5;
  tc.warmup = 50;
  tc.lr = 1e-3;
  tc.eps = 1e-8;
  tc.double_update_timestep = false;
  DtModelConfig mc;
  mc.state_dim = 1;
  mc.act_dim = 1;
  mc.max_timestep = H;
  mc.gpt.n_embd = 32;
  mc.gpt.n_layer = 1;
  mc.gpt.n_head = 1;
  const std::vector<double> targets{-18.0, -10.0, -2.0, 7.0, 16.0};
  for (const std::uint64_t seed : {0, 1}) {
    tc.seed = seed;
    Rng init(seed + 10);
    BaselineDt<float> model(mc, init);
    AdamW<float> opt = make_dt_optimizer(model, tc);
    DtTrainer<BaselineDt<float>> trainer(model, opt, tc);
    auto achieved = [&] {
      std::vector<double> out;
      for (const double g : targets)
        out.push_back(evaluate_dt(model, env, data.state_mean(), data.state_std(), tc.context, g,
                                  rtg_scale, 2, 7)
                          .mean_return);
      return out;
    };
    const std::vector<double> untrained = achieved();
    for (int k = 0; k < 500; ++k) trainer.step(data);
    const std::vector<double> got = achieved();
    for (std::size_t k = 0; k < targets.size(); ++k) {
      INFO("seed " << seed << ", target " << targets[k] << ": untrained " << untrained[k]
                   << ", trained " << got[k]);
      CHECK(std::abs(got[k] - targets[k]) < 3.0);
      if (k > 0) CHECK(got[k] > got[k - 1]);
    }
    CHECK(got.back() - got.front() > 25.0);
    // Without training the return ignores the target.
    const auto [lo, hi] = std::minmax_element(untrained.begin(), untrained.end());
    CHECK(*hi - *lo < 1.0);
  }
}

TEST_CASE("NextTokenTrainer: a streamed Mapping task trains on its targets and learns the map",
          "[dt][learning]") {
  MarkovChainConfig mc;
  mc.states = 10;
  mc.length = 16;
  mc.batch = 16;
  mc.streams = 8;
  MappingTask<MarkovChain<>> task(MarkovChain<>(mc), 16, 3);
  StreamBatches<MappingTask<MarkovChain<>>> src(task, 8, mc.length);
  REQUIRE(src.has_targets());
  GptLmConfig lc;
  lc.vocab = 16;  // targets live in the larger target vocabulary
  lc.positions = mc.length;
  lc.gpt.n_embd = 32;
  lc.gpt.n_layer = 1;
  lc.gpt.attn_pdrop = lc.gpt.resid_pdrop = lc.embd_pdrop = 0.0;
  Rng rng(8);
  GptLm<float> lm(lc, rng);
  NextTokenConfig nc;
  nc.lr = 3e-3;
  AdamW<float> opt = make_pretrain_optimizer(lm, nc);
  NextTokenTrainer<float> trainer(lm, opt, nc, LrSchedule::constant());
  const double first = trainer.step(src);
  for (int k = 0; k < 150; ++k) trainer.step(src);
  const double ce = trainer.evaluate(src, 2);
  INFO("first " << first << " after " << ce);
  CHECK(first > 2.0);  // about log 16 at initialisation
  CHECK(ce < 0.05);    // the map is deterministic: cross-entropy goes to 0
}
