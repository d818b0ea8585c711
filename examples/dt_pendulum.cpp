// Decision Transformer with and without synthetic pre-training on Pendulum, end to end:
//   1. an offline dataset from the scripted Pendulum expert at several noise levels;
//   2. a small GPT pre-trained on a streamed Markov chain (V = 100, tau = 1);
//   3. two DTs fine-tuned on the dataset: the baseline, and one transferred from the GPT
//      (blocks + ln_f + wpe as timestep table, tied action head);
//   4. return-conditioned evaluation, normalised scores.
// Usage: example_dt_pendulum [--smoke] [--write-dataset FILE.h5]
//   --smoke           a few updates only (what ctest runs)
//   --write-dataset   also save the dataset in the D4RL layout (for `synthrl train dt`)
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "synthrl/algo/dt/evaluate.hpp"
#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/trainer.hpp"
#include "synthrl/algo/dt/trajectories.hpp"
#include "synthrl/algo/dt/transfer.hpp"
#include "synthrl/algo/pretrain/next_token.hpp"
#include "synthrl/collect/scripted_dataset.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/eval/scores.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/data/d4rl.hpp"
#endif

using namespace synthrl;

namespace {

template <class Model>
double fine_tune(Model& model, const DtTrajectories<float>& data, DtTrainConfig tc,
                 std::int64_t updates, Index episodes, const char* label) {
  AdamW<float> opt = make_dt_optimizer(model, tc);
  DtTrainer<Model> trainer(model, opt, tc);
  AnyEnv env = make_env("pendulum");
  double loss = 0;
  for (std::int64_t k = 0; k < updates; ++k) loss = trainer.step(data);
  const DtEvalResult ev = evaluate_dt(model, env, data.state_mean(), data.state_std(), tc.context,
                                      -140.0, 100.0, episodes, 7, env.action_high());
  const double score = normalized_score(ev.mean_return, "pendulum");
  std::printf("%-16s updates %6lld  last loss %.4f  return %9.2f  normalised %7.2f\n", label,
              static_cast<long long>(updates), loss, ev.mean_return, score);
  return score;
}

}  // namespace

int main(int argc, char** argv) {
  bool smoke = false;
  std::string dataset_out;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--smoke"))
      smoke = true;
    else if (!std::strcmp(argv[i], "--write-dataset") && i + 1 < argc)
      dataset_out = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--smoke] [--write-dataset FILE.h5]\n", argv[0]);
      return 2;
    }
  }
  const Index episodes = smoke ? 8 : 60;
  const std::int64_t pre_updates = smoke ? 5 : 400, dt_updates = smoke ? 5 : 2000;
  const Index eval_episodes = smoke ? 1 : 10;

  // 1. Offline data (actions learned in [-1, 1]: Pendulum's torque bound is 2).
  // Scripted expert episodes with action noise cycling through 0.1, 0.5, 1 and 2.
  const double noises[] = {0.1, 0.5, 1.0, 2.0};
  const Dataset offline = scripted_expert_dataset("pendulum", episodes, 1, noises);
  if (!dataset_out.empty()) {
#ifdef SYNTHRL_HAVE_HDF5
    write_d4rl(dataset_out, offline);
    std::printf("wrote %s (%lld transitions)\n", dataset_out.c_str(),
                static_cast<long long>(offline.size()));
#else
    std::fprintf(stderr, "--write-dataset needs HDF5\n");
    return 1;
#endif
  }
  Mat<float> act = (offline.actions() / 2.0f).cwiseMax(-1.0f).cwiseMin(1.0f);
  const Vec<float>& rew = offline.rewards();
  DtTrajectories<float> data(offline.observations(), act,
                             std::span<const float>(rew.data(), rew.size()), offline.terminals(),
                             offline.timeouts(), 100.0);
  double mean_ret = 0;
  for (Index e = 0; e < data.num_trajectories(); ++e) mean_ret += data.trajectory_return(e);
  std::printf("dataset: %lld trajectories, mean return %.1f\n",
              static_cast<long long>(data.num_trajectories()),
              mean_ret / static_cast<double>(data.num_trajectories()));

  // 2. Synthetic pre-training: the LM's positions (256) cover Pendulum's 200 steps.
  GptLmConfig lc;
  lc.vocab = 100;
  lc.positions = 256;
  lc.gpt.n_embd = 64;
  lc.gpt.n_layer = 2;
  lc.gpt.n_head = 1;
  Rng rng(3);
  GptLm<float> lm(lc, rng);
  MarkovChainConfig mc;
  mc.states = 100;
  mc.length = lc.positions;
  MarkovChain<> chain(mc);
  StreamBatches<MarkovChain<>> stream(chain, 8, mc.length);
  NextTokenConfig nc;
  AdamW<float> lm_opt = make_pretrain_optimizer(lm, nc);
  NextTokenTrainer<float> pre(lm, lm_opt, nc, paper_schedule(pre_updates));
  double pl = 0;
  for (std::int64_t k = 0; k < pre_updates; ++k) pl = pre.step(stream);
  std::printf("pre-training: %lld updates, last loss %.4f (uniform: %.4f)\n",
              static_cast<long long>(pre_updates), pl, std::log(100.0));

  // 3-4. Fine-tuning: paper settings scaled down (K = 20, batch 32, warm-up 500).
  DtTrainConfig tc;
  tc.batch = 32;
  tc.warmup = smoke ? 5 : 500;
  tc.lr = 3e-4;
  tc.seed = 1;
  DtModelConfig bc;
  bc.state_dim = 3;
  bc.act_dim = 1;
  bc.max_timestep = 1000;
  bc.gpt = lc.gpt;
  bc.gpt.resid_pdrop = 0.2;
  Rng brng(4);
  BaselineDt<float> baseline(bc, brng);
  tc.eps = 1e-8;
  tc.double_update_timestep = false;
  fine_tune(baseline, data, tc, dt_updates, eval_episodes, "DT");
  PretrainedDt<float> dt(dt_config_from_lm(lc, 3, 1), brng);
  transfer_lm_to_dt(lm, dt);
  tc.eps = 1e-6;
  tc.double_update_timestep = true;
  fine_tune(dt, data, tc, dt_updates, eval_episodes, "DT+Synthetic");
  return 0;
}
