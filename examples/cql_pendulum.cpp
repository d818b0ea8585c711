// CQL with and without synthetic forward-dynamics pre-training on Pendulum, end to end:
//   1. an offline dataset from the scripted Pendulum expert with action noise sigma = 1;
//   2. (optional) both critics pre-trained on synthetic MDP transitions (S = A = 100, tau = 1,
//      docs/reference.md sections 4-5), mapped to 3-d states and 1-d actions by the index tables;
//   3. SAC+CQL (docs/reference.md section 6 defaults, smaller networks) with evaluations of the
//      deterministic policy; prints the learning curve and final/best normalised scores.
// Usage: example_cql_pendulum [--smoke] [--updates N] [--hidden H] [--pretrain N]
//                             [--episodes E] [--seed S] [--threads T] [--reward-scale R]
//                             [--min-q-weight W]
//                             [--eval-every K] [--write-dataset FILE.h5]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "synthrl/algo/cql/trainer.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"
#include "synthrl/collect/scripted_dataset.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/eval/scores.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/transitions.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/data/d4rl.hpp"
#endif

using namespace synthrl;

int main(int argc, char** argv) {
  bool smoke = false;
  std::int64_t updates = 20000, pretrain = 0, eval_every = 2000;
  Index hidden = 256, episodes = 50, eval_episodes = 10;
  std::uint64_t seed = 0;
  int threads = 2;
  double reward_scale = 1.0, min_q_weight = 5.0;
  std::string write_dataset;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "missing value after %s\n", a.c_str());
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (a == "--smoke")
      smoke = true;
    else if (a == "--updates")
      updates = std::stoll(next());
    else if (a == "--pretrain")
      pretrain = std::stoll(next());
    else if (a == "--hidden")
      hidden = std::stol(next());
    else if (a == "--episodes")
      episodes = std::stol(next());
    else if (a == "--seed")
      seed = std::stoull(next());
    else if (a == "--threads")
      threads = std::stoi(next());
    else if (a == "--eval-every")
      eval_every = std::stoll(next());
    else if (a == "--write-dataset")
      write_dataset = next();
    else if (a == "--reward-scale")
      reward_scale = std::stod(next());
    else if (a == "--min-q-weight")
      min_q_weight = std::stod(next());
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (smoke) {
    updates = 40;
    pretrain = 20;
    hidden = 16;
    episodes = 4;
    eval_every = 20;
    eval_episodes = 1;
  }
  const Dataset ds = scripted_expert_dataset("pendulum", episodes, seed + 1000, 1.0);
#ifdef SYNTHRL_HAVE_HDF5
  if (!write_dataset.empty()) write_d4rl(write_dataset, ds);
#endif
  AnyEnv env = make_env("pendulum");
  CqlConfig cfg;
  cfg.obs_dim = env.obs_dim();
  cfg.act_dim = env.act_dim();
  cfg.critic_hidden = cfg.actor_hidden = {hidden, hidden};
  cfg.batch = smoke ? 32 : 256;
  cfg.seed = seed;
  cfg.threads = threads;
  cfg.reward_scale = reward_scale;
  cfg.min_q_weight = min_q_weight;
  const CqlData<float> data = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
  std::printf(
      "dataset: %lld transitions, mean episode return %.1f; Q_max %.3f\n",
      static_cast<long long>(data.size()),
      [&] {
        double s = 0;
        for (double r : ds.episode_returns()) s += r;
        return s / static_cast<double>(ds.episodes().size());
      }(),
      100.0 * data.max_reward());

  CqlTrainer<float> tr(cfg, data);
  if (pretrain > 0) {
    MdpConfig mc;
    mc.trajectories = smoke ? 2 : 100;
    mc.length = smoke ? 100 : 1000;
    SyntheticMdp<ExactSampling> mdp(mc);
    const Index N = mc.trajectories * mc.length;
    std::vector<std::int32_t> s(static_cast<std::size_t>(N)), a(s.size()), s2(s.size());
    mdp.next(s, a, s2);
    const IndexTables tables(mc.states, mc.actions, cfg.obs_dim, cfg.act_dim, 0);
    ForwardDynamicsConfig pc;
    pc.batch = smoke ? 32 : 256;
    pc.updates = pretrain;
    pc.seed = seed;
    pc.threads = threads;
    ForwardDynamicsPretrainer<float> pre(tr.learner().critic(0), tr.learner().critic(1),
                                         tr.learner().q_optimizer(),
                                         {s, a, s2, &tables.states(), &tables.actions()}, pc);
    const auto t0 = std::chrono::steady_clock::now();
    double first = 0, last = 0;
    for (std::int64_t k = 0; k < pretrain; ++k) {
      last = pre.step();
      if (k == 0) first = last;
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("pre-training: %lld updates in %.1f s (%.0f/s), loss %.4f -> %.4f\n",
                static_cast<long long>(pretrain), secs, static_cast<double>(pretrain) / secs, first,
                last);
    tr.learner().hard_update_targets();
    tr.learner().q_optimizer().reset_state();  // like a loaded pre-trained model: fresh Adam
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<double> scores;
  for (std::int64_t u = 1; u <= updates; ++u) {
    const CqlStats st = tr.step();
    if (u % eval_every == 0 || u == updates) {
      const double ret = tr.evaluate(env, eval_episodes, (u - 1) / eval_every);
      const double score = normalized_score(ret, "pendulum");
      scores.push_back(score);
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf(
          "update %7lld  %6.1fs  Q loss %8.3f  cql %8.3f  alpha %.4f  return %8.1f  score %6.1f\n",
          static_cast<long long>(u), secs, st.qf1_loss + st.qf2_loss, st.cql1 + st.cql2, st.alpha,
          ret, score);
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("final (last four) %.1f  best %.1f  (%.1f updates/s)\n", final_score(scores),
              best_score(scores), static_cast<double>(updates) / secs);
  return 0;
}
