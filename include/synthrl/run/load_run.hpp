#pragma once
/// @file run/load_run.hpp
/// A finished (or running) run loaded back from its checkpoint.h5, for rollouts and analysis
/// (`synthrl env rollout --policy RUN_DIR`, `synthrl analyze`):
///   kind "cql"           train cql    modules qf1, qf2, target_qf*, policy, log_alpha
///   kind "cql_pretrain"  pretrain cql modules qf1, qf2 (forward-dynamics critics)
///   counters lm.*        pretrain gpt module "model" (GptLm)
///   config algorithm dt  train dt     module "model" (baseline or pre-trained DT)
/// A network is built from the run's own config (sizes, seed) with the constructors and init
/// streams the runs use (core/streams.hpp), so `init` variants reproduce a run's starting
/// weights exactly: CQL critics and actor from Rng(seed, kCqlInit) (the stream `pretrain cql`
/// starts from too); DT from Rng(seed, kDtInit) (a pre-trained DT draws a GPT LM of the
/// pre-training sizes first, then the DT, then copies the LM in: algo/dt/transfer.hpp); a GPT
/// pre-training run from Rng(its seed, kGptInit). Needs `synthrl::hdf5`.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "synthrl/algo/cql/config.hpp"
#include "synthrl/algo/cql/learner.hpp"
#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/transfer.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/data/d4rl.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/hdf5.hpp"
#include "synthrl/io/json_reader.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/run/checkpoint_names.hpp"
#include "synthrl/run/dt.hpp"
#include "synthrl/run/lm_config.hpp"

namespace synthrl {

/// What a run checkpoint holds (the table in the file header).
enum class RunKind { kCql, kCqlPretrain, kGptPretrain, kDt };

/// "cql", "cql_pretrain", "gpt_pretrain" or "dt".
inline const char* run_kind_name(RunKind k) {
  switch (k) {
    case RunKind::kCql:
      return "cql";
    case RunKind::kCqlPretrain:
      return "cql_pretrain";
    case RunKind::kGptPretrain:
      return "gpt_pretrain";
    case RunKind::kDt:
      return "dt";
  }
  return "?";
}

/// A run checkpoint: its kind, file and the run's config.
struct RunCheckpoint {
  RunKind kind = RunKind::kCql;
  std::string path;
  JsonValue config;  ///< the run's config attribute (an empty object if none)
};

/// RUN_DIR or RUN_DIR/checkpoint.h5 -> the checkpoint file; InvalidArgument if it does not exist.
inline std::string run_checkpoint_file(const std::string& arg, const std::string& flag) {
  std::filesystem::path p(arg);
  if (std::filesystem::is_directory(p)) p /= kCheckpointFile;
  if (!std::filesystem::is_regular_file(p))
    fail<InvalidArgument>(flag, "checkpoint", "'" + arg + "'",
                          "a run directory with checkpoint.h5 or a checkpoint file");
  return p.string();
}

/// The config entry `key` of a run as V (JsonValue::get); DataError when it is absent or of
/// another type.
template <class V>
V config_value(const RunCheckpoint& c, const char* key) {
  const JsonValue* v = c.config.find(key);
  if (!v)
    fail<DataError>("checkpoint config", "'" + c.path + "' has no config entry '" + key + "'");
  return v->get<V>("checkpoint config",
                   "config entry '" + std::string(key) + "' of '" + c.path + "'");
}

/// The config entry `key` as V, or `fallback` when the run records none.
template <class V>
V config_value_or(const RunCheckpoint& c, const char* key, V fallback) {
  return c.config.contains(key) ? config_value<V>(c, key) : fallback;
}

/// Whether `path` is an HDF5 synthrl checkpoint (without throwing).
inline bool is_checkpoint_file(const std::string& path) {
  if (!std::filesystem::is_regular_file(path) || H5Fis_hdf5(path.c_str()) <= 0) return false;
  try {
    CheckpointReader r(path);
    return true;
  } catch (const Error&) {
    return false;
  }
}

/// Detects the kind of a checkpoint; DataError for a checkpoint of anything else.
inline RunCheckpoint inspect_checkpoint(const std::string& path) {
  CheckpointReader r(path);
  RunCheckpoint info;
  info.path = path;
  info.config = JsonValue::object();
  if (r.has_attr(ckpt::kConfig)) {
    info.config = JsonValue::parse(r.attr(ckpt::kConfig), "inspect_checkpoint",
                                   "config attribute of '" + path + "'");
    if (!info.config.is_object())
      fail<DataError>("inspect_checkpoint",
                      "config attribute of '" + path + "' is not a JSON object");
  }
  const std::string kind = r.has_attr(ckpt::kKind) ? r.attr(ckpt::kKind) : "";
  if (kind == ckpt::kKindCql)
    info.kind = RunKind::kCql;
  else if (kind == ckpt::kKindCqlPretrain)
    info.kind = RunKind::kCqlPretrain;
  else if (r.has_counter("lm.vocab"))
    info.kind = RunKind::kGptPretrain;
  else if (r.has(ckpt::kModel) && config_value_or<std::string>(info, "algorithm", "") == "dt")
    info.kind = RunKind::kDt;
  else
    fail<DataError>("inspect_checkpoint", "checkpoint kind of '" + path + "'",
                    kind.empty() ? "unknown" : kind,
                    "a CQL, CQL pre-training, GPT pre-training or DT run checkpoint");
  return info;
}

/// Loads the run `arg` names (RUN_DIR or RUN_DIR/checkpoint.h5; `flag` names the argument in
/// errors): its checkpoint file, kind and config. For rollouts and analysis (`synthrl env
/// rollout --policy`, `synthrl analyze`).
inline RunCheckpoint load_run(const std::string& arg, const std::string& flag) {
  return inspect_checkpoint(run_checkpoint_file(arg, flag));
}

// ---- CQL -------------------------------------------------------------------------------------

/// The network sizes and seed of a CQL (or CQL pre-training) run.
inline CqlConfig cql_config_of(const RunCheckpoint& c) {
  CqlConfig cfg;
  cfg.obs_dim = config_value<Index>(c, "obs_dim");
  cfg.act_dim = config_value<Index>(c, "act_dim");
  auto sizes = [&](const char* key) {
    std::vector<Index> out;
    for (double v : config_value<std::vector<double>>(c, key)) out.push_back(static_cast<Index>(v));
    return out;
  };
  cfg.critic_hidden = sizes("critic_hidden");
  cfg.actor_hidden = c.config.contains("actor_hidden") ? sizes("actor_hidden") : cfg.critic_hidden;
  cfg.seed = config_value<std::uint64_t>(c, "seed");
  cfg.threads = 1;
  cfg.validate("cql_config_of");
  return cfg;
}

/// A CQL learner with the initial weights of a run with `cfg` (critics and actor from Rng(seed,
/// kCqlInit)).
inline std::unique_ptr<CqlLearner<float>> fresh_cql(const CqlConfig& cfg) {
  Rng init(cfg.seed, streams::kCqlInit);
  return std::make_unique<CqlLearner<float>>(cfg, init);
}

/// Loads what `info` holds into `L`: every module of a CQL run, or the critics of a pre-training
/// run (targets hard-copied, as `train cql --init` does).
inline void load_cql_modules(const RunCheckpoint& info, CqlLearner<float>& L) {
  CheckpointReader r(info.path);
  if (info.kind == RunKind::kCql) {
    L.visit_modules([&](std::string_view name, auto& m) { r.load_module(std::string(name), m); });
  } else if (info.kind == RunKind::kCqlPretrain) {
    r.load_module(ckpt::kCritic1, L.critic(0));
    r.load_module(ckpt::kCritic2, L.critic(1));
    L.hard_update_targets();
  } else {
    fail<InvalidArgument>("load_cql_modules", "checkpoint kind", run_kind_name(info.kind),
                          "cql or cql_pretrain");
  }
}

/// For a run fine-tuned from `pretrain cql` (config "init" names an existing checkpoint): puts
/// the critics the pre-training run started from (Rng(its seed, kCqlInit)) into `L`, so that `L`
/// holds the random init of every trained network (the paper's RI). Other runs: `L` is left alone.
inline void use_pretraining_init_critics(const RunCheckpoint& run, CqlLearner<float>& L) {
  std::string src = config_value_or<std::string>(run, "init", "");
  if (!src.empty() && std::filesystem::is_directory(src)) src += std::string("/") + kCheckpointFile;
  if (src.empty() || !is_checkpoint_file(src)) return;
  const RunCheckpoint pre = inspect_checkpoint(src);
  if (pre.kind != RunKind::kCqlPretrain) return;
  const auto P = fresh_cql(cql_config_of(pre));
  for (int c = 0; c < 2; ++c) L.critic(c) = P->critic(c);
  L.hard_update_targets();
}

// ---- DT --------------------------------------------------------------------------------------

/// A DT model of either variant.
using AnyDt =
    std::variant<std::unique_ptr<BaselineDt<float>>, std::unique_ptr<PretrainedDt<float>>>;

/// The LM sizes a pre-trained DT run started from (its `init` checkpoint, or `lm_source`).
inline GptLmConfig dt_lm_config(const RunCheckpoint& dt, const std::string& lm_source) {
  std::string src = lm_source;
  if (src.empty()) src = config_value_or<std::string>(dt, "init", "");
  if (src.empty() || !std::filesystem::is_regular_file(src))
    fail<InvalidArgument>("dt_lm_config", "GPT pre-training checkpoint of '" + dt.path + "'",
                          "'" + src + "'", "an existing file (recorded as the run's init)");
  return read_lm_config(CheckpointReader(src));
}

/// Which weights `fresh_dt` puts into a pre-trained DT's transformer and timestep table.
enum class DtStart {
  kShape,       ///< anything (the caller loads a checkpoint over it)
  kPretrained,  ///< the GPT checkpoint's weights: the run's own starting point (PT)
  kRandomInit,  ///< the GPT pre-training run's initial weights, Rng(its seed, kGptInit) (RI)
};

/// The initial model of a DT run (see the file comment); `lm_checkpoint` (default: the run's
/// recorded init) is the GPT pre-training checkpoint for a pre-trained DT. A baseline DT is its
/// own random init whatever `start` is, except that kPretrained is refused for it.
inline AnyDt fresh_dt(const RunCheckpoint& dt, const std::string& lm_checkpoint, DtStart start) {
  const EnvInfo env = env_info(config_value<std::string>(dt, "env"));
  const auto seed = config_value<std::uint64_t>(dt, "seed");
  Rng init_rng(seed, streams::kDtInit);
  const bool pretrained = config_value<std::string>(dt, "variant") == "dt+pretrained";
  if (start == DtStart::kPretrained && !pretrained)
    fail<InvalidArgument>("fresh_dt", "run '" + dt.path + "'", "a baseline DT",
                          "a DT fine-tuned from a GPT checkpoint (train dt --init)");
  if (pretrained) {
    const std::string src =
        lm_checkpoint.empty() ? config_value_or<std::string>(dt, "init", "") : lm_checkpoint;
    const GptLmConfig lc = dt_lm_config(dt, src);
    GptLm<float> lm(lc, init_rng);  // draws from the run's stream exactly as the run did
    if (start == DtStart::kPretrained) CheckpointReader(src).load_module(ckpt::kModel, lm);
    DtModelConfig mc = dt_config_from_lm(lc, env.obs_dim, env.act_dim);
    mc.gpt.resid_pdrop = config_value_or(dt, "dropout", 0.2);
    auto m = std::make_unique<PretrainedDt<float>>(mc, init_rng);
    if (start == DtStart::kRandomInit) {
      const RunCheckpoint pre = inspect_checkpoint(src);
      Rng pre_rng(config_value<std::uint64_t>(pre, "seed"), streams::kGptInit);
      GptLm<float> ri(lc, pre_rng);
      transfer_lm_to_dt(ri, *m);
    } else {
      transfer_lm_to_dt(lm, *m);
    }
    return m;
  }
  DtModelConfig mc;
  mc.state_dim = env.obs_dim;
  mc.act_dim = env.act_dim;
  const h5::File f = h5::File::open(dt.path);
  mc.max_timestep = static_cast<Index>(
      f.root().group(ckpt::kModel).dataset("embed_timestep.weight").shape().at(0));
  mc.gpt.n_embd = config_value<Index>(dt, "embed");
  mc.gpt.n_layer = config_value<Index>(dt, "layers");
  mc.gpt.n_head = config_value<Index>(dt, "heads");
  mc.gpt.resid_pdrop = config_value_or(dt, "dropout", 0.2);
  return std::make_unique<BaselineDt<float>>(mc, init_rng);
}

/// The trained model of a DT run checkpoint.
inline AnyDt load_dt(const RunCheckpoint& dt) {
  AnyDt m = fresh_dt(dt, "", DtStart::kShape);
  CheckpointReader r(dt.path);
  std::visit([&](auto& p) { r.load_module(ckpt::kModel, *p); }, m);
  return m;
}

/// The training trajectories of a DT run (state statistics, windows), from `dataset` or the
/// dataset recorded in its config.
inline DtTrajectories<float> dt_trajectories(const RunCheckpoint& dt, const std::string& dataset) {
  const std::string path =
      dataset.empty() ? config_value_or<std::string>(dt, "dataset", "") : dataset;
  if (path.empty() || !std::filesystem::is_regular_file(path))
    fail<InvalidArgument>("dt_trajectories", "training dataset of '" + dt.path + "'",
                          "'" + path + "'", "an existing D4RL file (pass --dataset)");
  const AnyEnv env = make_env(config_value<std::string>(dt, "env"));
  Dataset ds = read_d4rl(path);
  const double fraction = config_value_or(dt, "data_fraction", 1.0);
  if (fraction < 1.0)  // the episodes the run was fine-tuned on
    ds = ds.fraction(fraction,
                     config_value_or<std::string>(dt, "fraction_mode", "first") == "random"
                         ? FractionMode::Random
                         : FractionMode::First,
                     config_value<std::uint64_t>(dt, "seed"));
  return detail::dt_data_from(ds, config_value<double>(dt, "rtg_scale"), env.action_high());
}

}  // namespace synthrl
