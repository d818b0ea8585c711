// Fine-tune CQL on a D4RL-layout HDF5 file, optionally after pre-training both critics on
// synthetic MDP transitions (the paper's forward-dynamics objective), and print normalised scores.
//   1. load the file (observations, actions, rewards, terminals, timeouts, infos/*, metadata/*),
//      print what it holds (behaviour log-probs, the algorithm that collected it);
//   2. (optional) pre-train both critics on synthetic MDP transitions mapped to the task's state
//      and action sizes by the index tables;
//   3. SAC+CQL on d4rl.qlearning_dataset's transitions, evaluated in the file's environment.
// With --smoke the program first collects a small Pendulum "medium" dataset with the library
// (scripted expert mixed with uniform actions) and writes it in the D4RL layout itself.
//
//   example_cql_d4rl FILE.hdf5 [--env NAME] [--updates N] [--pretrain N] [--hidden H]
//                    [--eval-every K] [--eval-episodes E] [--seed S] [--threads T]
//   example_cql_d4rl --smoke
// NAME defaults to the file name's prefix (hopper_medium-v2.hdf5 -> hopper).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "synthrl/algo/cql/trainer.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/eval/scores.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/transitions.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/collect/collect.hpp"
#include "synthrl/data/d4rl.hpp"
#endif

using namespace synthrl;

namespace {
struct Args {
  std::string file, env;
  bool smoke = false;
  std::int64_t updates = 10000, pretrain = 0, eval_every = 2000;
  Index hidden = 256, eval_episodes = 10;
  std::uint64_t seed = 0;
  int threads = 2;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto next = [&] {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "missing value after %s\n", s.c_str());
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (s == "--smoke")
      a.smoke = true;
    else if (s == "--env")
      a.env = next();
    else if (s == "--updates")
      a.updates = std::stoll(next());
    else if (s == "--pretrain")
      a.pretrain = std::stoll(next());
    else if (s == "--hidden")
      a.hidden = std::stol(next());
    else if (s == "--eval-every")
      a.eval_every = std::stoll(next());
    else if (s == "--eval-episodes")
      a.eval_episodes = std::stol(next());
    else if (s == "--seed")
      a.seed = std::stoull(next());
    else if (s == "--threads")
      a.threads = std::stoi(next());
    else if (!s.empty() && s[0] != '-' && a.file.empty())
      a.file = s;
    else {
      std::fprintf(stderr, "unknown argument %s\n", s.c_str());
      std::exit(2);
    }
  }
  return a;
}
}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  Args args = parse(argc, argv);
#ifndef SYNTHRL_HAVE_HDF5
  std::printf("this build has no HDF5 support: D4RL files cannot be read\n");
  return args.smoke ? 0 : 2;
#else
  try {
    if (args.smoke) {
      // A tiny D4RL file of our own: 3 Pendulum episodes of the "medium" recipe.
      CollectConfig cc;
      cc.kind = DatasetKind::Medium;
      cc.transitions = 600;
      cc.seed = 1;
      args.file = "cql_d4rl_smoke.hdf5";
      args.env = "pendulum";
      write_d4rl(args.file, collect_dataset([] { return make_env("pendulum"); }, "pendulum", cc));
      args.updates = 40;
      args.pretrain = 20;
      args.hidden = 16;
      args.eval_every = 20;
      args.eval_episodes = 1;
    }
    if (args.file.empty()) {
      std::fprintf(stderr, "usage: example_cql_d4rl FILE.hdf5 [--env NAME] ... | --smoke\n");
      return 2;
    }
    if (args.env.empty()) {  // hopper_medium-v2.hdf5 -> hopper
      const std::string base = std::filesystem::path(args.file).filename().string();
      args.env = base.substr(0, base.find_first_of("_-."));
    }
    const std::string name = resolve_env_name(args.env);

    // 1. The file, as d4rl.OfflineEnv.get_dataset reads it.
    const Dataset ds = read_d4rl(args.file);
    std::printf("%s: %lld steps, %zu episodes, env %s\n", args.file.c_str(),
                static_cast<long long>(ds.size()), ds.episodes().size(), name.c_str());
    const auto& x = ds.extras();
    if (x.count("metadata/algorithm"))
      std::printf("  collected by %s (iteration %.0f)\n", x.at("metadata/algorithm").text.c_str(),
                  x.count("metadata/iteration") ? x.at("metadata/iteration").as_double(0) : 0.0);
    if (x.count("metadata/policy/output_distribution"))
      std::printf("  behaviour distribution: %s\n",
                  x.at("metadata/policy/output_distribution").text.c_str());
    if (x.count("infos/action_log_probs")) {
      const NdArray& lp = x.at("infos/action_log_probs");
      double s = 0;
      for (std::size_t i = 0; i < lp.size(); ++i) s += lp.as_double(i);
      std::printf("  mean behaviour log-prob %.3f\n", s / static_cast<double>(lp.size()));
    }
    for (const auto& p : ds.problems()) std::printf("  note: %s\n", p.c_str());

    AnyEnv env = make_env(name);
    CqlConfig cfg;  // docs/reference.md section 6 defaults, the network width from --hidden
    cfg.obs_dim = env.obs_dim();
    cfg.act_dim = env.act_dim();
    cfg.critic_hidden = cfg.actor_hidden = {args.hidden, args.hidden};
    cfg.batch = args.smoke ? 32 : 256;
    cfg.seed = args.seed;
    cfg.threads = args.threads;
    const CqlData<float> data = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
    std::printf("  %lld CQL transitions (timeout steps dropped, as qlearning_dataset does)\n",
                static_cast<long long>(data.size()));
    CqlTrainer<float> tr(cfg, data);

    // 2. Synthetic pre-training: s' = P(s, a) of a random MDP, S = A = 100, through index tables.
    if (args.pretrain > 0) {
      MdpConfig mc;
      mc.trajectories = args.smoke ? 2 : 100;
      mc.length = args.smoke ? 100 : 1000;
      SyntheticMdp<ExactSampling> mdp(mc);
      const Index N = mc.trajectories * mc.length;
      std::vector<std::int32_t> s(static_cast<std::size_t>(N)), a(s.size()), s2(s.size());
      mdp.next(s, a, s2);
      const IndexTables tables(mc.states, mc.actions, cfg.obs_dim, cfg.act_dim, 0);
      ForwardDynamicsConfig pc;
      pc.batch = cfg.batch;
      pc.updates = args.pretrain;
      pc.seed = args.seed;
      pc.threads = args.threads;
      ForwardDynamicsPretrainer<float> pre(tr.learner().critic(0), tr.learner().critic(1),
                                           tr.learner().q_optimizer(),
                                           {s, a, s2, &tables.states(), &tables.actions()}, pc);
      double first = 0, last = 0;
      for (std::int64_t k = 0; k < args.pretrain; ++k) {
        last = pre.step();
        if (k == 0) first = last;
      }
      std::printf("pre-training: %lld updates, loss %.4f -> %.4f\n",
                  static_cast<long long>(args.pretrain), first, last);
      tr.learner().hard_update_targets();        // targets start from the pre-trained critics
      tr.learner().q_optimizer().reset_state();  // fresh Adam moments for fine-tuning
    }

    // 3. Fine-tuning with periodic evaluations of the deterministic policy.
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<double> scores;
    for (std::int64_t u = 1; u <= args.updates; ++u) {
      const CqlStats st = tr.step();
      if (u % args.eval_every == 0 || u == args.updates) {
        const double ret = tr.evaluate(env, args.eval_episodes, (u - 1) / args.eval_every);
        scores.push_back(normalized_score(ret, name));
        std::printf("update %7lld  Q loss %8.3f  return %9.1f  normalised score %6.1f\n",
                    static_cast<long long>(u), st.qf1_loss + st.qf2_loss, ret, scores.back());
      }
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("final (mean of the last four) %.1f  best %.1f  (%.1f updates/s)\n",
                final_score(scores), best_score(scores), static_cast<double>(args.updates) / secs);
    if (args.smoke) std::filesystem::remove(args.file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_cql_d4rl: %s\n", e.what());
    return 1;
  }
  return 0;
#endif
}
