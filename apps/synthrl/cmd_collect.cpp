// `synthrl collect`: a D4RL-layout dataset collected with our own behaviour policies
// (random, scripted experts for classic control, ARS linear policies for locomotion).
#include <chrono>
#include <cmath>
#include <filesystem>
#include <utility>

#include "command.hpp"
#include "synthrl/collect/collect.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/io/paths.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/data/d4rl.hpp"
#endif

namespace {
using namespace synthrl;

struct CollectArgs {
  std::string env, kind, out, save_policy;
  Index transitions = 1000000;
  std::uint64_t seed = 0;
  double action_noise = 0.05, target = std::nan(""), max_seconds = 600;
  Index max_iterations = 2000, threads = 2, directions = 32, top = 4;
  double step = 0.02, noise = 0.03;
  bool legacy_mass = false;
};

bool has_h5_extension(const std::string& p) {
  auto ends = [&](const std::string& s) {
    return p.size() >= s.size() && p.compare(p.size() - s.size(), s.size(), s) == 0;
  };
  return ends(".h5") || ends(".hdf5");
}

void collect(const CollectArgs& a, const app::Context& ctx) {
  if (!has_h5_extension(a.out))
    fail<InvalidArgument>("--out", "file name", a.out, "a .h5 or .hdf5 file");
#ifndef SYNTHRL_HAVE_HDF5
  fail<InvalidArgument>("synthrl collect", "this build has no HDF5 support");
#else
  check_outputs_not_inputs("synthrl collect", {{"--save-policy", a.save_policy}},
                           {{"--out", a.out}});
  // Both outputs must be files that can be made, checked before the collection (which can take
  // long); a policy that still cannot be written takes the dataset written before it away.
  for (const auto& [flag, path] :
       {std::pair<std::string, std::string>{"--out", a.out}, {"--save-policy", a.save_policy}}) {
    namespace fs = std::filesystem;
    const fs::path p(path), dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    std::error_code ec;
    if (!path.empty() && (fs::is_directory(p, ec) || !fs::is_directory(dir, ec)))
      fail<InvalidArgument>("synthrl collect", flag, "'" + path + "'",
                            "a file name in an existing folder");
  }
  const auto t0 = std::chrono::steady_clock::now();
  CollectConfig cfg;
  cfg.kind = parse_dataset_kind(a.kind);
  cfg.transitions = a.transitions;
  cfg.seed = a.seed;
  cfg.action_noise = a.action_noise;
  cfg.expert_target = a.target;
  cfg.max_seconds = a.max_seconds;
  cfg.max_iterations = a.max_iterations;
  cfg.ars.threads = a.threads;
  cfg.ars.directions = a.directions;
  cfg.ars.top = a.top;
  cfg.ars.step = a.step;
  cfg.ars.noise = a.noise;
  cfg.ars.validate();
  if (!ctx.quiet)
    cfg.log = [](const std::string& s) { std::cerr << "collect: " << s << std::endl; };
  const std::string name = resolve_env_name(a.env);
  const EnvOptions opt{a.legacy_mass};
  make_env(name, opt);  // fails early (exit 2) for tasks this build cannot run
  CollectReport rep;
  Dataset d = collect_dataset([&] { return make_env(name, opt); }, name, cfg, &rep);
  d.extras()["metadata/synthrl/kind"] = NdArray::string(rep.kind);
  d.extras()["metadata/synthrl/env"] = NdArray::string(name);
  d.extras()["metadata/synthrl/legacy_mass"] =
      NdArray::from(std::vector<std::int32_t>{a.legacy_mass ? 1 : 0}, {});
  d.extras()["metadata/synthrl/seed"] =
      NdArray::from(std::vector<std::int64_t>{static_cast<std::int64_t>(a.seed)}, {});
  const LinearPolicy* behaviour = rep.expert_policy   ? &*rep.expert_policy
                                  : rep.medium_policy ? &*rep.medium_policy
                                                      : nullptr;
  if (!a.save_policy.empty() && !behaviour)  // refused before anything is written
    fail<InvalidArgument>("--save-policy", "policy", rep.kind + " data of " + name,
                          "an ARS-collected kind on a locomotion task");
  write_d4rl(a.out, d);
  if (!a.save_policy.empty()) {
    try {
      save_linear_policy(a.save_policy, *behaviour, name);
    } catch (...) {
      std::error_code ec;
      std::filesystem::remove(a.out, ec);
      throw;
    }
  }
  const auto num = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  const ReferenceScores ref = reference_scores(name);
  ctx.emit(
      {{"out", a.out},
       {"env", name},
       {"kind", rep.kind},
       {"seed", a.seed},
       {"legacy_mass", a.legacy_mass},
       {"transitions", rep.transitions},
       {"episodes", rep.episodes},
       {"mean_episode_return", num(rep.mean_episode_return)},
       {"mean_episode_normalized_score",
        num(std::isfinite(rep.mean_episode_return) ? normalized_score(rep.mean_episode_return, ref)
                                                   : NAN)},
       {"behaviour_return", num(rep.behaviour_return)},
       {"medium_return", num(rep.medium_return)},
       {"expert_return", num(rep.expert_return)},
       {"target", num(rep.target)},
       {"target_reached", rep.target_reached},
       {"ars_iterations", rep.ars_iterations},
       {"ars_env_steps", rep.ars_env_steps},
       {"ars_seconds", rep.ars_seconds},
       {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}});
#endif
}

void setup(CLI::App& parent, app::Context& ctx) {
  auto a = std::make_shared<CollectArgs>();
  auto* c = parent.add_subcommand("collect",
                                  "Collect a D4RL-layout dataset with our own behaviour policies");
  c->add_option("--env", a->env, "hopper, halfcheetah, walker2d, ant, pendulum, mountaincar")
      ->required();
  c->add_option("--kind", a->kind, "random | medium | expert | medium-replay | medium-expert")
      ->required()
      ->check(CLI::IsMember({"random", "medium", "expert", "medium-replay", "medium-expert"}));
  c->add_option("--transitions", a->transitions,
                "Rows of the file (medium-replay: at most; medium-expert: total of both halves)")
      ->check(CLI::Range(Index{1}, Index{100000000}))
      ->capture_default_str();
  c->add_option("--seed", a->seed, "Seed of ARS, resets and action noise")->capture_default_str();
  c->add_option("--out", a->out, "Output .h5 file (written atomically)")->required();
  c->add_option(
       "--action-noise", a->action_noise,
       "Gaussian sigma added to behaviour actions (0: deterministic, no infos/action_log_probs)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  c->add_option("--target", a->target,
                "ARS expert return at which training stops (default per task)");
  c->add_option("--max-seconds", a->max_seconds, "ARS wall-clock budget (0 = none)")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  c->add_option("--max-iterations", a->max_iterations, "ARS iteration budget")
      ->check(CLI::Range(Index{1}, Index{10000000}))
      ->capture_default_str();
  c->add_option("--threads", a->threads, "ARS rollout threads")
      ->check(CLI::Range(Index{1}, Index{256}))
      ->capture_default_str();
  c->add_option("--directions", a->directions, "ARS directions N")
      ->check(CLI::Range(Index{1}, Index{100000}))
      ->capture_default_str();
  c->add_option("--top", a->top, "ARS top directions b (<= N)")
      ->check(CLI::Range(Index{1}, Index{100000}))
      ->capture_default_str();
  c->add_option("--step", a->step, "ARS step size alpha")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_option("--noise", a->noise, "ARS exploration noise nu")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_flag("--legacy-mass", a->legacy_mass, "Locomotion: mujoco-py (MuJoCo <= 2.1.0) masses");
  c->add_option("--save-policy", a->save_policy, "Also write the ARS behaviour policy (text file)");
  c->callback([a, &ctx] { collect(*a, ctx); });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(collect, setup)
