#pragma once
/// @file algo/cql/run.hpp
/// A CQL run in a run directory (docs/cli.md): config.json, progress.csv (one row per evaluation),
/// checkpoint.h5 (all networks, the three Adam states, the training RNG, the update counter;
/// rewritten atomically after every evaluation), summary.json (final = mean normalised score of
/// the last four evaluations, best).
///
///   resume:  loads checkpoint.h5, drops progress rows after its update counter and continues;
///            the numbers equal an uninterrupted run (same seed), wall seconds aside.
///   init:    critics (and optionally the Q optimiser state) from a pre-training checkpoint
///            (`pretrain cql`), targets hard-copied; the Q head is kept as it is.
///   NaN:     a non-finite loss stops the run with NumericalError; the last checkpoint (from the
///            last evaluation) is left untouched.
///   data:    `data` may be a fraction of the dataset's episodes (the paper's data-ratio study,
///            Dataset::fraction, chosen by the caller); the fraction and mode are recorded in
///            config.json, summary.json and the checkpoint, and resuming with a different fraction
///            is an error.
/// Requires the HDF5 component (synthrl::hdf5).

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "synthrl/algo/cql/trainer.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/format.hpp"
#include "synthrl/core/version.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/eval/scores.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/run_dir.hpp"

namespace synthrl {

/// Options of run_cql beyond CqlConfig.
struct CqlRunOptions {
  std::string env_name;  ///< for normalised scores and config.json
  std::string dataset;   ///< recorded in config.json
  bool resume = false;
  std::string init_checkpoint;       ///< empty: fresh critics
  bool init_keep_optimizer = false;  ///< also load the Q optimiser moments from init
  double data_fraction = 1.0;        ///< fraction of the dataset's episodes in `data`, (0, 1]
  FractionMode fraction_mode = FractionMode::First;  ///< how those episodes were picked
  std::int64_t episodes = 0;  ///< episodes in `data` (recorded; 0 = not given)
  /// Called after every evaluation (update, normalised score); for progress output.
  std::function<void(std::int64_t, double)> on_eval;
};

/// Writes the whole learner state, the training RNG, the update counter and string attributes
/// (`config`, `kind` = "cql", then every (name, text) of `attrs`).
template <class Trainer>
void save_cql_checkpoint(Trainer& tr, const std::filesystem::path& path, const std::string& config,
                         const std::vector<std::pair<std::string, std::string>>& attrs = {}) {
  CheckpointWriter w(path.string());
  tr.learner().visit_modules(
      [&](std::string_view name, auto& m) { w.add_module(std::string(name), m); });
  tr.learner().visit_optimizers(
      [&](std::string_view name, auto& o) { w.add_optimizer(std::string(name), o); });
  w.add_rng("rng", tr.rng());
  w.set_counter("update", tr.updates());
  w.set_attr("config", config);
  w.set_attr("kind", "cql");
  for (const auto& [name, text] : attrs) w.set_attr(name, text);
  w.commit();
}

/// Resuming must train on the same data: InvalidArgument when the checkpoint at `path` records a
/// different fraction or mode (checkpoints without the attributes used all the data, "first").
inline void check_cql_resume_fraction(const std::filesystem::path& path, double fraction,
                                      FractionMode mode) {
  CheckpointReader r(path.string());
  const std::string f =
      r.has_attr("data_fraction") ? r.attr("data_fraction") : shortest_decimal(1.0);
  const std::string m = r.has_attr("fraction_mode") ? r.attr("fraction_mode") : "first";
  if (f != shortest_decimal(fraction) || m != fraction_mode_name(mode))
    fail<InvalidArgument>("run_cql", "data fraction on resume",
                          shortest_decimal(fraction) + " " + fraction_mode_name(mode),
                          f + " " + m + " (as recorded in " + path.string() + ")");
}

/// Restores what save_cql_checkpoint wrote. DataError when the architecture differs.
template <class Trainer>
void load_cql_checkpoint(Trainer& tr, const std::filesystem::path& path) {
  CheckpointReader r(path.string());
  tr.learner().visit_modules(
      [&](std::string_view name, auto& m) { r.load_module(std::string(name), m); });
  tr.learner().visit_optimizers(
      [&](std::string_view name, auto& o) { r.load_optimizer(std::string(name), o); });
  r.load_rng("rng", tr.rng());
  tr.set_updates(r.counter("update", 0, kMaxCheckpointUpdates));
}

/// Loads pre-trained critics ("qf1", "qf2"; optionally "qf_opt") and hard-copies the targets.
template <class Learner>
void load_pretrained_critics(Learner& L, const std::filesystem::path& path, bool keep_optimizer) {
  CheckpointReader r(path.string());
  for (const char* name : {"qf1", "qf2"})
    if (!r.has(name))
      fail<DataError>("load_pretrained_critics", std::string("no critic '") + name + "' in '" +
                                                     path.string() +
                                                     "' (not a CQL pre-training checkpoint)");
  r.load_module("qf1", L.critic(0));
  r.load_module("qf2", L.critic(1));
  L.hard_update_targets();
  if (keep_optimizer) {
    if (!r.has("qf_opt"))
      fail<DataError>("load_pretrained_critics",
                      "no optimiser 'qf_opt' in '" + path.string() + "'");
    r.load_optimizer("qf_opt", L.q_optimizer());
  }
}

/// Runs (or resumes) CQL in `run`, evaluating in `env` every cfg.eval_every updates and at the end.
/// Returns the summary written to summary.json.
template <std::floating_point T, Environment E>
JsonObject run_cql(const CqlConfig& cfg, const CqlData<T>& data, E& env, RunDir& run,
                   const CqlRunOptions& opt) {
  if (!(opt.data_fraction > 0.0 && opt.data_fraction <= 1.0))
    fail<InvalidArgument>("run_cql", "data_fraction", opt.data_fraction, "in (0, 1]");
  // The critic pass stacks batch x cql_n_actions sampled actions of each kind: refuse sizes
  // whose row count would overflow or could never be allocated (one flag each is not enough).
  const long double stacked = static_cast<long double>(cfg.batch) *
                              (2.0L * static_cast<long double>(cfg.cql_n_actions) + 1.0L);
  if (!(stacked <= static_cast<long double>(std::int64_t{1} << 31)))
    fail<InvalidArgument>("run_cql", "--batch x --cql-n-actions",
                          std::to_string(cfg.batch) + " x " + std::to_string(cfg.cql_n_actions),
                          "batch x (2 x cql_n_actions + 1) <= 2^31 rows");
  for (const auto* hidden : {&cfg.critic_hidden, &cfg.actor_hidden}) {
    long double weights = 0, in = static_cast<long double>(cfg.obs_dim + cfg.act_dim);
    for (const Index h : *hidden) {
      weights += in * static_cast<long double>(h);
      in = static_cast<long double>(h);
    }
    if (!(weights <= static_cast<long double>(std::int64_t{1} << 30)))
      fail<InvalidArgument>("run_cql", "--hidden", static_cast<double>(weights),
                            "layer sizes with at most 2^30 weights per network");
  }
  run.check_not_inputs("run_cql", {{"--dataset", opt.dataset}, {"--init", opt.init_checkpoint}});
  CqlTrainer<T> tr(cfg, data);
  JsonObject config = cfg.to_json();
  config.set("algorithm", "cql")
      .set("env", opt.env_name)
      .set("dataset", opt.dataset)
      .set("init", opt.init_checkpoint)
      .set("init_keep_optimizer", opt.init_keep_optimizer)
      .set("q_max", tr.q_max())
      .set("transitions", static_cast<std::int64_t>(data.size()))
      .raw("data_fraction", shortest_decimal(opt.data_fraction))
      .set("fraction_mode", fraction_mode_name(opt.fraction_mode));
  if (opt.episodes > 0) config.set("episodes", opt.episodes);
  config.set("version", kVersion);
  const std::string config_text = config.dump();
  const auto ckpt = run.checkpoint_path();
  const std::vector<std::pair<std::string, std::string>> data_attrs = {
      {"data_fraction", shortest_decimal(opt.data_fraction)},
      {"fraction_mode", fraction_mode_name(opt.fraction_mode)}};
  if (opt.resume && std::filesystem::exists(ckpt)) {
    check_cql_resume_fraction(ckpt, opt.data_fraction, opt.fraction_mode);
    load_cql_checkpoint(tr, ckpt);
    run.truncate_after(tr.updates());
  } else {
    if (!opt.init_checkpoint.empty())
      load_pretrained_critics(tr.learner(), opt.init_checkpoint, opt.init_keep_optimizer);
    run.write_config(config);
    save_cql_checkpoint(tr, ckpt, config_text, data_attrs);  // before the first progress row
  }
  const auto ref = find_reference_scores(opt.env_name);
  const auto t0 = std::chrono::steady_clock::now();
  double base_seconds = run.rows().empty() ? 0.0 : run.rows().back().seconds;
  auto seconds = [&] {
    return base_seconds +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::int64_t n_acc = 0;
  while (tr.updates() < cfg.updates) {
    const CqlStats st = tr.step();
    const double v[8] = {st.alpha_loss, st.policy_loss, st.qf1_loss, st.qf2_loss,
                         st.cql1,       st.cql2,        st.alpha,    st.q1_data};
    for (int k = 0; k < 8; ++k) acc[k] += v[k];
    ++n_acc;
    if (tr.updates() % cfg.eval_every == 0 || tr.updates() == cfg.updates) {
      const std::int64_t eval_index = (tr.updates() - 1) / cfg.eval_every;
      const double ret =
          cfg.eval_episodes > 0 ? tr.evaluate(env, cfg.eval_episodes, eval_index) : std::nan("");
      const double score = ref ? normalized_score(ret, *ref) : ret;
      ProgressRow row;
      row.update = tr.updates();
      row.seconds = seconds();
      const char* names[8] = {"alpha_loss", "policy_loss", "qf1_loss", "qf2_loss",
                              "cql1",       "cql2",        "alpha",    "q1_data"};
      for (int k = 0; k < 8; ++k) {
        row.values.emplace_back(names[k], acc[k] / static_cast<double>(n_acc));
        acc[k] = 0;
      }
      n_acc = 0;
      row.values.emplace_back("return", ret);
      row.values.emplace_back("normalized_score", score);
      run.append(std::move(row));
      save_cql_checkpoint(tr, ckpt, config_text, data_attrs);
      if (opt.on_eval) opt.on_eval(tr.updates(), score);
    }
  }
  JsonObject extra;
  extra.set("algorithm", "cql")
      .set("env", opt.env_name)
      .set("seed", cfg.seed)
      .raw("data_fraction", shortest_decimal(opt.data_fraction))
      .set("transitions", static_cast<std::int64_t>(data.size()));
  run.write_summary(tr.updates(), seconds(), extra);
  JsonObject out = extra;
  out.set("final", run.final_of("normalized_score"))
      .set("best", run.best_of("normalized_score"))
      .set("updates", tr.updates())
      .set("run_dir", run.path().string());
  return out;
}

}  // namespace synthrl
