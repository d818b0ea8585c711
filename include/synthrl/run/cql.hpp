#pragma once
/// @file run/cql.hpp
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
/// The loop (resume, timing, checkpoints, rows, progress bar) is run/loop.hpp's; an update, a
/// row (the means of the eight CqlStats below over the updates since the last row, then the
/// evaluation's return and normalised score) and the checkpoint's contents are CqlRun's.
/// Requires the HDF5 component (synthrl::hdf5).

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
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
#include "synthrl/run/checkpoint_names.hpp"
#include "synthrl/run/data_fraction.hpp"
#include "synthrl/run/loop.hpp"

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
  bool quiet = false;         ///< no progress bar ("train cql") on stderr
};

/// Writes the whole learner state (every module, the three Adam states) and the training RNG.
template <class Trainer>
void write_cql_state(CheckpointWriter& w, Trainer& tr) {
  tr.learner().visit_modules(
      [&](std::string_view name, auto& m) { w.add_module(std::string(name), m); });
  tr.learner().visit_optimizers(
      [&](std::string_view name, auto& o) { w.add_optimizer(std::string(name), o); });
  w.add_rng(ckpt::kRng, tr.rng());
}

/// The string attributes of a CQL checkpoint: `config`, `kind` = "cql", then every (name, text)
/// of `attrs`.
inline void write_cql_attrs(CheckpointWriter& w, const std::string& config,
                            const CheckpointAttrs& attrs) {
  w.set_attr(ckpt::kConfig, config);
  w.set_attr(ckpt::kKind, ckpt::kKindCql);
  for (const auto& [name, text] : attrs) w.set_attr(name, text);
}

/// Restores what write_cql_state wrote and the update counter. DataError when the architecture
/// differs.
template <class Trainer>
void read_cql_state(const CheckpointReader& r, Trainer& tr) {
  tr.learner().visit_modules(
      [&](std::string_view name, auto& m) { r.load_module(std::string(name), m); });
  tr.learner().visit_optimizers(
      [&](std::string_view name, auto& o) { r.load_optimizer(std::string(name), o); });
  r.load_rng(ckpt::kRng, tr.rng());
  tr.set_updates(ckpt::read_update(r));
}

/// Writes the whole learner state, the training RNG, the update counter and string attributes
/// (`config`, `kind` = "cql", then every (name, text) of `attrs`).
template <class Trainer>
void save_cql_checkpoint(Trainer& tr, const std::filesystem::path& path, const std::string& config,
                         const CheckpointAttrs& attrs = {}) {
  CheckpointWriter w(path.string());
  write_cql_state(w, tr);
  w.set_counter(ckpt::kUpdate, tr.updates());
  write_cql_attrs(w, config, attrs);
  w.commit();
}

/// Restores what save_cql_checkpoint wrote. DataError when the architecture differs.
template <class Trainer>
void load_cql_checkpoint(Trainer& tr, const std::filesystem::path& path) {
  read_cql_state(CheckpointReader(path.string()), tr);
}

/// Loads pre-trained critics ("qf1", "qf2"; optionally "qf_opt") and hard-copies the targets.
template <class Learner>
void load_pretrained_critics(Learner& L, const std::filesystem::path& path, bool keep_optimizer) {
  CheckpointReader r(path.string());
  for (const char* name : {ckpt::kCritic1, ckpt::kCritic2})
    if (!r.has(name))
      fail<DataError>("load_pretrained_critics", std::string("no critic '") + name + "' in '" +
                                                     path.string() +
                                                     "' (not a CQL pre-training checkpoint)");
  r.load_module(ckpt::kCritic1, L.critic(0));
  r.load_module(ckpt::kCritic2, L.critic(1));
  L.hard_update_targets();
  if (keep_optimizer) {
    if (!r.has(ckpt::kCriticOptimizer))
      fail<DataError>(
          "load_pretrained_critics",
          std::string("no optimiser '") + ckpt::kCriticOptimizer + "' in '" + path.string() + "'");
    r.load_optimizer(ckpt::kCriticOptimizer, L.q_optimizer());
  }
}

namespace detail {

/// `train cql` as a RunAlgorithm (run/loop.hpp): CqlTrainer updates; a row holds the window
/// means of the eight statistics below, then the return of cfg.eval_episodes episodes in `env`
/// (evaluation e = (update - 1) / eval_every; NaN without episodes) and its normalised score.
template <class Trainer, Environment E>
class CqlRun {
 public:
  static constexpr std::array<const char*, 8> kColumns = {
      "alpha_loss", "policy_loss", "qf1_loss", "qf2_loss", "cql1", "cql2", "alpha", "q1_data"};

  CqlRun(Trainer& tr, E& env, const CqlConfig& cfg, const CqlRunOptions& opt, std::string config)
      : tr_(tr),
        env_(env),
        cfg_(cfg),
        opt_(opt),
        ref_(find_reference_scores(opt.env_name)),
        config_(std::move(config)),
        attrs_(data_fraction_attrs(opt.data_fraction, opt.fraction_mode)) {}

  void step() {
    const CqlStats st = tr_.step();
    const std::array<double, 8> v = {st.alpha_loss, st.policy_loss, st.qf1_loss, st.qf2_loss,
                                     st.cql1,       st.cql2,        st.alpha,    st.q1_data};
    for (std::size_t k = 0; k < v.size(); ++k) acc_[k] += v[k];
    ++n_acc_;
  }
  void log(ProgressRow& row) {
    const std::int64_t eval_index = (row.update - 1) / cfg_.eval_every;
    const double ret =
        cfg_.eval_episodes > 0 ? tr_.evaluate(env_, cfg_.eval_episodes, eval_index) : std::nan("");
    const double score = ref_ ? normalized_score(ret, *ref_) : ret;
    for (std::size_t k = 0; k < kColumns.size(); ++k) {
      row.values.emplace_back(kColumns[k], acc_[k] / static_cast<double>(n_acc_));
      acc_[k] = 0;
    }
    n_acc_ = 0;
    row.values.emplace_back("return", ret);
    row.values.emplace_back("normalized_score", score);
  }
  void save(CheckpointWriter& w) { write_cql_state(w, tr_); }
  void save_attrs(CheckpointWriter& w) { write_cql_attrs(w, config_, attrs_); }
  std::int64_t load(const CheckpointReader& r) {
    check_resume_fraction(r, "run_cql", opt_.data_fraction, opt_.fraction_mode);
    read_cql_state(r, tr_);
    return tr_.updates();
  }

 private:
  Trainer& tr_;
  E& env_;
  const CqlConfig& cfg_;
  const CqlRunOptions& opt_;
  std::optional<ReferenceScores> ref_;
  std::string config_;
  CheckpointAttrs attrs_;
  std::array<double, 8> acc_{};
  std::int64_t n_acc_ = 0;
};

}  // namespace detail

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
  detail::CqlRun<CqlTrainer<T>, E> algo(tr, env, cfg, opt, config.dump());
  if (!resuming(run, opt.resume) && !opt.init_checkpoint.empty())
    load_pretrained_critics(tr.learner(), opt.init_checkpoint, opt.init_keep_optimizer);
  const RunLoopResult done = run_loop(run, algo, config,
                                      {.updates = cfg.updates,
                                       .log_every = cfg.eval_every,
                                       .resume = opt.resume,
                                       .label = "train cql",
                                       .quiet = opt.quiet});
  JsonObject extra;
  extra.set("algorithm", "cql")
      .set("env", opt.env_name)
      .set("seed", cfg.seed)
      .raw("data_fraction", shortest_decimal(opt.data_fraction))
      .set("transitions", static_cast<std::int64_t>(data.size()));
  run.write_summary(done.updates, done.seconds, extra);
  JsonObject out = extra;
  out.set("final", run.final_of("normalized_score"))
      .set("best", run.best_of("normalized_score"))
      .set("updates", done.updates)
      .set("run_dir", run.path().string());
  return out;
}

}  // namespace synthrl
