#pragma once
// Rebuilding the networks of a run from its checkpoint.h5, for `synthrl analyze` and
// `synthrl env rollout --policy CHECKPOINT`:
//   kind "cql"           train cql    modules qf1, qf2, target_qf*, policy, log_alpha
//   kind "cql_pretrain"  pretrain cql modules qf1, qf2 (forward-dynamics critics)
//   counters lm.*        pretrain gpt module "model" (GptLm)
//   config algorithm dt  train dt     module "model" (baseline or pre-trained DT)
// A network is built from the run's own config (sizes, seed) with the constructors and init
// streams the trainers use, so `init` variants reproduce a run's starting weights exactly:
// CQL critics and actor from Rng(seed, 1) (the stream `pretrain cql` starts from too); DT from
// Rng(seed, 13) (a pre-trained DT draws a GPT LM of the pre-training sizes first, then the DT,
// then copies the LM in: algo/dt/transfer.hpp); a GPT pre-training run from Rng(its seed, 11).
#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <variant>

#include "synthrl/algo/cql/config.hpp"
#include "synthrl/algo/cql/learner.hpp"
#include "synthrl/algo/dt/pretrain_run.hpp"
#include "synthrl/algo/dt/train_run.hpp"
#include "synthrl/algo/dt/transfer.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/hdf5.hpp"

namespace synthrl::app {

enum class CkptKind { kCql, kCqlPretrain, kGptPretrain, kDt };

inline const char* kind_name(CkptKind k) {
  switch (k) {
    case CkptKind::kCql:
      return "cql";
    case CkptKind::kCqlPretrain:
      return "cql_pretrain";
    case CkptKind::kGptPretrain:
      return "gpt_pretrain";
    case CkptKind::kDt:
      return "dt";
  }
  return "?";
}

/// What a checkpoint file holds.
struct CkptInfo {
  CkptKind kind = CkptKind::kCql;
  std::string path;
  nlohmann::json config;  // the run's config attribute (empty object if none)
};

/// RUN_DIR or RUN_DIR/checkpoint.h5 -> the checkpoint file; InvalidArgument if it does not exist.
inline std::string checkpoint_file(const std::string& arg, const std::string& flag) {
  std::filesystem::path p(arg);
  if (std::filesystem::is_directory(p)) p /= "checkpoint.h5";
  if (!std::filesystem::is_regular_file(p))
    fail<InvalidArgument>(flag, "checkpoint", "'" + arg + "'",
                          "a run directory with checkpoint.h5 or a checkpoint file");
  return p.string();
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
inline CkptInfo inspect_checkpoint(const std::string& path) {
  CheckpointReader r(path);
  CkptInfo info;
  info.path = path;
  info.config = nlohmann::json::object();
  if (r.has_attr("config")) {
    try {
      info.config = nlohmann::json::parse(r.attr("config"));
    } catch (const nlohmann::json::exception&) {
      fail<DataError>("inspect_checkpoint", "config attribute of '" + path + "' is not JSON");
    }
  }
  const std::string kind = r.has_attr("kind") ? r.attr("kind") : "";
  if (kind == "cql")
    info.kind = CkptKind::kCql;
  else if (kind == "cql_pretrain")
    info.kind = CkptKind::kCqlPretrain;
  else if (r.has_counter("lm.vocab"))
    info.kind = CkptKind::kGptPretrain;
  else if (r.has("model") && info.config.value("algorithm", "") == "dt")
    info.kind = CkptKind::kDt;
  else
    fail<DataError>("inspect_checkpoint", "checkpoint kind of '" + path + "'",
                    kind.empty() ? "unknown" : kind,
                    "a CQL, CQL pre-training, GPT pre-training or DT run checkpoint");
  return info;
}

template <class V>
V config_value(const CkptInfo& c, const char* key) {
  if (!c.config.contains(key))
    fail<DataError>("checkpoint config", "'" + c.path + "' has no config entry '" + key + "'");
  return c.config.at(key).get<V>();
}

// ---- CQL -------------------------------------------------------------------------------------

/// The network sizes and seed of a CQL (or CQL pre-training) run.
inline CqlConfig cql_config_of(const CkptInfo& c) {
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
/// 1)).
inline std::unique_ptr<CqlLearner<float>> fresh_cql(const CqlConfig& cfg) {
  Rng init(cfg.seed, 1);
  return std::make_unique<CqlLearner<float>>(cfg, init);
}

/// Loads what `info` holds into `L`: every module of a CQL run, or the critics of a pre-training
/// run (targets hard-copied, as `train cql --init` does).
inline void load_cql_modules(const CkptInfo& info, CqlLearner<float>& L) {
  CheckpointReader r(info.path);
  if (info.kind == CkptKind::kCql) {
    L.visit_modules([&](std::string_view name, auto& m) { r.load_module(std::string(name), m); });
  } else if (info.kind == CkptKind::kCqlPretrain) {
    r.load_module("qf1", L.critic(0));
    r.load_module("qf2", L.critic(1));
    L.hard_update_targets();
  } else {
    fail<InvalidArgument>("load_cql_modules", "checkpoint kind", kind_name(info.kind),
                          "cql or cql_pretrain");
  }
}

/// For a run fine-tuned from `pretrain cql` (config "init" names an existing checkpoint): puts
/// the critics the pre-training run started from (Rng(its seed, 1)) into `L`, so that `L` holds
/// the random init of every trained network (the paper's RI). Other runs: `L` is left alone.
inline void use_pretraining_init_critics(const CkptInfo& run, CqlLearner<float>& L) {
  std::string src = run.config.value("init", "");
  if (!src.empty() && std::filesystem::is_directory(src)) src += "/checkpoint.h5";
  if (src.empty() || !is_checkpoint_file(src)) return;
  const CkptInfo pre = inspect_checkpoint(src);
  if (pre.kind != CkptKind::kCqlPretrain) return;
  const auto P = fresh_cql(cql_config_of(pre));
  for (int c = 0; c < 2; ++c) L.critic(c) = P->critic(c);
  L.hard_update_targets();
}

// ---- DT --------------------------------------------------------------------------------------

/// A DT model of either variant.
using AnyDt =
    std::variant<std::unique_ptr<BaselineDt<float>>, std::unique_ptr<PretrainedDt<float>>>;

/// The LM sizes a pre-trained DT run started from (its `init` checkpoint, or `lm_source`).
inline GptLmConfig dt_lm_config(const CkptInfo& dt, const std::string& lm_source) {
  std::string src = lm_source;
  if (src.empty()) src = dt.config.value("init", "");
  if (src.empty() || !std::filesystem::is_regular_file(src))
    fail<InvalidArgument>("dt_lm_config", "GPT pre-training checkpoint of '" + dt.path + "'",
                          "'" + src + "'", "an existing file (recorded as the run's init)");
  return read_lm_config(CheckpointReader(src));
}

/// Which weights `fresh_dt` puts into a pre-trained DT's transformer and timestep table.
enum class DtStart {
  kShape,       ///< anything (the caller loads a checkpoint over it)
  kPretrained,  ///< the GPT checkpoint's weights: the run's own starting point (PT)
  kRandomInit,  ///< the GPT pre-training run's initial weights, Rng(its seed, 11) (RI)
};

/// The initial model of a DT run (see the file comment); `lm_checkpoint` (default: the run's
/// recorded init) is the GPT pre-training checkpoint for a pre-trained DT. A baseline DT is its
/// own random init whatever `start` is, except that kPretrained is refused for it.
inline AnyDt fresh_dt(const CkptInfo& dt, const std::string& lm_checkpoint, DtStart start) {
  const EnvInfo env = env_info(config_value<std::string>(dt, "env"));
  const auto seed = config_value<std::uint64_t>(dt, "seed");
  Rng init_rng(seed, 13);
  const bool pretrained = config_value<std::string>(dt, "variant") == "dt+pretrained";
  if (start == DtStart::kPretrained && !pretrained)
    fail<InvalidArgument>("fresh_dt", "run '" + dt.path + "'", "a baseline DT",
                          "a DT fine-tuned from a GPT checkpoint (train dt --init)");
  if (pretrained) {
    const std::string src = lm_checkpoint.empty() ? dt.config.value("init", "") : lm_checkpoint;
    const GptLmConfig lc = dt_lm_config(dt, src);
    GptLm<float> lm(lc, init_rng);  // draws from the run's stream exactly as the run did
    if (start == DtStart::kPretrained) CheckpointReader(src).load_module("model", lm);
    DtModelConfig mc = dt_config_from_lm(lc, env.obs_dim, env.act_dim);
    mc.gpt.resid_pdrop = dt.config.value("dropout", 0.2);
    auto m = std::make_unique<PretrainedDt<float>>(mc, init_rng);
    if (start == DtStart::kRandomInit) {
      const CkptInfo pre = inspect_checkpoint(src);
      Rng pre_rng(config_value<std::uint64_t>(pre, "seed"), 11);  // algo/dt/pretrain_run.hpp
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
  mc.max_timestep =
      static_cast<Index>(f.root().group("model").dataset("embed_timestep.weight").shape().at(0));
  mc.gpt.n_embd = config_value<Index>(dt, "embed");
  mc.gpt.n_layer = config_value<Index>(dt, "layers");
  mc.gpt.n_head = config_value<Index>(dt, "heads");
  mc.gpt.resid_pdrop = dt.config.value("dropout", 0.2);
  return std::make_unique<BaselineDt<float>>(mc, init_rng);
}

/// The trained model of a DT run checkpoint.
inline AnyDt load_dt(const CkptInfo& dt) {
  AnyDt m = fresh_dt(dt, "", DtStart::kShape);
  CheckpointReader r(dt.path);
  std::visit([&](auto& p) { r.load_module("model", *p); }, m);
  return m;
}

/// The training trajectories of a DT run (state statistics, windows), from `dataset` or the
/// dataset recorded in its config.
inline DtTrajectories<float> dt_trajectories(const CkptInfo& dt, const std::string& dataset) {
  const std::string path = dataset.empty() ? dt.config.value("dataset", "") : dataset;
  if (path.empty() || !std::filesystem::is_regular_file(path))
    fail<InvalidArgument>("dt_trajectories", "training dataset of '" + dt.path + "'",
                          "'" + path + "'", "an existing D4RL file (pass --dataset)");
  const AnyEnv env = make_env(config_value<std::string>(dt, "env"));
  Dataset ds = read_d4rl(path);
  const double fraction = dt.config.value("data_fraction", 1.0);
  if (fraction < 1.0)  // the episodes the run was fine-tuned on
    ds = ds.fraction(fraction,
                     dt.config.value("fraction_mode", "first") == "random" ? FractionMode::Random
                                                                           : FractionMode::First,
                     config_value<std::uint64_t>(dt, "seed"));
  return detail::dt_data_from(ds, config_value<double>(dt, "rtg_scale"), env.action_high());
}

}  // namespace synthrl::app
