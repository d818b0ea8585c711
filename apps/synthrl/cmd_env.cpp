// `synthrl env list` and `synthrl env rollout`: the registered environments and seeded rollouts
// of a policy (random, the scripted experts, a saved ARS policy, or a trained CQL / DT run).
#include <cmath>
#include <filesystem>

#include "command.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/env/rollout.hpp"
#include "synthrl/eval/scores.hpp"
#include "synthrl/io/progress.hpp"

#include "policy_arg.hpp"

namespace {
using namespace synthrl;

nlohmann::json info_json(const EnvInfo& e) {
  return {{"name", e.name},
          {"gym_id", e.gym_id},
          {"obs_dim", e.obs_dim},
          {"act_dim", e.act_dim},
          {"horizon", e.max_steps},
          {"ref_min_score", e.ref_min},
          {"ref_max_score", e.ref_max},
          {"needs_mujoco", e.needs_mujoco},
          {"available", !e.needs_mujoco || kHaveMujoco}};
}

struct RolloutArgs {
  std::string env, policy = "random", dataset;
  Index episodes = 10;
  std::uint64_t seed = 0;
  double noise = 0.0;
  bool legacy_mass = false;
};

void rollout(const RolloutArgs& a, const app::Context& ctx) {
  AnyEnv env = make_env(a.env, EnvOptions{a.legacy_mass});
  std::vector<double> returns, scores;
  std::vector<Index> lengths;
  std::vector<bool> terminated;
  const ReferenceScores ref{env.info().ref_min, env.info().ref_max};
  ProgressBar bar("rollout " + env.info().name, a.episodes, !ctx.quiet);
  std::string kind = a.policy == "random" || a.policy == "scripted" ? a.policy : "ars";
#ifdef SYNTHRL_HAVE_HDF5
  const auto ckpt = app::policy_checkpoint(a.policy);
  if (ckpt) kind = run_kind_name(ckpt->kind);
  if (ckpt && ckpt->kind == RunKind::kDt) {
    // Return-conditioned episodes need the history, so evaluate_dt drives the whole episode;
    // an episode shorter than the horizon ended by termination.
    app::DtPolicy dt = app::dt_policy(*ckpt, env, a.dataset);
    const DtEvalResult r = dt.run(env, a.episodes, a.seed);
    returns = r.returns;
    lengths = r.lengths;
    for (std::size_t k = 0; k < returns.size(); ++k) {
      terminated.push_back(lengths[k] < env.max_steps());
      scores.push_back(normalized_score(returns[k], ref));
    }
  } else
#endif
  {
    AnyPolicy policy = app::make_policy_arg(a.policy, env, a.noise, a.seed);
    for (Index k = 0; k < a.episodes; ++k) {
      const EpisodeStats s =
          run_episode(env, policy, episode_seed(a.seed, static_cast<std::uint64_t>(k)));
      returns.push_back(s.ret);
      lengths.push_back(s.length);
      terminated.push_back(s.terminated);
      scores.push_back(normalized_score(s.ret, ref));
      if (k + 1 < a.episodes) bar.update(k + 1);
    }
  }
  bar.finish();
  double mean = 0, var = 0;
  for (double r : returns) mean += r;
  mean /= static_cast<double>(returns.size());
  for (double r : returns) var += (r - mean) * (r - mean);
  const double sd =
      returns.size() > 1 ? std::sqrt(var / static_cast<double>(returns.size() - 1)) : 0.0;
  ctx.emit({{"env", env.info().name},
            {"policy", a.policy},
            {"policy_kind", kind},
            {"episodes", a.episodes},
            {"seed", a.seed},
            {"legacy_mass", a.legacy_mass},
            {"returns", returns},
            {"lengths", lengths},
            {"terminated", terminated},
            {"normalized_scores", scores},
            {"mean_return", mean},
            {"std_return", sd},
            {"mean_normalized_score", normalized_score(mean, ref)}});
}

void setup(CLI::App& parent, app::Context& ctx) {
  auto* env =
      parent.add_subcommand("env", "List environments or roll out a policy (JSON on stdout)");
  env->require_subcommand(1);

  auto* list = env->add_subcommand("list", "JSON array: name, sizes, horizon, reference scores");
  list->callback([&ctx] {
    nlohmann::json arr = nlohmann::json::array();
    for (const auto& e : list_envs()) arr.push_back(info_json(e));
    ctx.emit(arr);
  });

  auto args = std::make_shared<RolloutArgs>();
  auto* ro = env->add_subcommand(
      "rollout", "Seeded episodes of a policy: returns, lengths, normalised scores");
  ro->add_option("--env", args->env, "Environment, gym id or D4RL dataset name")->required();
  ro->add_option("--policy", args->policy,
                 "random | scripted (pendulum, mountaincar) | an ARS policy file | a train cql / "
                 "train dt run (RUN_DIR or RUN_DIR/checkpoint.h5)")
      ->capture_default_str();
  ro->add_option("--episodes", args->episodes, "Number of episodes")
      ->check(CLI::Range(Index{1}, Index{1000000000}))
      ->required();
  ro->add_option("--dataset", args->dataset,
                 "DT runs: dataset for the state statistics (default: the run's own)")
      ->check(CLI::ExistingPath);
  ro->add_option("--seed", args->seed, "Seed of resets and policy noise")->capture_default_str();
  ro->add_option("--noise", args->noise, "Gaussian action noise sigma (scripted/ARS policies)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  ro->add_flag("--legacy-mass", args->legacy_mass,
               "Locomotion: mujoco-py (MuJoCo <= 2.1.0) masses");
  ro->callback([args, &ctx] { rollout(*args, ctx); });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(env, setup)
