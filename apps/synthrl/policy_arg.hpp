#pragma once
// The `--policy` argument of `synthrl env rollout`: "random", "scripted" (classic-control
// experts), an ARS policy file written by `synthrl collect --save-policy`, or a run checkpoint
// (RUN_DIR or RUN_DIR/checkpoint.h5; needs HDF5):
//   train cql  deterministic actor, env action = low + (tanh(mu) + 1) (high - low) / 2 (as the
//              CQL evaluation)
//   train dt   return-conditioned episodes (algo/dt/evaluate.hpp) with the run's target return,
//              RTG scale, context and the state statistics of the episodes it was trained on
// The kind is detected from the file; anything else is an InvalidArgument naming the choices.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "synthrl/algo/ars/linear_policy.hpp"
#include "synthrl/env/registry.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/algo/dt/evaluate.hpp"
#include "synthrl/run/load_run.hpp"
#endif

namespace synthrl::app {

inline constexpr const char* kPolicyChoices =
    "random, scripted, an ARS policy file written by `synthrl collect --save-policy`, or a "
    "train cql / train dt run (RUN_DIR or its checkpoint.h5)";

#ifdef SYNTHRL_HAVE_HDF5
/// The run checkpoint a `--policy` value names, if it names one (a directory with
/// checkpoint.h5 or a checkpoint file).
/// A run directory's checkpoint is read as one, so that damage is the DataError or IoError
/// naming it (exit 1), not an unknown --policy; a file is one only if it reads as a checkpoint.
inline std::optional<RunCheckpoint> policy_checkpoint(const std::string& spec) {
  const std::filesystem::path p(spec);
  if (std::filesystem::is_directory(p) && std::filesystem::is_regular_file(p / kCheckpointFile))
    return inspect_checkpoint((p / kCheckpointFile).string());
  if (!is_checkpoint_file(p.string())) return std::nullopt;
  return inspect_checkpoint(p.string());
}

/// The run's environment must be `env` (InvalidArgument otherwise).
inline void require_policy_env(const RunCheckpoint& c, const AnyEnv& env) {
  const std::string run_env = config_value_or<std::string>(c, "env", "");
  if (run_env.empty() || resolve_env_name(run_env) != env.info().name)
    fail<InvalidArgument>("--policy", "policy environment", run_env.empty() ? "unknown" : run_env,
                          env.info().name);
}

/// The deterministic actor of a CQL run as a policy of `env`.
inline AnyPolicy cql_policy(const RunCheckpoint& c, const AnyEnv& env) {
  require_policy_env(c, env);
  const CqlConfig cfg = cql_config_of(c);
  if (cfg.obs_dim != env.obs_dim() || cfg.act_dim != env.act_dim())
    fail<InvalidArgument>("--policy", "policy shape", shape_str(cfg.act_dim, cfg.obs_dim),
                          shape_str(env.act_dim(), env.obs_dim()));
  std::shared_ptr<CqlLearner<float>> L = fresh_cql(cfg);
  load_cql_modules(c, *L);
  const Vec<double> low = env.action_low(), high = env.action_high();
  auto obs = std::make_shared<Mat<float>>(1, cfg.obs_dim);
  auto act = std::make_shared<Mat<float>>(1, cfg.act_dim);
  return [L, low, high, obs, act](const Vec<double>& o) {
    obs->row(0) = o.transpose().cast<float>();
    L->act(*obs, *act);
    Vec<double> a(low.size());
    for (Index j = 0; j < a.size(); ++j)
      a(j) = low(j) + (static_cast<double>((*act)(0, j)) + 1.0) * 0.5 * (high(j) - low(j));
    return a;
  };
}

/// A DT run ready for return-conditioned rollouts.
struct DtPolicy {
  AnyDt model;
  Vec<double> mean, std;  // (S) state statistics of the training episodes
  Index context = 0;
  double target = 0.0, rtg_scale = 1.0;

  /// `episodes` episodes, episode k reset with episode_seed(seed, k) (as `env rollout`).
  DtEvalResult run(AnyEnv& env, Index episodes, std::uint64_t seed) {
    return std::visit(
        [&](auto& m) {
          return evaluate_dt(*m, env, mean, std, context, target, rtg_scale, episodes, seed,
                             env.action_high());
        },
        model);
  }
};

/// Loads a DT run (statistics from `dataset`, or the dataset recorded in the run).
inline DtPolicy dt_policy(const RunCheckpoint& c, const AnyEnv& env, const std::string& dataset) {
  require_policy_env(c, env);
  DtPolicy p;
  p.model = load_dt(c);
  const DtTrajectories<float> data = dt_trajectories(c, dataset);
  p.mean = data.state_mean();
  p.std = data.state_std();
  p.context = config_value<Index>(c, "context");
  p.target = config_value<double>(c, "target");
  p.rtg_scale = config_value<double>(c, "rtg_scale");
  return p;
}
#endif

/// A per-step policy for `spec` (everything but DT runs, which `env rollout` drives through
/// evaluate_dt). Throws InvalidArgument for an unknown value or a policy of another env.
inline AnyPolicy make_policy_arg(const std::string& spec, const AnyEnv& env, double noise,
                                 std::uint64_t seed) {
  if (spec == "random") return UniformPolicy(env.action_low(), env.action_high(), seed);
  if (spec == "scripted") return make_scripted_policy(env.info().name, noise, seed);
  if (std::filesystem::is_regular_file(spec) && is_linear_policy_file(spec)) {
    LoadedLinearPolicy p = load_linear_policy(spec);
    if (resolve_env_name(p.env) != env.info().name)
      fail<InvalidArgument>("--policy", "policy environment", p.env, env.info().name);
    if (p.policy.obs_dim() != env.obs_dim() || p.policy.act_dim() != env.act_dim())
      fail<InvalidArgument>("--policy", "policy shape",
                            shape_str(p.policy.act_dim(), p.policy.obs_dim()),
                            shape_str(env.act_dim(), env.obs_dim()));
    p.policy.set_action_noise(noise, seed);
    return p.policy;
  }
#ifdef SYNTHRL_HAVE_HDF5
  if (const auto c = policy_checkpoint(spec)) {
    if (c->kind == RunKind::kCql) return cql_policy(*c, env);
    fail<InvalidArgument>("--policy", "checkpoint kind", run_kind_name(c->kind),
                          "a train cql or train dt run (pre-training checkpoints have no policy)");
  }
#endif
  fail<InvalidArgument>("--policy", "policy", spec, kPolicyChoices);
}

}  // namespace synthrl::app
