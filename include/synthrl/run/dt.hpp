#pragma once
/// @file run/dt.hpp
/// A complete Decision Transformer fine-tuning run in a run directory (docs/cli.md
/// `synthrl train dt`):
///   dataset (D4RL HDF5) -> DtTrajectories -> model (baseline, or transferred from a GPT
///   pre-training checkpoint with `init`) -> `updates` DtTrainer steps -> every `eval_every`
///   updates an evaluation of `eval_episodes` return-conditioned episodes
///   config.json, progress.csv (update, seconds, loss, return, normalized_score),
///   checkpoint.h5 (model, optimiser, dropout Rng, update counter; written at every evaluation),
///   summary.json (final = mean of the last four evaluations, best).
/// `resume` reloads the checkpoint and continues; batches are a function of (seed, update) and
/// evaluation seeds of (seed, update), so the numbers equal an uninterrupted run.
/// `data_fraction` x < 1 fine-tunes on Dataset::fraction(x, fraction_mode, seed): ceil(x * E) of
/// the E episodes (the paper's data-ratio study); recorded in config.json, summary.json and the
/// checkpoint, and resuming with a different fraction or mode is an error.
///
/// Per-environment conditioning (docs/reference.md section 3; classic control chosen here):
///   env          target   rtg scale
///   hopper       3600     1000       (the reference's final_target)
///   halfcheetah  6000     1000
///   walker2d     5000     1000
///   ant          5000     1000
///   pendulum     -140      100       (a little above the scripted expert's -149 average)
///   mountaincar    95      100       (a little above the scripted expert's +89)
/// Actions are learned in [-1, 1]: dataset actions are divided by the env's (symmetric) bound
/// and the evaluation multiplies the model's action back (Pendulum's torque is [-2, 2]).
/// The loop (resume, timing, checkpoints, rows, progress bar) is run/loop.hpp's; an update, a row
/// and the checkpoint's contents are detail::DtRun's. Evaluation e at update u is seeded
/// seed * 1000003 + u.
/// Needs `synthrl::hdf5` (and `synthrl::mujoco` for the locomotion environments).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "synthrl/algo/dt/evaluate.hpp"
#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/trainer.hpp"
#include "synthrl/algo/dt/trajectories.hpp"
#include "synthrl/algo/dt/transfer.hpp"
#include "synthrl/core/format.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/core/version.hpp"
#include "synthrl/data/d4rl.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/eval/scores.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/nn/gpt_lm.hpp"
#include "synthrl/run/checkpoint_names.hpp"
#include "synthrl/run/data_fraction.hpp"
#include "synthrl/run/lm_config.hpp"
#include "synthrl/run/loop.hpp"

namespace synthrl {

/// Conditioning target and RTG scale of an environment (table in the file header).
struct DtEnvDefaults {
  double target = 0.0, rtg_scale = 1000.0;
};
inline DtEnvDefaults dt_env_defaults(std::string_view env) {
  const std::string n = resolve_env_name(env);
  if (n == "hopper") return {3600.0, 1000.0};
  if (n == "halfcheetah") return {6000.0, 1000.0};
  if (n == "walker2d") return {5000.0, 1000.0};
  if (n == "ant") return {5000.0, 1000.0};
  if (n == "pendulum") return {-140.0, 100.0};
  if (n == "mountaincar") return {95.0, 100.0};
  fail<InvalidArgument>("dt_env_defaults", "environment", n, "a registered environment");
}

/// Settings of a DT run (defaults: the paper's).
struct DtRunConfig {
  std::string dataset;  ///< D4RL-layout HDF5 file
  std::string env;      ///< environment name (or a D4RL dataset name)
  std::string init;     ///< GPT pre-training checkpoint; empty = baseline DT
  std::string out;      ///< run directory
  bool resume = false, quiet = false;
  std::int64_t updates = 100000, eval_every = 5000;
  Index eval_episodes = 10;
  double target = std::numeric_limits<double>::quiet_NaN();     ///< NaN: per-env default
  double rtg_scale = std::numeric_limits<double>::quiet_NaN();  ///< NaN: per-env default
  DtTrainConfig train{};  ///< eps is chosen by the model kind unless `eps_set`
  bool eps_set = false;
  Index embed = 128, layers = 3, heads = 1;          ///< baseline model sizes
  double dropout = 0.2;                              ///< residual/MLP dropout
  double data_fraction = 1.0;                        ///< fraction of the episodes used, (0, 1]
  FractionMode fraction_mode = FractionMode::First;  ///< first episodes, or random with the seed
};

struct DtRunResult {
  double final_score = 0, best_score = 0, seconds = 0;
  std::int64_t updates = 0;
};

namespace detail {

/// `train dt` as a RunAlgorithm (run/loop.hpp): DtTrainer updates of `model` with its own AdamW;
/// a row holds the mean loss since the last row, then the mean return of cfg.eval_episodes
/// return-conditioned episodes in `env` and its normalised score.
template <class Model>
class DtRun {
 public:
  DtRun(const DtRunConfig& cfg, Model& model, const DtTrajectories<float>& data, AnyEnv& env,
        double target, double rtg_scale, const DtTrainConfig& tc, std::string config)
      : cfg_(cfg),
        model_(model),
        data_(data),
        env_(env),
        target_(target),
        rtg_scale_(rtg_scale),
        tc_(tc),
        config_(std::move(config)),
        opt_(make_dt_optimizer(model, tc)),
        trainer_(model, opt_, tc) {}

  void step() {
    window_ += static_cast<double>(trainer_.step(data_));
    ++in_window_;
  }
  void log(ProgressRow& row) {
    const DtEvalResult ev = evaluate_dt(
        model_, env_, data_.state_mean(), data_.state_std(), tc_.context, target_, rtg_scale_,
        cfg_.eval_episodes, tc_.seed * 1000003ULL + static_cast<std::uint64_t>(row.update),
        env_.action_high());
    const double score = normalized_score(ev.mean_return, env_.info().name);
    row.values = {{"loss", window_ / static_cast<double>(std::max<std::int64_t>(1, in_window_))},
                  {"return", ev.mean_return},
                  {"normalized_score", score}};
    window_ = 0;
    in_window_ = 0;
  }
  void save(CheckpointWriter& w) {
    w.add_module(ckpt::kModel, model_);
    w.add_optimizer(ckpt::kOptimizer, opt_);
    w.add_rng(ckpt::kDropoutRng, trainer_.dropout_rng());
  }
  void save_attrs(CheckpointWriter& w) {
    w.set_attr(ckpt::kConfig, config_);
    for (const auto& [name, text] : data_fraction_attrs(cfg_.data_fraction, cfg_.fraction_mode))
      w.set_attr(name, text);
  }
  std::int64_t load(const CheckpointReader& r) {
    check_resume_fraction(r, "run_train_dt", cfg_.data_fraction, cfg_.fraction_mode);
    r.load_module(ckpt::kModel, model_);
    r.load_optimizer(ckpt::kOptimizer, opt_);
    r.load_rng(ckpt::kDropoutRng, trainer_.dropout_rng());
    return ckpt::read_update(r);
  }

 private:
  const DtRunConfig& cfg_;
  Model& model_;
  const DtTrajectories<float>& data_;
  AnyEnv& env_;
  double target_, rtg_scale_;
  DtTrainConfig tc_;
  std::string config_;
  AdamW<float> opt_;
  DtTrainer<Model> trainer_;
  double window_ = 0;
  std::int64_t in_window_ = 0;
};

template <class Model>
DtRunResult dt_loop(const DtRunConfig& cfg, Model& model, const DtTrajectories<float>& data,
                    AnyEnv& env, double target, double rtg_scale, DtTrainConfig tc, JsonObject j) {
  RunDir run(cfg.out, cfg.resume);
  run.check_not_inputs("run_train_dt", {{"--dataset", cfg.dataset}, {"--init", cfg.init}});
  DtRun<Model> algo(cfg, model, data, env, target, rtg_scale, tc, j.dump());
  const RunLoopResult done = run_loop(run, algo, j,
                                      {.updates = cfg.updates,
                                       .log_every = cfg.eval_every,
                                       .resume = cfg.resume,
                                       .record_milliseconds = true,
                                       .label = "train dt",
                                       .quiet = cfg.quiet});
  DtRunResult res;
  res.updates = cfg.updates;
  res.seconds = done.seconds;
  res.final_score = run.final_of("normalized_score");
  res.best_score = run.best_of("normalized_score");
  JsonObject extra;
  extra.set("algorithm", "dt")
      .set("env", env.info().name)
      .set("pretrained", !cfg.init.empty())
      .raw("data_fraction", shortest_decimal(cfg.data_fraction))
      .set("transitions", static_cast<std::int64_t>(data.size()));
  run.write_summary(cfg.updates, res.seconds, extra);
  return res;
}

/// DT trajectories of `d`; actions are divided by `action_scale` (the env's symmetric bound)
/// and clipped to [-1, 1], the range of the tanh head.
inline DtTrajectories<float> dt_data_from(const Dataset& d, double rtg_scale,
                                          const Vec<double>& action_scale) {
  const Index n = d.complete_steps() > 0 ? d.complete_steps() : d.size();
  Mat<float> actions = d.actions().topRows(n);
  for (Index i = 0; i < actions.rows(); ++i)
    for (Index j = 0; j < actions.cols(); ++j)
      actions(i, j) = std::clamp(static_cast<float>(actions(i, j) / action_scale(j)), -1.0f, 1.0f);
  std::vector<std::uint8_t> term(d.terminals().begin(), d.terminals().begin() + n);
  std::vector<std::uint8_t> tout(d.timeouts().begin(), d.timeouts().begin() + n);
  return DtTrajectories<float>(
      d.observations().topRows(n), actions,
      std::span<const float>(d.rewards().data(), static_cast<std::size_t>(n)), term, tout,
      rtg_scale);
}

}  // namespace detail

/// Runs (or resumes) a DT fine-tuning run; see the file header.
inline DtRunResult run_train_dt(const DtRunConfig& cfg) {
  constexpr const char* kWhere = "run_train_dt";
  require(cfg.updates >= 1, kWhere, "updates", cfg.updates, ">= 1");
  require(cfg.eval_every >= 1, kWhere, "eval_every", cfg.eval_every, ">= 1");
  require(cfg.eval_episodes >= 1, kWhere, "eval_episodes", cfg.eval_episodes, ">= 1");
  const DtEnvDefaults def = dt_env_defaults(cfg.env);
  const double target = std::isnan(cfg.target) ? def.target : cfg.target;
  const double scale = std::isnan(cfg.rtg_scale) ? def.rtg_scale : cfg.rtg_scale;
  check_positive(kWhere, "rtg_scale", scale);
  require(cfg.data_fraction > 0.0 && cfg.data_fraction <= 1.0, kWhere, "data_fraction",
          cfg.data_fraction, "in (0, 1]");
  AnyEnv env = make_env(cfg.env);
  const Dataset full = read_d4rl(cfg.dataset);
  std::optional<Dataset> part;
  if (cfg.data_fraction < 1.0)
    part = full.fraction(cfg.data_fraction, cfg.fraction_mode, cfg.train.seed);
  const Dataset& ds = part ? *part : full;
  require(ds.obs_dim() == env.obs_dim(), kWhere, "dataset obs_dim", ds.obs_dim(), env.obs_dim());
  require(ds.act_dim() == env.act_dim(), kWhere, "dataset act_dim", ds.act_dim(), env.act_dim());
  const Vec<double> act_scale = env.action_high();
  for (Index j = 0; j < act_scale.size(); ++j)
    require(act_scale(j) > 0 && std::abs(env.action_low()(j) + act_scale(j)) < 1e-12, kWhere,
            "action bounds", env.action_low()(j), "symmetric around 0");
  const DtTrajectories<float> data = detail::dt_data_from(ds, scale, act_scale);
  DtTrainConfig tc = cfg.train;
  JsonObject j;
  j.set("algorithm", "dt")
      .set("version", kVersion)
      .set("dataset", cfg.dataset)
      .set("env", env.info().name)
      .set("init", cfg.init)
      .set("seed", tc.seed)
      .set("updates", cfg.updates)
      .set("eval_every", cfg.eval_every)
      .set("eval_episodes", static_cast<std::int64_t>(cfg.eval_episodes))
      .set("target", target)
      .set("rtg_scale", scale)
      .set("batch", static_cast<std::int64_t>(tc.batch))
      .set("context", static_cast<std::int64_t>(tc.context))
      .set("lr", tc.lr)
      .set("weight_decay", tc.weight_decay)
      .set("warmup", tc.warmup)
      .set("clip_norm", tc.clip_norm)
      .set("trajectories", static_cast<std::int64_t>(data.num_trajectories()))
      .set("transitions", static_cast<std::int64_t>(data.size()))
      .set("episodes", static_cast<std::int64_t>(ds.episodes().size()))
      .raw("data_fraction", shortest_decimal(cfg.data_fraction))
      .set("fraction_mode", fraction_mode_name(cfg.fraction_mode));
  Rng init_rng(tc.seed, streams::kDtInit);
  if (!cfg.init.empty()) {
    CheckpointReader r(cfg.init);
    GptLmConfig lc = read_lm_config(r);
    GptLm<float> lm(lc, init_rng);
    r.load_module(ckpt::kModel, lm);
    DtModelConfig mc = dt_config_from_lm(lc, env.obs_dim(), env.act_dim());
    mc.gpt.resid_pdrop = cfg.dropout;
    require(data.max_length() <= mc.max_timestep && env.max_steps() <= mc.max_timestep, kWhere,
            "longest trajectory / horizon", std::max(data.max_length(), env.max_steps()),
            "<= the pre-trained positions " + std::to_string(mc.max_timestep));
    PretrainedDt<float> model(mc, init_rng);
    transfer_lm_to_dt(lm, model);
    if (!cfg.eps_set) tc.eps = 1e-6;
    tc.double_update_timestep = true;
    j.set("variant", "dt+pretrained")
        .set("eps", tc.eps)
        .set("embed", static_cast<std::int64_t>(lc.gpt.n_embd))
        .set("layers", static_cast<std::int64_t>(lc.gpt.n_layer))
        .set("heads", static_cast<std::int64_t>(lc.gpt.n_head))
        .set("dropout", cfg.dropout)
        .set("double_update_timestep", true);
    return detail::dt_loop(cfg, model, data, env, target, scale, tc, j);
  }
  DtModelConfig mc;
  mc.state_dim = env.obs_dim();
  mc.act_dim = env.act_dim();
  mc.max_timestep = std::max<Index>({1000, env.max_steps(), data.max_length()});
  mc.gpt.n_embd = cfg.embed;
  mc.gpt.n_layer = cfg.layers;
  mc.gpt.n_head = cfg.heads;
  mc.gpt.resid_pdrop = cfg.dropout;
  BaselineDt<float> model(mc, init_rng);
  if (!cfg.eps_set) tc.eps = 1e-8;
  tc.double_update_timestep = false;
  j.set("variant", "dt")
      .set("eps", tc.eps)
      .set("embed", static_cast<std::int64_t>(cfg.embed))
      .set("layers", static_cast<std::int64_t>(cfg.layers))
      .set("heads", static_cast<std::int64_t>(cfg.heads))
      .set("dropout", cfg.dropout)
      .set("double_update_timestep", false);
  return detail::dt_loop(cfg, model, data, env, target, scale, tc, j);
}

}  // namespace synthrl
