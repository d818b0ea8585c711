#pragma once
/// @file run/pretrain_cql.hpp
/// A forward-dynamics pre-training run of both CQL critics in a run directory (docs/cli.md
/// `synthrl pretrain cql`; the objective is algo/pretrain/forward_dynamics.hpp's):
///   config.json     CqlConfig, data, env, states S, actions A, transitions, pretrain_updates,
///                   pretrain_batch, version
///   progress.csv    one row per `log_every` updates (and the last): update, seconds, loss (mean
///                   over the window)
///   checkpoint.h5   modules "qf1", "qf2", optimiser "qf_opt", Rng "rng", counter "update",
///                   attributes config and kind = "cql_pretrain" (read by `train cql --init`);
///                   written with every row
///   summary.json    algorithm, seed, final_loss (loss of the last row), updates, seconds
/// The critics start from Rng(seed, kCqlInit), the stream `train cql` initialises its critics
/// from, so a fine-tuning run and its pre-training share the random init. After the last update
/// the Q heads' Adam step counters are reset (reset_q_head_steps) before the last checkpoint.
/// The loop (resume, timing, checkpoints, rows, progress bar) is run/loop.hpp's.
/// Needs `synthrl::hdf5`.

#include <cmath>
#include <cstdint>
#include <string>

#include "synthrl/algo/cql/config.hpp"
#include "synthrl/algo/cql/learner.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/core/version.hpp"
#include "synthrl/io/atomic_file.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/json_writer.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/run/checkpoint_names.hpp"
#include "synthrl/run/loop.hpp"

namespace synthrl {

/// Settings of a CQL pre-training run beyond CqlConfig (sizes, seed, threads).
struct CqlPretrainOptions {
  std::string data;  ///< transitions file (recorded; refused as an output of the run)
  std::string env;   ///< environment whose dimensions the vectors take (recorded; may be empty)
  std::string out;   ///< run directory
  bool resume = false, quiet = false;
  std::int64_t updates = 100'000, log_every = 5000;
  Index batch = 256;
};

/// What a finished run reports.
struct CqlPretrainResult {
  std::int64_t updates = 0;
  double seconds = 0.0;
  double last_loss = std::nan("");  ///< loss of the last progress row (summary.json's final_loss)
  double final_loss = 0.0;          ///< mean loss of the last four rows (0 without rows)
};

namespace detail {

/// `pretrain cql` as a RunAlgorithm (run/loop.hpp): ForwardDynamicsPretrainer updates of the
/// critics of a fresh CqlLearner; a row holds the mean loss since the last row.
class CqlPretrainRun {
 public:
  CqlPretrainRun(const CqlConfig& cfg, IndexedTransitions data, const CqlPretrainOptions& o,
                 std::string config)
      : o_(o),
        config_(std::move(config)),
        init_rng_(cfg.seed, streams::kCqlInit),
        agent_(cfg, init_rng_),
        pre_(agent_.critic(0), agent_.critic(1), agent_.q_optimizer(), data,
             ForwardDynamicsConfig{o.batch, o.updates, cfg.seed, cfg.threads}) {}

  void step() {
    acc_ += pre_.step();
    ++n_;
  }
  void log(ProgressRow& row) {
    row.values.emplace_back("loss", acc_ / static_cast<double>(n_));
    acc_ = 0;
    n_ = 0;
    if (row.update == o_.updates) reset_q_head_steps(agent_.q_optimizer());
  }
  void save(CheckpointWriter& w) {
    w.add_module(ckpt::kCritic1, agent_.critic(0));
    w.add_module(ckpt::kCritic2, agent_.critic(1));
    w.add_optimizer(ckpt::kCriticOptimizer, agent_.q_optimizer());
    w.add_rng(ckpt::kRng, pre_.rng());
  }
  void save_attrs(CheckpointWriter& w) {
    w.set_attr(ckpt::kConfig, config_);
    w.set_attr(ckpt::kKind, ckpt::kKindCqlPretrain);
  }
  std::int64_t load(const CheckpointReader& r) {
    r.load_module(ckpt::kCritic1, agent_.critic(0));
    r.load_module(ckpt::kCritic2, agent_.critic(1));
    r.load_optimizer(ckpt::kCriticOptimizer, agent_.q_optimizer());
    r.load_rng(ckpt::kRng, pre_.rng());
    pre_.set_updates(ckpt::read_update(r));
    return pre_.updates();
  }

 private:
  const CqlPretrainOptions& o_;
  std::string config_;
  Rng init_rng_;
  CqlLearner<float> agent_;
  ForwardDynamicsPretrainer<float> pre_;
  double acc_ = 0;
  std::int64_t n_ = 0;
};

}  // namespace detail

/// Runs (or resumes) forward-dynamics pre-training of the critics of `cfg` (a validated
/// CqlConfig: obs_dim, act_dim, critic_hidden, seed, threads) on `data`; see the file header.
inline CqlPretrainResult run_pretrain_cql(const CqlConfig& cfg, IndexedTransitions data,
                                          const CqlPretrainOptions& o) {
  constexpr const char* kWhere = "pretrain cql";
  RunDir run(o.out, o.resume);
  run.check_not_inputs(kWhere, {{"--data", o.data}});
  JsonObject config = cfg.to_json();
  config.set("algorithm", "cql_forward_dynamics")
      .set("data", o.data)
      .set("env", o.env)
      .set("states", static_cast<std::int64_t>(data.state_table->rows()))
      .set("actions", static_cast<std::int64_t>(data.action_table->rows()))
      .set("transitions", static_cast<std::int64_t>(data.size()))
      .set("pretrain_updates", o.updates)
      .set("pretrain_batch", static_cast<std::int64_t>(o.batch))
      .set("version", kVersion);
  detail::CqlPretrainRun algo(cfg, data, o, config.dump());
  const RunLoopResult done = run_loop(run, algo, config,
                                      {.updates = o.updates,
                                       .log_every = o.log_every,
                                       .resume = o.resume,
                                       .label = kWhere,
                                       .quiet = o.quiet,
                                       .status = "loss",
                                       .status_column = "loss"});
  CqlPretrainResult res;
  res.updates = done.updates;
  res.seconds = done.seconds;
  if (!run.rows().empty()) {
    res.last_loss = RunDir::value(run.rows().back(), "loss");
    res.final_loss = run.final_of("loss");
  }
  // Pre-training has no evaluations, so no final/best scores: like `pretrain gpt`, the summary
  // reports the loss of the last progress row.
  JsonObject summary;
  summary.set("algorithm", "cql_forward_dynamics")
      .set("seed", cfg.seed)
      .set("final_loss", res.last_loss)
      .set("updates", res.updates)
      .set("seconds", res.seconds);
  write_file_atomic(run.summary_path().string(), summary.dump(2) + "\n");
  return res;
}

}  // namespace synthrl
