#pragma once
/// @file algo/cql/trainer.hpp
/// Offline CQL training on a fixed transition set (docs/reference.md section 6): minibatches of B
/// transitions drawn uniformly with replacement, all noise from one seeded stream, evaluation
/// with the deterministic action tanh(mean).
///
///   data:   d4rl.qlearning_dataset transitions (data/dataset.hpp), rewards r * scale + bias,
///           actions mapped affinely from the env's [low, high] to [-1, 1] (identity for the
///           D4RL locomotion tasks) and clipped to +-action_clip.
///   Safe Q: q_max = max(max_i r_i, 0) / (1 - discount) over the (scaled, shifted) rewards, an
///           upper bound on Q for any reward sign (safe_q_bound, policies.hpp; 100 max(r) on
///           data with a positive max reward and discount 0.99); set for target rules with a
///           bound when cfg.safe_q is on (a rule without one, e.g. PlainTarget, ignores it).
///   update: indices i_1..i_B = Rng.below(M) each, then CqlNoise::draw (learner.hpp) from the
///           same stream, then CqlLearner::update.
///   eval:   episode k of evaluation e is reset with episode_seed(seed ^ kEvalTag, e * K + k);
///           env action = low + (tanh(mu) + 1) (high - low) / 2.
/// Streams (core/streams.hpp): network init kCqlInit; minibatches and noise kCqlTrain. The training
/// stream's state and the update counter are all a checkpoint needs for a bit-identical resume.

#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "synthrl/algo/cql/config.hpp"
#include "synthrl/algo/cql/learner.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/env/env.hpp"

namespace synthrl {

/// The offline transitions in contiguous float storage (one copy, M rows).
template <std::floating_point T>
struct CqlData {
  Mat<T> obs, next_obs;  // (M, S)
  Mat<T> act;            // (M, A), in [-clip, clip]
  Vec<T> rew, done;      // (M)
  Index size() const { return obs.rows(); }
  Index obs_dim() const { return obs.cols(); }
  Index act_dim() const { return act.cols(); }
  /// The transitions `ids` (each in [0, size())), in that order, as a new set.
  CqlData rows(const std::vector<Index>& ids) const {
    CqlData out;
    const auto m = static_cast<Index>(ids.size());
    out.obs.resize(m, obs_dim());
    out.next_obs.resize(m, obs_dim());
    out.act.resize(m, act_dim());
    out.rew.resize(m);
    out.done.resize(m);
    for (Index k = 0; k < m; ++k) {
      const Index i = ids[static_cast<std::size_t>(k)];
      if (i < 0 || i >= size())
        fail<OutOfRange>("CqlData::rows", "transition id", i, "< " + std::to_string(size()));
      out.obs.row(k) = obs.row(i);
      out.next_obs.row(k) = next_obs.row(i);
      out.act.row(k) = act.row(i);
      out.rew(k) = rew(i);
      out.done(k) = done(i);
    }
    return out;
  }
  double max_reward() const { return static_cast<double>(rew.maxCoeff()); }
};

/// Builds CqlData from a Dataset with d4rl.qlearning_dataset semantics. `low`/`high` are the
/// env's action bounds (act_dim each); dataset actions are mapped to [-1, 1] and clipped.
template <std::floating_point T>
CqlData<T> make_cql_data(const Dataset& d, const Vec<double>& low, const Vec<double>& high,
                         const CqlConfig& cfg) {
  const char* where = "make_cql_data";
  require(d.obs_dim() == cfg.obs_dim, where, "dataset obs_dim", d.obs_dim(),
          std::to_string(cfg.obs_dim) + " (the environment's)");
  require(d.act_dim() == cfg.act_dim, where, "dataset act_dim", d.act_dim(),
          std::to_string(cfg.act_dim) + " (the environment's)");
  require(low.size() == cfg.act_dim && high.size() == cfg.act_dim, where, "action bound size",
          low.size(), cfg.act_dim);
  const Transitions tr = d.qlearning_transitions();
  const Index M = tr.size();
  require(M >= 1, where, "transitions", M, ">= 1");
  CqlData<T> out;
  out.obs.resize(M, cfg.obs_dim);
  out.next_obs.resize(M, cfg.obs_dim);
  out.act.resize(M, cfg.act_dim);
  out.rew.resize(M);
  out.done.resize(M);
  const double c = cfg.action_clip;
  for (Index k = 0; k < M; ++k) {
    out.obs.row(k) = tr.observation(k).template cast<T>();
    out.next_obs.row(k) = tr.next_observation(k).template cast<T>();
    for (Index j = 0; j < cfg.act_dim; ++j) {
      const double a = static_cast<double>(tr.action(k)(j));
      double u = 2.0 * (a - low(j)) / (high(j) - low(j)) - 1.0;
      u = u < -c ? -c : (u > c ? c : u);
      out.act(k, j) = static_cast<T>(u);
    }
    out.rew(k) =
        static_cast<T>(static_cast<double>(tr.reward(k)) * cfg.reward_scale + cfg.reward_bias);
    out.done(k) = tr.done(k) ? T(1) : T(0);
  }
  return out;
}

/// CQL on a CqlData set: the update loop and the evaluation (see the file comment).
/// @tparam T float or double; Reg, Target as in CqlLearner.
template <std::floating_point T, ConservativeRegulariser<T> Reg = CqlH,
          TargetRule<T> Target = SafeQTarget>
class CqlTrainer {
 public:
  static constexpr std::uint64_t kEvalTag = 0x6576616c;  // "eval"

  /// A temporary would be gone before the first step: keep the data in a variable.
  CqlTrainer(const CqlConfig& cfg, CqlData<T>&& data) = delete;
  CqlTrainer(const CqlConfig& cfg, CqlData<T>&& data, Reg regulariser,
             Target target_rule = {}) = delete;
  /// Borrows `data` (it must outlive the trainer). Validates dims and sizes buffers.
  CqlTrainer(const CqlConfig& cfg, const CqlData<T>& data)
      : CqlTrainer(cfg, data, regulariser_from<Reg>(cfg)) {}
  /// The same with the user's regulariser and target rule (a rule with a bound gets Safe Q's
  /// q_max when cfg.safe_q is on, as above).
  CqlTrainer(const CqlConfig& cfg, const CqlData<T>& data, Reg regulariser, Target target_rule = {})
      : cfg_(checked(cfg, data)),
        init_rng_(cfg.seed, streams::kCqlInit),
        learner_(cfg_, init_rng_, std::move(regulariser), std::move(target_rule)),
        rng_(cfg.seed, streams::kCqlTrain),
        data_(data) {
    if constexpr (BoundedTargetRule<Target>) {
      if (cfg_.safe_q) learner_.set_q_max(safe_q_bound(data.max_reward(), cfg_.discount));
    }
    batch_.resize(cfg_.batch, cfg_.obs_dim, cfg_.act_dim);
    noise_.resize(cfg_.batch, cfg_.act_dim, cfg_.cql_n_actions);
  }

  /// One update: minibatch, noise, CqlLearner::update. Throws NumericalError on a non-finite
  /// loss, leaving the parameters as they were.
  CqlStats step() {
    const Index B = cfg_.batch;
    const std::uint64_t M = static_cast<std::uint64_t>(data_.size());
    for (Index i = 0; i < B; ++i) {
      const Index k = static_cast<Index>(rng_.below(M));
      batch_.obs.row(i) = data_.obs.row(k);
      batch_.next_obs.row(i) = data_.next_obs.row(k);
      batch_.act.row(i) = data_.act.row(k);
      batch_.rew(i) = data_.rew(k);
      batch_.done(i) = data_.done(k);
    }
    noise_.draw(rng_);
    CqlStats st;
    try {
      st = learner_.update(batch_, noise_);
    } catch (const NumericalError& e) {
      fail<NumericalError>("CqlTrainer::step",
                           "update " + std::to_string(updates_ + 1) + ": " + e.what());
    }
    ++updates_;
    return st;
  }

  /// Mean undiscounted return of `episodes` deterministic episodes; `eval_index` picks the
  /// reset seeds (see the file comment).
  template <Environment E>
  double evaluate(E& env, Index episodes, std::int64_t eval_index) {
    require(env.obs_dim() == cfg_.obs_dim, "CqlTrainer::evaluate", "env obs_dim", env.obs_dim(),
            cfg_.obs_dim);
    require(env.act_dim() == cfg_.act_dim, "CqlTrainer::evaluate", "env act_dim", env.act_dim(),
            cfg_.act_dim);
    require(episodes >= 1, "CqlTrainer::evaluate", "episodes", episodes, ">= 1");
    const Vec<double> low = env.action_low(), high = env.action_high();
    Mat<T> obs(1, cfg_.obs_dim), act(1, cfg_.act_dim);
    Vec<double> a(cfg_.act_dim);
    double total = 0;
    for (Index k = 0; k < episodes; ++k) {
      const std::uint64_t seed =
          episode_seed(cfg_.seed ^ kEvalTag, static_cast<std::uint64_t>(eval_index) *
                                                     static_cast<std::uint64_t>(episodes) +
                                                 static_cast<std::uint64_t>(k));
      Vec<double> o = env.reset(seed);
      double ret = 0;
      for (;;) {
        obs.row(0) = o.transpose().template cast<T>();
        learner_.act(obs, act);
        for (Index j = 0; j < cfg_.act_dim; ++j)
          a(j) = low(j) + (static_cast<double>(act(0, j)) + 1.0) * 0.5 * (high(j) - low(j));
        StepResult r = env.step(as_span(a));
        ret += r.reward;
        if (r.done()) break;
        o = std::move(r.obs);
      }
      total += ret;
    }
    return total / static_cast<double>(episodes);
  }

  CqlLearner<T, Reg, Target>& learner() { return learner_; }
  const CqlConfig& config() const { return cfg_; }
  Rng& rng() { return rng_; }
  std::int64_t updates() const { return updates_; }
  void set_updates(std::int64_t u) { updates_ = u; }
  /// The clamp of the bootstrapped target (+inf: none, also for rules without a bound).
  double q_max() const {
    if constexpr (BoundedTargetRule<Target>)
      return learner_.target_rule().q_max;
    else
      return std::numeric_limits<double>::infinity();
  }

 private:
  static CqlConfig checked(const CqlConfig& cfg, const CqlData<T>& data) {
    cfg.validate("CqlTrainer::CqlTrainer");
    require(data.size() >= 1, "CqlTrainer::CqlTrainer", "transitions", data.size(), ">= 1");
    require(data.obs_dim() == cfg.obs_dim, "CqlTrainer::CqlTrainer", "data obs_dim", data.obs_dim(),
            cfg.obs_dim);
    require(data.act_dim() == cfg.act_dim, "CqlTrainer::CqlTrainer", "data act_dim", data.act_dim(),
            cfg.act_dim);
    return cfg;
  }

  CqlConfig cfg_;
  Rng init_rng_;
  CqlLearner<T, Reg, Target> learner_;
  Rng rng_;
  const CqlData<T>& data_;
  CqlBatch<T> batch_;
  CqlNoise<T> noise_;
  std::int64_t updates_ = 0;
};

}  // namespace synthrl
