// `synthrl pretrain cql` and `synthrl train cql` (docs/cli.md): forward-dynamics pre-training of
// the CQL critics on synthetic transitions, and SAC+CQL on an offline dataset with evaluation in
// the environment. Thin layer over include/synthrl/run/{pretrain_cql,cql}.hpp.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "fraction_arg.hpp"
#include "parents.hpp"
#include "synthrl/algo/cql/config.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/synthetic/csv_io.hpp"
#include "synthrl/synthetic/transitions.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/data/format.hpp"
#include "synthrl/run/cql.hpp"
#include "synthrl/run/pretrain_cql.hpp"
#include "synthrl/synthetic/hdf5_io.hpp"
#endif

namespace {
using synthrl::Index;
using synthrl::InvalidArgument;

[[noreturn]] void bad(const std::string& cmd, const std::string& flag, const std::string& got,
                      const std::string& expected) {
  throw InvalidArgument(cmd + ": " + flag + " (got " + got + ", expected " + expected + ")");
}

std::vector<Index> parse_hidden(const std::string& cmd, const std::string& s) {
  std::vector<Index> out;
  std::stringstream ss(s);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    try {
      std::size_t used = 0;
      const long v = std::stol(cell, &used);
      if (used != cell.size() || v < 1) throw std::invalid_argument("");
      out.push_back(v);
    } catch (const std::exception&) {
      bad(cmd, "--hidden", "'" + s + "'", "comma-separated positive sizes like 256,256");
    }
  }
  if (out.empty())
    bad(cmd, "--hidden", "'" + s + "'", "comma-separated positive sizes like 256,256");
  return out;
}

// The critic of `pretrain cql` is refused as `train cql` refuses it (run_cql): at most 2^30
// weights, so that no --hidden size reaches an allocation that could never succeed.
void check_hidden_weights(const std::string& cmd, Index inputs, const std::string& text,
                          const std::vector<Index>& hidden) {
  long double weights = 0, in = static_cast<long double>(inputs);
  for (const Index h : hidden) {
    weights += in * static_cast<long double>(h);
    in = static_cast<long double>(h);
  }
  if (!(weights <= static_cast<long double>(Index{1} << 30)))
    bad(cmd, "--hidden", "'" + text + "'", "layer sizes with at most 2^30 weights per network");
}

bool ends_with(const std::string& s, const std::string& suf) {
  return s.size() >= suf.size() && s.compare(s.size() - suf.size(), suf.size(), suf) == 0;
}

struct PretrainOpts {
  std::string data, env, out;
  Index obs_dim = 0, act_dim = 0, states = 0, actions = 0;
  std::int64_t updates = 100'000, log_every = 5000;
  Index batch = 256;
  std::uint64_t seed = 0;
  int threads = 2;
  std::string hidden = "256,256";
  bool resume = false;
};

struct TrainOpts {
  std::string dataset, env, init, out, hidden = "256,256";
  std::int64_t updates = 1'000'000, eval_every = 5000;
  Index eval_episodes = 10, batch = 256, n_actions = 3;
  double min_q_weight = 5.0, data_fraction = 1.0;
  std::string fraction_mode = "first";
  std::uint64_t seed = 0;
  bool safe_q = true, resume = false, keep_optimizer = false;
  int threads = 2;
};

#ifdef SYNTHRL_HAVE_HDF5
void run_pretrain(const PretrainOpts& o, const synthrl::app::Context& ctx) {
  const std::string cmd = "pretrain cql";
  synthrl::CqlConfig cfg;
  if (!o.env.empty()) {
    const synthrl::EnvInfo info = synthrl::env_info(o.env);
    cfg.obs_dim = info.obs_dim;
    cfg.act_dim = info.act_dim;
    if (o.obs_dim && o.obs_dim != info.obs_dim)
      bad(cmd, "--obs-dim", std::to_string(o.obs_dim),
          std::to_string(info.obs_dim) + " (the env's)");
    if (o.act_dim && o.act_dim != info.act_dim)
      bad(cmd, "--act-dim", std::to_string(o.act_dim),
          std::to_string(info.act_dim) + " (the env's)");
  } else {
    if (o.obs_dim < 1 || o.act_dim < 1)
      bad(cmd, "--env or --obs-dim/--act-dim", "neither", "an environment name or both dimensions");
    cfg.obs_dim = o.obs_dim;
    cfg.act_dim = o.act_dim;
  }
  cfg.critic_hidden = parse_hidden(cmd, o.hidden);
  cfg.seed = o.seed;
  cfg.threads = std::min(o.threads, 2);  // two lanes at most
  cfg.validate(cmd);
  synthrl::require_regular_file(cmd, "--data", o.data);
  synthrl::TransitionData td;
  if (ends_with(o.data, ".csv"))
    td = synthrl::read_transition_csv(o.data);
  else if (ends_with(o.data, ".h5") || ends_with(o.data, ".hdf5"))
    td = synthrl::read_transition_hdf5(o.data);
  else
    bad(cmd, "--data", "'" + o.data + "'", "a .csv, .h5 or .hdf5 transitions file");
  if (td.states.empty()) throw synthrl::DataError(cmd + ": no transitions in '" + o.data + "'");
  std::int32_t max_s = 0, max_a = 0;
  for (std::size_t i = 0; i < td.states.size(); ++i) {
    max_s = std::max({max_s, td.states[i], td.next_states[i]});
    max_a = std::max(max_a, td.actions[i]);
  }
  const Index S = o.states ? o.states : Index{max_s} + 1,
              A = o.actions ? o.actions : Index{max_a} + 1;
  // The index tables hold one vector per id: refuse sizes that could never be allocated.
  if (static_cast<long double>(S) * cfg.obs_dim + static_cast<long double>(A) * cfg.act_dim >
      static_cast<long double>(Index{1} << 30))
    bad(cmd, "--states x --obs-dim + --actions x --act-dim",
        std::to_string(S) + " x " + std::to_string(cfg.obs_dim) + " + " + std::to_string(A) +
            " x " + std::to_string(cfg.act_dim),
        "index tables of at most 2^30 numbers");
  check_hidden_weights(cmd, cfg.obs_dim + cfg.act_dim, o.hidden, cfg.critic_hidden);
  const synthrl::IndexTables tables(S, A, cfg.obs_dim, cfg.act_dim, 0);

  synthrl::CqlPretrainOptions po;
  po.data = o.data;
  po.env = o.env;
  po.out = o.out;
  po.resume = o.resume;
  po.quiet = ctx.quiet;
  po.updates = o.updates;
  po.log_every = o.log_every;
  po.batch = o.batch;
  const synthrl::CqlPretrainResult r =
      synthrl::run_pretrain_cql(cfg,
                                synthrl::IndexedTransitions{td.states, td.actions, td.next_states,
                                                            &tables.states(), &tables.actions()},
                                po);
  nlohmann::json j;
  j["run_dir"] = o.out;
  j["updates"] = r.updates;
  j["final_loss"] = r.final_loss;
  j["seconds"] = r.seconds;
  j["updates_per_second"] = r.seconds > 0 ? static_cast<double>(o.updates) / r.seconds : 0.0;
  ctx.emit(j);
}

void run_train(const TrainOpts& o, const synthrl::app::Context& ctx) {
  const std::string cmd = "train cql";
  synthrl::AnyEnv env = synthrl::make_env(o.env);
  synthrl::CqlConfig cfg;
  cfg.obs_dim = env.obs_dim();
  cfg.act_dim = env.act_dim();
  cfg.critic_hidden = cfg.actor_hidden = parse_hidden(cmd, o.hidden);
  cfg.batch = o.batch;
  cfg.cql_n_actions = o.n_actions;
  cfg.min_q_weight = o.min_q_weight;
  cfg.updates = o.updates;
  cfg.eval_every = o.eval_every;
  cfg.eval_episodes = o.eval_episodes;
  cfg.seed = o.seed;
  cfg.safe_q = o.safe_q;
  cfg.threads = std::min(o.threads, 2);  // two lanes at most
  cfg.validate(cmd);
  if (o.init.empty() && o.keep_optimizer) bad(cmd, "--keep-optimizer", "set", "--init as well");
  std::string init = o.init;
  if (!init.empty() && std::filesystem::is_directory(init))
    init = (std::filesystem::path(init) / synthrl::kCheckpointFile).string();
  if (!init.empty() && !std::filesystem::exists(init))
    bad(cmd, "--init", "'" + o.init + "'", "an existing checkpoint");
  if (!(o.data_fraction > 0.0 && o.data_fraction <= 1.0))
    bad(cmd, "--data-fraction", std::to_string(o.data_fraction), "a number in (0, 1]");
  const synthrl::FractionMode mode = synthrl::app::fraction_mode_of(o.fraction_mode);
  const synthrl::Dataset full = synthrl::load_dataset(o.dataset);
  // The paper's data-ratio study: fine-tune on ceil(x * episodes) of them (random: run seed), or
  // on the reference's int(x * n) of the n transitions (one subset for every seed).
  const bool by_episode = o.data_fraction < 1.0 && mode != synthrl::FractionMode::Reference;
  std::optional<synthrl::Dataset> part;
  if (by_episode) part = full.fraction(o.data_fraction, mode, o.seed);
  const synthrl::Dataset& ds = part ? *part : full;
  if (ds.obs_dim() != cfg.obs_dim || ds.act_dim() != cfg.act_dim)
    bad(cmd, "--dataset",
        "obs/act dims " + std::to_string(ds.obs_dim()) + "/" + std::to_string(ds.act_dim()),
        std::to_string(cfg.obs_dim) + "/" + std::to_string(cfg.act_dim) + " (env '" + o.env + "')");
  auto data = synthrl::make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
  const bool by_transition = o.data_fraction < 1.0 && mode == synthrl::FractionMode::Reference;
  if (by_transition) data = data.rows(synthrl::reference_subset(data.size(), o.data_fraction));
  synthrl::RunDir run(o.out, o.resume);
  synthrl::CqlRunOptions ro;
  ro.env_name = o.env;
  ro.dataset = o.dataset;
  ro.resume = o.resume;
  ro.init_checkpoint = init;
  ro.init_keep_optimizer = o.keep_optimizer;
  ro.data_fraction = o.data_fraction;
  ro.fraction_mode = mode;
  ro.episodes =
      by_transition ? 0 : static_cast<std::int64_t>(ds.episodes().size());  // 0: not recorded
  ro.quiet = ctx.quiet;
  synthrl::JsonObject summary;
  try {
    summary = synthrl::run_cql<float>(cfg, data, env, run, ro);
  } catch (const synthrl::NumericalError& e) {
    throw synthrl::NumericalError(std::string(e.what()) + "; the last good checkpoint is " +
                                  run.checkpoint_path().string());
  }
  std::cout << summary.dump() << std::endl;
}
#endif

void setup(CLI::App& app, synthrl::app::Context& ctx) {
  auto po = std::make_shared<PretrainOpts>();
  CLI::App* pre = synthrl::app::pretrain_command(app)->add_subcommand(
      "cql", "Forward-dynamics pre-training of both CQL critics on synthetic transitions");
  pre->add_option("--data", po->data, "Transitions file (.csv or .h5 from `generate transitions`)")
      ->required();
  pre->add_option("--env", po->env, "Environment whose obs/act dims the vectors take");
  pre->add_option("--obs-dim", po->obs_dim, "State vector dimension (without --env)")
      ->check(CLI::PositiveNumber);
  pre->add_option("--act-dim", po->act_dim, "Action vector dimension (without --env)")
      ->check(CLI::PositiveNumber);
  pre->add_option("--states", po->states, "Number of state ids of the tables (default: max id + 1)")
      ->check(CLI::PositiveNumber);
  pre->add_option("--actions", po->actions,
                  "Number of action ids of the tables (default: max id + 1)")
      ->check(CLI::PositiveNumber);
  pre->add_option("--updates", po->updates, "Pre-training updates")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  pre->add_option("--batch", po->batch, "Batch size")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  pre->add_option("--log-every", po->log_every, "Updates per progress row")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  pre->add_option("--hidden", po->hidden, "Critic hidden sizes")->capture_default_str();
  pre->add_option("--seed", po->seed, "Seed (critic init stream shared with `train cql`)")
      ->capture_default_str();
  pre->add_option("--threads", po->threads, "1, or 2+ for the two critics on two lanes")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  pre->add_option("--out", po->out, "Run directory")->required();
  pre->add_flag("--resume", po->resume, "Continue from RUN_DIR/checkpoint.h5");
  pre->callback([po, &ctx] {
#ifdef SYNTHRL_HAVE_HDF5
    run_pretrain(*po, ctx);
#else
    (void)ctx;
    throw synthrl::IoError("pretrain cql: this build has no HDF5 (checkpoints need it)");
#endif
  });

  auto to = std::make_shared<TrainOpts>();
  CLI::App* tr = synthrl::app::train_command(app)->add_subcommand(
      "cql", "SAC+CQL on an offline dataset, evaluated in the environment");
  tr->add_option("--dataset", to->dataset, "D4RL/Minari dataset file")
      ->required()
      ->check(CLI::ExistingPath);
  tr->add_option("--env", to->env, "Environment (registry name or D4RL dataset name)")->required();
  tr->add_option("--init", to->init, "Pre-trained critics: RUN_DIR or RUN_DIR/checkpoint.h5");
  tr->add_flag("--keep-optimizer", to->keep_optimizer, "With --init: keep the Q optimiser moments");
  tr->add_option("--updates", to->updates, "Updates")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  tr->add_option("--eval-every", to->eval_every, "Updates between evaluations")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  tr->add_option("--eval-episodes", to->eval_episodes, "Episodes per evaluation")
      ->capture_default_str()
      ->check(CLI::Range(Index{0}, Index{1000000000}));
  tr->add_option("--batch", to->batch, "Batch size")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  tr->add_option("--hidden", to->hidden, "Hidden sizes of critics and actor")
      ->capture_default_str();
  tr->add_option("--cql-n-actions", to->n_actions, "Sampled actions of each kind")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  tr->add_option("--min-q-weight", to->min_q_weight, "CQL weight")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  tr->add_option("--seed", to->seed, "Seed (also picks the episodes of --fraction-mode random)")
      ->capture_default_str();
  synthrl::app::add_fraction_options(tr, to->data_fraction, to->fraction_mode);
  tr->add_flag("--safe-q,!--no-safe-q", to->safe_q,
               "Clamp the target at max(max reward, 0) / (1 - discount), an upper bound on Q for "
               "any reward sign (100 x max reward when it is positive; default on)");
  tr->add_option("--threads", to->threads, "1, or 2+ for the two critics on two lanes")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  tr->add_option("--out", to->out, "Run directory")->required();
  tr->add_flag("--resume", to->resume, "Continue from RUN_DIR/checkpoint.h5");
  tr->callback([to, &ctx] {
#ifdef SYNTHRL_HAVE_HDF5
    run_train(*to, ctx);
#else
    (void)ctx;
    throw synthrl::IoError("train cql: this build has no HDF5 (datasets need it)");
#endif
  });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(cql, setup)
