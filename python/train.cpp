// The CQL and DT trainers with their pre-training objectives, composed from the headers as the
// `synthrl` program composes them (apps/synthrl/cmd_cql.cpp, run/cql.hpp,
// run/dt.hpp, run/pretrain_gpt.hpp), so the same settings give the same numbers.
// Updates and evaluations run without the GIL.
#include <cmath>
#include <memory>
#include <optional>

#include "common.hpp"
#include "synthrl/algo/cql/trainer.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/eval/scores.hpp"
#include "synthrl/synthetic/transitions.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/run/cql.hpp"
#include "synthrl/run/dt.hpp"
#include "synthrl/run/pretrain_gpt.hpp"
#endif

namespace synthrl::python {
namespace {

py::dict stats_dict(const CqlStats& s) {
  py::dict d;
  d["alpha_loss"] = s.alpha_loss;
  d["policy_loss"] = s.policy_loss;
  d["qf1_loss"] = s.qf1_loss;
  d["qf2_loss"] = s.qf2_loss;
  d["cql1"] = s.cql1;
  d["cql2"] = s.cql2;
  d["alpha"] = s.alpha;
  d["log_pi"] = s.log_pi;
  d["q1_data"] = s.q1_data;
  d["target_q"] = s.target_q;
  return d;
}

/// A CQL trainer with the transitions it borrows (never moved: heap-held by Python).
struct PyCql {
  CqlData<float> data;
  std::unique_ptr<CqlTrainer<float>> trainer;
};

std::unique_ptr<PyCql> make_cql(const Dataset& full, const AnyEnv& env,
                                std::optional<CqlConfig> config, double fraction,
                                const std::string& mode_name, const py::kwargs& kw) {
  CqlConfig cfg = with_fields(config.value_or(CqlConfig{}), kw);
  if (cfg.obs_dim == 0) cfg.obs_dim = env.obs_dim();
  if (cfg.act_dim == 0) cfg.act_dim = env.act_dim();
  cfg.validate("CqlTrainer");
  if (!(fraction > 0.0 && fraction <= 1.0))
    fail<InvalidArgument>("CqlTrainer", "data_fraction", fraction, "in (0, 1]");
  const FractionMode mode = parse_fraction_mode(mode_name);
  // As `synthrl train cql`: episodes for first/random, the reference's transitions otherwise.
  auto out = std::make_unique<PyCql>();
  const bool by_episode = fraction < 1.0 && mode != FractionMode::Reference;
  std::optional<Dataset> part;
  if (by_episode) part = full.fraction(fraction, mode, cfg.seed);
  out->data = make_cql_data<float>(part ? *part : full, env.action_low(), env.action_high(), cfg);
  if (fraction < 1.0 && mode == FractionMode::Reference)
    out->data = out->data.rows(reference_subset(out->data.size(), fraction));
  out->trainer = std::make_unique<CqlTrainer<float>>(cfg, out->data);
  return out;
}

void bind_cql_config(py::module_& m) {
  py::class_<CqlConfig> c(m, "CqlConfig",
                          "Every number of a CQL run (algo/cql/config.hpp); 0 dims: the env's.");
  c.def_readwrite("obs_dim", &CqlConfig::obs_dim, "observation dimension (0: from the env)")
      .def_readwrite("act_dim", &CqlConfig::act_dim, "action dimension (0: from the env)")
      .def_readwrite("critic_hidden", &CqlConfig::critic_hidden, "critic hidden sizes")
      .def_readwrite("actor_hidden", &CqlConfig::actor_hidden, "actor hidden sizes")
      .def_readwrite("batch", &CqlConfig::batch, "minibatch size")
      .def_readwrite("cql_n_actions", &CqlConfig::cql_n_actions, "sampled actions of each kind")
      .def_readwrite("min_q_weight", &CqlConfig::min_q_weight, "CQL weight")
      .def_readwrite("cql_temp", &CqlConfig::cql_temp, "logsumexp temperature")
      .def_readwrite("importance_sampling", &CqlConfig::importance_sampling,
                     "CQL(H) with importance sampling")
      .def_readwrite("discount", &CqlConfig::discount, "gamma")
      .def_readwrite("soft_target_tau", &CqlConfig::soft_target_tau, "target update rate")
      .def_readwrite("policy_lr", &CqlConfig::policy_lr, "actor learning rate")
      .def_readwrite("qf_lr", &CqlConfig::qf_lr, "critic learning rate")
      .def_readwrite("alpha_lr", &CqlConfig::alpha_lr, "entropy-temperature learning rate")
      .def_readwrite("automatic_entropy", &CqlConfig::automatic_entropy, "learn alpha")
      .def_readwrite("target_entropy", &CqlConfig::target_entropy, "NaN: -act_dim")
      .def_readwrite("fixed_alpha", &CqlConfig::fixed_alpha, "alpha without automatic entropy")
      .def_readwrite("backup_entropy", &CqlConfig::backup_entropy,
                     "subtract alpha log pi in the target")
      .def_readwrite("action_clip", &CqlConfig::action_clip, "dataset actions clipped to +-this")
      .def_readwrite("reward_scale", &CqlConfig::reward_scale, "reward multiplier")
      .def_readwrite("reward_bias", &CqlConfig::reward_bias, "reward offset")
      .def_readwrite("safe_q", &CqlConfig::safe_q,
                     "clamp the target at max(r_max, 0) / (1 - discount)")
      .def_readwrite("log_std_multiplier_init", &CqlConfig::log_std_multiplier_init,
                     "actor log-std init")
      .def_readwrite("log_std_offset_init", &CqlConfig::log_std_offset_init, "actor log-std offset")
      .def_readwrite("updates", &CqlConfig::updates, "updates of a run")
      .def_readwrite("eval_every", &CqlConfig::eval_every, "updates between evaluations")
      .def_readwrite("eval_episodes", &CqlConfig::eval_episodes, "episodes per evaluation")
      .def_readwrite("seed", &CqlConfig::seed, "seed")
      .def_readwrite("threads", &CqlConfig::threads, "1 or 2 lanes (same bits)");
  add_config_methods(c);
  c.def(
      "to_json", [](const CqlConfig& x) { return x.to_json().dump(); }, "The config as JSON text.");
}

void bind_cql(py::module_& m) {
  py::class_<PyCql>(m, "CqlTrainer",
                    "SAC+CQL on an offline dataset (algo/cql/trainer.hpp), as `synthrl train cql`: "
                    "the same config and seed give the same updates and evaluations.")
      .def(py::init(&make_cql), py::arg("dataset"), py::arg("env"), py::arg("config") = py::none(),
           py::arg("data_fraction") = 1.0, py::arg("fraction_mode") = "first",
           "CqlTrainer(dataset, env, config=None, data_fraction=1.0, fraction_mode='first', "
           "**fields): d4rl.qlearning_dataset transitions of the dataset (or of the fraction "
           "picked as `--fraction-mode` does), actions mapped from the env's bounds; fields "
           "override CqlConfig().")
      .def(
          "step",
          [](PyCql& c) {
            CqlStats s;
            {
              py::gil_scoped_release free;
              s = c.trainer->step();
            }
            return stats_dict(s);
          },
          "One update; returns its statistics (alpha_loss, policy_loss, qf1_loss, ...).")
      .def(
          "steps",
          [](PyCql& c, std::int64_t n) {
            CqlStats mean;
            double* fields[] = {&mean.alpha_loss, &mean.policy_loss, &mean.qf1_loss, &mean.qf2_loss,
                                &mean.cql1,       &mean.cql2,        &mean.alpha,    &mean.log_pi,
                                &mean.q1_data,    &mean.target_q};
            {
              py::gil_scoped_release free;
              for (std::int64_t k = 0; k < n; ++k) {
                CqlStats s = c.trainer->step();
                const double v[] = {s.alpha_loss, s.policy_loss, s.qf1_loss, s.qf2_loss,
                                    s.cql1,       s.cql2,        s.alpha,    s.log_pi,
                                    s.q1_data,    s.target_q};
                for (int i = 0; i < 10; ++i) *fields[i] += v[i];
              }
              for (double* f : fields) *f /= static_cast<double>(std::max<std::int64_t>(1, n));
            }
            return stats_dict(mean);
          },
          py::arg("n"),
          "n updates; returns the mean of each statistic over them (what progress.csv records "
          "between two evaluations).")
      .def(
          "evaluate",
          [](PyCql& c, AnyEnv& env, std::optional<Index> episodes,
             std::optional<std::int64_t> index) {
            const CqlConfig& cfg = c.trainer->config();
            const std::int64_t e = index.value_or((c.trainer->updates() - 1) / cfg.eval_every);
            py::gil_scoped_release free;
            return c.trainer->evaluate(env, episodes.value_or(cfg.eval_episodes), e);
          },
          py::arg("env"), py::arg("episodes") = py::none(), py::arg("eval_index") = py::none(),
          "Mean return of deterministic episodes; eval_index picks the reset seeds (default "
          "(updates - 1) // eval_every, as the program's evaluation after that update).")
      .def(
          "act",
          [](PyCql& c, const Floats& obs) {
            const Mat<float> o = matrix_of(obs, "CqlTrainer::act", "obs");
            Mat<float> a;
            c.trainer->learner().act(o, a);
            return own(std::move(a));
          },
          py::arg("obs"),
          "Deterministic actions tanh(mean) in [-1, 1] for (N, obs_dim) observations.")
      .def(
          "hard_update_targets", [](PyCql& c) { c.trainer->learner().hard_update_targets(); },
          "Copies both critics into their targets.")
      .def_property_readonly(
          "updates", [](const PyCql& c) { return c.trainer->updates(); }, "Updates done.")
      .def_property_readonly(
          "config", [](const PyCql& c) { return c.trainer->config(); }, "A copy of the config.")
      .def_property_readonly(
          "q_max", [](const PyCql& c) { return c.trainer->q_max(); },
          "The Safe-Q clamp of the target (inf: none).")
      .def_property_readonly(
          "transitions", [](const PyCql& c) { return c.data.size(); }, "Transitions trained on.")
#ifdef SYNTHRL_HAVE_HDF5
      .def(
          "save",
          [](PyCql& c, const std::string& path) {
            save_cql_checkpoint(*c.trainer, path, c.trainer->config().to_json().dump());
          },
          py::arg("path"),
          "Writes every network, optimiser, the training RNG and the update counter.")
      .def(
          "load", [](PyCql& c, const std::string& path) { load_cql_checkpoint(*c.trainer, path); },
          py::arg("path"),
          "Restores what save() (or `synthrl train cql`) wrote: a bit-identical resume.")
      .def(
          "load_pretrained_critics",
          [](PyCql& c, const std::string& path, bool keep_optimizer) {
            load_pretrained_critics(c.trainer->learner(), path, keep_optimizer);
          },
          py::arg("path"), py::arg("keep_optimizer") = false,
          "Both critics from a forward-dynamics checkpoint (CqlPretrainer.save or `synthrl "
          "pretrain cql`), targets hard-copied, as `train cql --init`.")
#endif
      ;
}

/// Forward-dynamics pre-training of fresh CQL critics, as `synthrl pretrain cql`.
struct PyCqlPretrainer {
  Ids s, a, s2;  // the ids, held (the pre-trainer borrows them)
  IndexTables tables;
  CqlConfig cfg;
  Rng init_rng;
  CqlLearner<float> agent;
  ForwardDynamicsPretrainer<float> pre;

  PyCqlPretrainer(Ids s_, Ids a_, Ids s2_, Index S, Index A, const CqlConfig& c,
                  ForwardDynamicsConfig pc)
      : s(std::move(s_)),
        a(std::move(a_)),
        s2(std::move(s2_)),
        tables(S, A, c.obs_dim, c.act_dim, 0),
        cfg(c),
        init_rng(c.seed, streams::kCqlInit),  // the stream `train cql` initialises its critics from
        agent(cfg, init_rng),
        pre(agent.critic(0), agent.critic(1), agent.q_optimizer(),
            IndexedTransitions{span_of(s), span_of(a), span_of(s2), &tables.states(),
                               &tables.actions()},
            pc) {}
};

std::unique_ptr<PyCqlPretrainer> make_cql_pretrainer(Ids s, Ids a, Ids s2,
                                                     std::optional<CqlConfig> config,
                                                     const AnyEnv* env, std::optional<Index> states,
                                                     std::optional<Index> actions, Index batch,
                                                     const py::kwargs& kw) {
  CqlConfig cfg = with_fields(config.value_or(CqlConfig{}), kw);
  if (env && cfg.obs_dim == 0) cfg.obs_dim = env->obs_dim();
  if (env && cfg.act_dim == 0) cfg.act_dim = env->act_dim();
  cfg.validate("CqlPretrainer");
  std::int32_t max_s = 0, max_a = 0;
  for (py::ssize_t i = 0; i < s.size() && i < s2.size(); ++i)
    max_s = std::max({max_s, s.data()[i], s2.data()[i]});
  for (py::ssize_t i = 0; i < a.size(); ++i) max_a = std::max(max_a, a.data()[i]);
  ForwardDynamicsConfig pc;
  pc.batch = batch;
  pc.updates = 0;
  pc.seed = cfg.seed;
  pc.threads = cfg.threads;
  return std::make_unique<PyCqlPretrainer>(std::move(s), std::move(a), std::move(s2),
                                           states.value_or(max_s + 1), actions.value_or(max_a + 1),
                                           cfg, pc);
}

void bind_cql_pretrainer(py::module_& m) {
  py::class_<PyCqlPretrainer>(
      m, "CqlPretrainer",
      "Forward-dynamics pre-training of both CQL critics on synthetic "
      "transitions (algo/pretrain/forward_dynamics.hpp), as `synthrl pretrain cql`.")
      .def(py::init(&make_cql_pretrainer), py::arg("states"), py::arg("actions"),
           py::arg("next_states"), py::arg("config") = py::none(), py::arg("env") = py::none(),
           py::arg("num_states") = py::none(), py::arg("num_actions") = py::none(),
           py::arg("batch") = 256,
           "CqlPretrainer(states, actions, next_states, config=None, env=None, num_states=max id + "
           "1, "
           "num_actions=max id + 1, batch=256, **fields): vectors of the env's (or config's) "
           "dimensions from IndexTables(seed 0); critics from the seed's stream 1.")
      .def(
          "step",
          [](PyCqlPretrainer& p) {
            py::gil_scoped_release free;
            return p.pre.step();
          },
          "One update; returns the loss (sum over both critics).")
      .def(
          "steps",
          [](PyCqlPretrainer& p, std::int64_t n) {
            py::gil_scoped_release free;
            double acc = 0;
            for (std::int64_t k = 0; k < n; ++k) acc += p.pre.step();
            return acc / static_cast<double>(std::max<std::int64_t>(1, n));
          },
          py::arg("n"), "n updates; returns the mean loss (a progress.csv row of `pretrain cql`).")
      .def_property_readonly(
          "updates", [](const PyCqlPretrainer& p) { return p.pre.updates(); }, "Updates done.")
      .def_property_readonly(
          "state_table",
          [](py::object self) {
            const auto& t = self.cast<const PyCqlPretrainer&>().tables.states();
            return view(t.data(), {t.rows(), t.cols()}, self);
          },
          "(S, obs_dim) float32 state vectors, a read-only view.")
      .def(
          "finish", [](PyCqlPretrainer& p) { reset_q_head_steps(p.agent.q_optimizer()); },
          "After the last update, as `synthrl pretrain cql`: resets the Q heads' optimiser steps.")
#ifdef SYNTHRL_HAVE_HDF5
      .def(
          "save",
          [](PyCqlPretrainer& p, const std::string& path) {
            CheckpointWriter w(path);
            w.add_module(ckpt::kCritic1, p.agent.critic(0));
            w.add_module(ckpt::kCritic2, p.agent.critic(1));
            w.add_optimizer(ckpt::kCriticOptimizer, p.agent.q_optimizer());
            w.add_rng(ckpt::kRng, p.pre.rng());
            w.set_counter(ckpt::kUpdate, p.pre.updates());
            w.set_attr(ckpt::kConfig, p.cfg.to_json().dump());
            w.set_attr(ckpt::kKind, ckpt::kKindCqlPretrain);
            w.commit();
          },
          py::arg("path"),
          "Writes the checkpoint `pretrain cql` writes (CqlTrainer.load_pretrained_critics reads "
          "it).")
      .def(
          "load",
          [](PyCqlPretrainer& p, const std::string& path) {
            CheckpointReader r(path);
            r.load_module(ckpt::kCritic1, p.agent.critic(0));
            r.load_module(ckpt::kCritic2, p.agent.critic(1));
            r.load_optimizer(ckpt::kCriticOptimizer, p.agent.q_optimizer());
            r.load_rng(ckpt::kRng, p.pre.rng());
            p.pre.set_updates(r.counter(ckpt::kUpdate));
          },
          py::arg("path"), "Restores what save() wrote (resume).")
#endif
      ;
}

#ifdef SYNTHRL_HAVE_HDF5
/// One DT model with its optimiser and trainer (the trainer borrows both).
struct DtCore {
  virtual ~DtCore() = default;
  virtual float step(const DtTrajectories<float>& data) = 0;
  virtual DtEvalResult evaluate(AnyEnv& env, const DtTrajectories<float>& data, Index context,
                                double target, double scale, Index episodes,
                                std::uint64_t seed) = 0;
  virtual void save(const std::string& path, const std::string& config,
                    const std::vector<std::pair<std::string, std::string>>& attrs) = 0;
  virtual void load(const std::string& path) = 0;
  virtual std::int64_t updates() const = 0;
  virtual double last_grad_norm() const = 0;
};

template <class Model>
struct DtCoreOf final : DtCore {
  Model model;
  AdamW<float> opt;
  DtTrainer<Model> trainer;
  DtCoreOf(Model m, const DtTrainConfig& tc)
      : model(std::move(m)), opt(make_dt_optimizer(model, tc)), trainer(model, opt, tc) {}
  float step(const DtTrajectories<float>& data) override { return trainer.step(data); }
  DtEvalResult evaluate(AnyEnv& env, const DtTrajectories<float>& data, Index context,
                        double target, double scale, Index episodes, std::uint64_t seed) override {
    return evaluate_dt(model, env, data.state_mean(), data.state_std(), context, target, scale,
                       episodes, seed, env.action_high());
  }
  void save(const std::string& path, const std::string& config,
            const std::vector<std::pair<std::string, std::string>>& attrs) override {
    CheckpointWriter w(path);
    w.add_module(ckpt::kModel, model);
    w.add_optimizer(ckpt::kOptimizer, opt);
    w.add_rng(ckpt::kDropoutRng, trainer.dropout_rng());
    w.set_counter(ckpt::kUpdate, trainer.updates());
    w.set_attr(ckpt::kConfig, config);
    for (const auto& [k, v] : attrs) w.set_attr(k, v);
    w.commit();
  }
  void load(const std::string& path) override {
    CheckpointReader r(path);
    r.load_module(ckpt::kModel, model);
    r.load_optimizer(ckpt::kOptimizer, opt);
    r.load_rng(ckpt::kDropoutRng, trainer.dropout_rng());
  }
  std::int64_t updates() const override { return trainer.updates(); }
  double last_grad_norm() const override { return trainer.last_grad_norm(); }
};

/// A DT fine-tuning run without its run directory (run/dt.hpp composes the same).
struct PyDt {
  DtTrajectories<float> data;
  std::unique_ptr<DtCore> core;
  DtTrainConfig tc;
  double target = 0, rtg_scale = 0, fraction = 1;
  std::string env_name, mode_name, variant;
};

std::unique_ptr<PyDt> make_dt(const Dataset& full, const AnyEnv& env,
                              std::optional<DtTrainConfig> config, std::optional<std::string> init,
                              Index embed, Index layers, Index heads, double dropout,
                              std::optional<double> target, std::optional<double> rtg_scale,
                              std::optional<double> eps, double fraction,
                              const std::string& mode_name, const py::kwargs& kw) {
  constexpr const char* kWhere = "DtTrainer";
  auto out = std::make_unique<PyDt>();
  DtTrainConfig tc = with_fields(config.value_or(DtTrainConfig{}), kw);
  const DtEnvDefaults def = dt_env_defaults(env.info().name);
  out->target = target.value_or(def.target);
  out->rtg_scale = rtg_scale.value_or(def.rtg_scale);
  check_positive(kWhere, "rtg_scale", out->rtg_scale);
  require(fraction > 0.0 && fraction <= 1.0, kWhere, "data_fraction", fraction, "in (0, 1]");
  const FractionMode mode = parse_fraction_mode(mode_name);
  std::optional<Dataset> part;
  if (fraction < 1.0) part = full.fraction(fraction, mode, tc.seed);
  const Dataset& ds = part ? *part : full;
  require(ds.obs_dim() == env.obs_dim(), kWhere, "dataset obs_dim", ds.obs_dim(), env.obs_dim());
  require(ds.act_dim() == env.act_dim(), kWhere, "dataset act_dim", ds.act_dim(), env.act_dim());
  const Vec<double> act_scale = env.action_high();
  for (Index j = 0; j < act_scale.size(); ++j)
    require(act_scale(j) > 0 && std::abs(env.action_low()(j) + act_scale(j)) < 1e-12, kWhere,
            "action bounds", env.action_low()(j), "symmetric around 0");
  out->data = detail::dt_data_from(ds, out->rtg_scale, act_scale);
  Rng init_rng(tc.seed, streams::kDtInit);
  if (init && !init->empty()) {
    CheckpointReader r(*init);
    const GptLmConfig lc = read_lm_config(r);
    GptLm<float> lm(lc, init_rng);
    r.load_module(ckpt::kModel, lm);
    DtModelConfig mc = dt_config_from_lm(lc, env.obs_dim(), env.act_dim());
    mc.gpt.resid_pdrop = dropout;
    require(out->data.max_length() <= mc.max_timestep && env.max_steps() <= mc.max_timestep, kWhere,
            "longest trajectory / horizon", std::max(out->data.max_length(), env.max_steps()),
            "<= the pre-trained positions " + std::to_string(mc.max_timestep));
    PretrainedDt<float> model(mc, init_rng);
    transfer_lm_to_dt(lm, model);
    tc.eps = eps.value_or(1e-6);
    tc.double_update_timestep = true;
    out->variant = "dt+pretrained";
    out->core = std::make_unique<DtCoreOf<PretrainedDt<float>>>(std::move(model), tc);
  } else {
    DtModelConfig mc;
    mc.state_dim = env.obs_dim();
    mc.act_dim = env.act_dim();
    mc.max_timestep = std::max<Index>({1000, env.max_steps(), out->data.max_length()});
    mc.gpt.n_embd = embed;
    mc.gpt.n_layer = layers;
    mc.gpt.n_head = heads;
    mc.gpt.resid_pdrop = dropout;
    BaselineDt<float> model(mc, init_rng);
    tc.eps = eps.value_or(1e-8);
    tc.double_update_timestep = false;
    out->variant = "dt";
    out->core = std::make_unique<DtCoreOf<BaselineDt<float>>>(std::move(model), tc);
  }
  out->tc = tc;
  out->fraction = fraction;
  out->mode_name = fraction_mode_name(mode);
  out->env_name = env.info().name;
  return out;
}

void bind_dt(py::module_& m) {
  py::class_<DtTrainConfig> c(m, "DtTrainConfig",
                              "Numbers of DT fine-tuning (algo/dt/trainer.hpp).");
  c.def_readwrite("batch", &DtTrainConfig::batch, "windows per update")
      .def_readwrite("context", &DtTrainConfig::context, "K")
      .def_readwrite("lr", &DtTrainConfig::lr, "learning rate")
      .def_readwrite("weight_decay", &DtTrainConfig::weight_decay, "AdamW weight decay")
      .def_readwrite("eps", &DtTrainConfig::eps, "AdamW eps (DtTrainer sets it per model kind)")
      .def_readwrite("warmup", &DtTrainConfig::warmup, "linear warm-up updates")
      .def_readwrite("clip_norm", &DtTrainConfig::clip_norm, "global gradient-norm clip")
      .def_readwrite("double_update_timestep", &DtTrainConfig::double_update_timestep,
                     "set by DtTrainer per model kind")
      .def_readwrite("seed", &DtTrainConfig::seed, "seed")
      .def_readwrite("threads", &DtTrainConfig::threads, "1 or 2 lanes");
  add_config_methods(c);

  py::class_<PyDt>(m, "DtTrainer",
                   "Decision Transformer fine-tuning (run/dt.hpp without the run "
                   "directory), as `synthrl train dt`: the baseline DT, or with init= the "
                   "transferred pre-trained GPT.")
      .def(py::init(&make_dt), py::arg("dataset"), py::arg("env"), py::arg("config") = py::none(),
           py::arg("init") = py::none(), py::arg("embed") = 128, py::arg("layers") = 3,
           py::arg("heads") = 1, py::arg("dropout") = 0.2, py::arg("target") = py::none(),
           py::arg("rtg_scale") = py::none(), py::arg("eps") = py::none(),
           py::arg("data_fraction") = 1.0, py::arg("fraction_mode") = "first",
           "DtTrainer(dataset, env, config=None, init=None, embed=128, layers=3, heads=1, "
           "dropout=0.2, "
           "target=None, rtg_scale=None, eps=None, data_fraction=1.0, fraction_mode='first', "
           "**fields): "
           "init is a GPT checkpoint (GptPretrainer.save or `synthrl pretrain gpt`); target and "
           "rtg_scale default per environment; fields override DtTrainConfig().")
      .def(
          "step",
          [](PyDt& d) {
            py::gil_scoped_release free;
            return d.core->step(d.data);
          },
          "One update on a freshly sampled batch; returns its loss.")
      .def(
          "steps",
          [](PyDt& d, std::int64_t n) {
            py::gil_scoped_release free;
            double acc = 0;
            for (std::int64_t k = 0; k < n; ++k) acc += static_cast<double>(d.core->step(d.data));
            return acc / static_cast<double>(std::max<std::int64_t>(1, n));
          },
          py::arg("n"), "n updates; returns the mean loss (a progress.csv row of `train dt`).")
      .def(
          "evaluate",
          [](PyDt& d, AnyEnv& env, Index episodes, std::optional<std::uint64_t> seed,
             std::optional<double> target) {
            const std::uint64_t s = seed.value_or(d.tc.seed * 1000003ULL +
                                                  static_cast<std::uint64_t>(d.core->updates()));
            DtEvalResult r;
            {
              py::gil_scoped_release free;
              r = d.core->evaluate(env, d.data, d.tc.context, target.value_or(d.target),
                                   d.rtg_scale, episodes, s);
            }
            py::dict out;
            out["mean_return"] = r.mean_return;
            out["normalized_score"] = normalized_score(r.mean_return, env.info().name);
            out["returns"] = own(std::move(r.returns));
            out["lengths"] = own(std::vector<std::int64_t>(r.lengths.begin(), r.lengths.end()));
            return out;
          },
          py::arg("env"), py::arg("episodes") = 10, py::arg("seed") = py::none(),
          py::arg("target") = py::none(),
          "Return-conditioned episodes (algo/dt/evaluate.hpp); seed defaults to the program's "
          "seed * 1000003 + updates: dict of mean_return, normalized_score, returns, lengths.")
      .def(
          "save",
          [](PyDt& d, const std::string& path) {
            d.core->save(
                path, "{\"algorithm\": \"dt\", \"variant\": \"" + d.variant + "\"}",
                {{"data_fraction", shortest_decimal(d.fraction)}, {"fraction_mode", d.mode_name}});
          },
          py::arg("path"),
          "Writes model, optimiser, dropout RNG and update counter (the `train dt` layout).")
      .def(
          "load", [](PyDt& d, const std::string& path) { d.core->load(path); }, py::arg("path"),
          "Restores what save() (or `synthrl train dt`) wrote: a bit-identical resume.")
      .def_property_readonly(
          "updates", [](const PyDt& d) { return d.core->updates(); }, "Updates done.")
      .def_property_readonly(
          "last_grad_norm", [](const PyDt& d) { return d.core->last_grad_norm(); },
          "Gradient norm of the last update before clipping.")
      .def_property_readonly(
          "config", [](const PyDt& d) { return d.tc; }, "The train config in use.")
      .def_property_readonly(
          "target", [](const PyDt& d) { return d.target; }, "Return conditioned on.")
      .def_property_readonly(
          "rtg_scale", [](const PyDt& d) { return d.rtg_scale; }, "Return-to-go scale.")
      .def_property_readonly(
          "variant", [](const PyDt& d) { return d.variant; }, "'dt' or 'dt+pretrained'.")
      .def_property_readonly(
          "transitions", [](const PyDt& d) { return d.data.size(); }, "Steps trained on.")
      .def_property_readonly(
          "trajectories", [](const PyDt& d) { return d.data.num_trajectories(); },
          "Trajectories trained on.");
}

/// Next-token pre-training of a GPT LM (algo/pretrain/next_token.hpp), as `synthrl pretrain gpt`.
struct PyGpt {
  GptLmConfig lmc;
  NextTokenConfig oc;
  Rng init_rng;
  GptLm<float> lm;
  AdamW<float> opt;
  NextTokenTrainer<float> trainer;
  PyGpt(const GptLmConfig& l, const NextTokenConfig& o, const LrSchedule& schedule)
      : lmc(l),
        oc(o),
        init_rng(o.seed, streams::kGptInit),
        lm(lmc, init_rng),
        opt(make_pretrain_optimizer(lm, oc)),
        trainer(lm, opt, oc, schedule) {}
};

TokenMat tokens_of(const Ids& a, const char* what) {
  if (a.ndim() != 2)
    throw InvalidArgument(std::string("GptPretrainer: ") + what + " rank (got " +
                          std::to_string(a.ndim()) + ", expected 2)");
  return Eigen::Map<const TokenMat>(a.data(), a.shape(0), a.shape(1));
}

void bind_gpt(py::module_& m) {
  py::class_<PyGpt>(m, "GptPretrainer",
                    "Next-token pre-training of a GPT-2 LM on synthetic tokens, as `synthrl "
                    "pretrain gpt` (feed it MarkovChain.next(batch) for `--stream mc`).")
      .def(py::init([](Index vocab, Index context, Index embed, Index layers, Index heads,
                       Index inner, const std::string& activation, double dropout, double lr,
                       double weight_decay, double eps, std::uint64_t seed, int threads,
                       std::int64_t updates, const std::string& schedule, std::int64_t warmup,
                       std::int64_t decay_to) {
             GptLmConfig l;
             l.vocab = vocab;
             l.positions = context;
             l.gpt.n_embd = embed;
             l.gpt.n_layer = layers;
             l.gpt.n_head = heads;
             l.gpt.n_inner = inner;
             if (activation != "relu" && activation != "gelu")
               throw InvalidArgument("GptPretrainer: activation (got '" + activation +
                                     "', expected relu or gelu)");
             l.gpt.activation = activation == "gelu" ? Activation::kGelu : Activation::kRelu;
             l.gpt.attn_pdrop = l.gpt.resid_pdrop = l.embd_pdrop = dropout;
             l.validate("GptPretrainer");
             NextTokenConfig o;
             o.lr = lr;
             o.weight_decay = weight_decay;
             o.eps = eps;
             o.seed = seed;
             o.threads = threads;
             o.validate("GptPretrainer");
             if (schedule != "paper" && schedule != "linear")
               throw InvalidArgument("GptPretrainer: schedule (got '" + schedule +
                                     "', expected paper or linear)");
             const LrSchedule s = schedule == "paper"
                                      ? paper_schedule(updates)
                                      : LrSchedule::linear_warmup_decay(warmup, decay_to);
             return std::make_unique<PyGpt>(l, o, s);
           }),
           py::arg("vocab"), py::arg("context"), py::arg("embed") = 128, py::arg("layers") = 3,
           py::arg("heads") = 1, py::arg("inner") = 0, py::arg("activation") = "relu",
           py::arg("dropout") = 0.1, py::arg("lr") = 3e-4, py::arg("weight_decay") = 0.01,
           py::arg("eps") = 1e-6, py::arg("seed") = 0, py::arg("threads") = 1,
           py::arg("updates") = 20000, py::arg("schedule") = "paper", py::arg("warmup") = 10000,
           py::arg("decay_to") = 80000,
           "The LM (vocab V, context = positions) from the seed's stream 11 and its AdamW; the "
           "'paper' schedule is scaled to `updates`.")
      .def(
          "step",
          [](PyGpt& g, const Ids& tokens, std::optional<Ids> targets) {
            const TokenMat x = tokens_of(tokens, "tokens");
            std::optional<TokenMat> y;
            if (targets) y = tokens_of(*targets, "targets");
            py::gil_scoped_release free;
            return g.trainer.step(x, y ? &*y : nullptr);
          },
          py::arg("tokens"), py::arg("targets") = py::none(),
          "One update on (B, L) int32 tokens (next-token loss, or the given targets); returns the "
          "loss.")
      .def(
          "loss",
          [](PyGpt& g, const Ids& tokens, std::optional<Ids> targets) {
            const TokenMat x = tokens_of(tokens, "tokens");
            std::optional<TokenMat> y;
            if (targets) y = tokens_of(*targets, "targets");
            py::gil_scoped_release free;
            g.lm.eval();
            return g.lm.loss(x, y ? &*y : nullptr, false);
          },
          py::arg("tokens"), py::arg("targets") = py::none(),
          "The loss without an update (dropout off).")
      .def_property_readonly(
          "updates", [](const PyGpt& g) { return g.trainer.updates(); }, "Updates done.")
      .def_property_readonly(
          "lr", [](const PyGpt& g) { return g.trainer.current_lr(); },
          "Learning rate of the last update.")
      .def(
          "save",
          [](PyGpt& g, const std::string& path) {
            CheckpointWriter w(path);
            w.add_module(ckpt::kModel, g.lm);
            w.add_optimizer(ckpt::kOptimizer, g.opt);
            w.add_rng(ckpt::kDropoutRng, g.trainer.dropout_rng());
            w.set_counter(ckpt::kUpdate, g.trainer.updates());
            write_lm_config(w, g.lmc);
            w.set_attr(ckpt::kConfig, "{\"algorithm\": \"gpt\"}");
            w.commit();
          },
          py::arg("path"),
          "Writes the `pretrain gpt` checkpoint layout (DtTrainer(init=path) reads it).")
      .def(
          "load",
          [](PyGpt& g, const std::string& path) {
            CheckpointReader r(path);
            const GptLmConfig stored = read_lm_config(r);
            if (stored.vocab != g.lmc.vocab || stored.positions != g.lmc.positions)
              fail<InvalidArgument>("GptPretrainer::load", "checkpoint vocab/positions",
                                    shape_str(stored.vocab, stored.positions),
                                    shape_str(g.lmc.vocab, g.lmc.positions));
            r.load_module(ckpt::kModel, g.lm);
            r.load_optimizer(ckpt::kOptimizer, g.opt);
            r.load_rng(ckpt::kDropoutRng, g.trainer.dropout_rng());
          },
          py::arg("path"), "Restores what save() (or `synthrl pretrain gpt`) wrote.");
}
#endif

}  // namespace

void bind_train(py::module_& m) {
  bind_cql_config(m);
  bind_cql(m);
  bind_cql_pretrainer(m);
#ifdef SYNTHRL_HAVE_HDF5
  bind_dt(m);
  bind_gpt(m);
#endif
}

}  // namespace synthrl::python
