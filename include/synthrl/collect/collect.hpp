#pragma once
/// @file collect/collect.hpp
/// D4RL-like datasets collected with our own behaviour policies ("D4RL-like, self-collected").
///
/// D4RL's recipes, with ARS linear policies instead of SAC (algo/ars):
///   random         uniform actions in the action box
///   expert         ARS trained until its evaluation return reaches `expert_target` (or the budget
///                  ends: then the best evaluated policy); N transitions of that policy
///   medium         the first ARS policy whose evaluation reaches medium_fraction × expert_target
///                  (D4RL: SAC stopped at about 1/3 of expert); N transitions of it
///   medium-replay  every training rollout of that ARS run up to the medium policy (D4RL: the
///                  replay buffer of the medium run); when they hold more than N transitions,
///                  every 2^k-th rollout for the smallest k that fits (ARS needs far more steps
///                  than SAC, so the buffer spans the whole run instead of its first N rows)
///   medium-expert  complete medium episodes up to N/2 rows, then expert transitions up to N
/// Classic-control tasks use their scripted expert instead of ARS: medium mixes it with uniform
/// random actions (probability ε, chosen so the score is ≈ medium_fraction of the way from random
/// to expert), medium-replay sweeps ε from 1 down to that value; the Gaussian noise below is added
/// to the expert's noise-free action (already in the box) before clipping.
///
/// Behaviour actions get N(0, action_noise²) added (then clipped), as D4RL's stochastic SAC
/// policies act. The default σ = 0.05 costs about 1% of an ARS HalfCheetah policy's return
/// (σ = 0.1 costs about 24%). Episodes end at `terminals` (the env terminated) or `timeouts` (step
/// 1000); the last episode of a file is cut at N rows and may end with neither flag, as in D4RL.
///
/// Keys besides the step arrays (D4RL v2 layout, see collect/behaviour.hpp for the densities):
///   infos/qpos, infos/qvel (N, nq), (N, nv) float32   every kind
///   infos/action_log_probs (N) float32                log p(a_t | s_t) under the behaviour
///       distribution that chose a_t; present when every row has one: not for ARS medium-replay
///       (ARS training rollouts are deterministic perturbed policies) nor for σ = 0
///   metadata/algorithm ('ARS' or 'scripted'), metadata/iteration (int32: the ARS iteration of the
///       behaviour policy, 0 for scripted)              medium, expert, medium-replay
///   metadata/policy/* (behaviour.hpp: folded linear layer, log-std, ARS normaliser;
///       nonlinearity 'none'; output_distribution)     medium, expert
/// random and medium-expert files carry no metadata/*, as in D4RL.

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "synthrl/algo/ars/ars.hpp"
#include "synthrl/collect/behaviour.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/env/episode_record.hpp"
#include "synthrl/env/registry.hpp"

namespace synthrl {

/// The D4RL dataset kinds we can collect.
enum class DatasetKind { Random, Medium, Expert, MediumReplay, MediumExpert };

inline DatasetKind parse_dataset_kind(std::string_view s) {
  if (s == "random") return DatasetKind::Random;
  if (s == "medium") return DatasetKind::Medium;
  if (s == "expert") return DatasetKind::Expert;
  if (s == "medium-replay") return DatasetKind::MediumReplay;
  if (s == "medium-expert") return DatasetKind::MediumExpert;
  fail<InvalidArgument>("parse_dataset_kind", "kind", std::string(s),
                        "random, medium, expert, medium-replay or medium-expert");
}
inline const char* to_string(DatasetKind k) {
  switch (k) {
    case DatasetKind::Random:
      return "random";
    case DatasetKind::Medium:
      return "medium";
    case DatasetKind::Expert:
      return "expert";
    case DatasetKind::MediumReplay:
      return "medium-replay";
    case DatasetKind::MediumExpert:
      return "medium-expert";
  }
  return "?";
}

/// Default ARS stopping return per task (what ARS reaches in minutes on 2 cores).
inline double default_expert_target(std::string_view env) {
  const std::string n = resolve_env_name(env);
  if (n == "halfcheetah") return 4500;
  if (n == "hopper") return 3000;
  if (n == "walker2d") return 3000;
  if (n == "ant") return 2000;
  return std::numeric_limits<double>::quiet_NaN();  // classic control: scripted experts
}

/// Settings of one collection.
struct CollectConfig {
  DatasetKind kind = DatasetKind::Random;
  Index transitions = 1000000;  ///< rows of the file (medium-replay: at most this many)
  std::uint64_t seed = 0;
  double action_noise = 0.05;  ///< σ added to medium/expert actions
  double expert_target = std::numeric_limits<double>::quiet_NaN();  ///< NaN = default per task
  double medium_fraction = 1.0 / 3.0;
  ArsConfig ars{};              ///< its seed is replaced by `seed`; reward_shift set per task
  Index max_iterations = 2000;  ///< ARS budget
  double max_seconds = 600;     ///< ARS wall-clock budget (0 = none; makes runs time-dependent)
  Index eval_every = 5;         ///< ARS iterations between evaluations
  Index eval_episodes = 5;
  std::function<void(const std::string&)> log;  ///< progress lines (may be empty)
};

/// What a collection produced besides the data.
struct CollectReport {
  std::string env, kind;
  Index transitions = 0, episodes = 0;
  double mean_episode_return = 0;  ///< over complete episodes in the file
  double behaviour_return =
      std::numeric_limits<double>::quiet_NaN();  ///< evaluation of the policy used
  double medium_return = std::numeric_limits<double>::quiet_NaN();
  double expert_return = std::numeric_limits<double>::quiet_NaN();
  double target = std::numeric_limits<double>::quiet_NaN();
  bool target_reached = true;
  Index ars_iterations = 0;
  std::int64_t ars_env_steps = 0;
  double ars_seconds = 0;
  std::optional<LinearPolicy> medium_policy, expert_policy;  ///< ARS behaviour policies used
};

/// Collects episodes into D4RL arrays, cutting at a row budget.
class D4rlBuilder {
 public:
  explicit D4rlBuilder(Index capacity) : cap_(capacity) {
    require(capacity >= 1, "D4rlBuilder::D4rlBuilder", "capacity", capacity, ">= 1");
  }
  [[nodiscard]] Index size() const { return n_; }
  [[nodiscard]] bool full() const { return n_ >= cap_; }
  [[nodiscard]] Index episodes() const { return episodes_; }
  /// Appends `e` (or its first rows, when the budget ends inside it). `log_probs` (length of `e`):
  /// log p(a_t | s_t) of its actions; without them the file gets no infos/action_log_probs.
  void add(const EpisodeRecord& e, const std::vector<double>* log_probs = nullptr) {
    if (full() || e.length() == 0) return;
    const Index take = std::min(e.length(), cap_ - n_);
    if (rows_.empty()) reserve(e);
    if (log_probs) {
      require(static_cast<Index>(log_probs->size()) == e.length(), "D4rlBuilder::add",
              "log_probs size", log_probs->size(), e.length());
      for (Index t = 0; t < take; ++t)
        logp_.push_back(static_cast<float>((*log_probs)[static_cast<std::size_t>(t)]));
    } else {
      all_logp_ = false;
    }
    for (Index t = 0; t < take; ++t) {
      const auto ts = static_cast<std::size_t>(t);
      append(obs_, e.observations.row(t));
      append(next_, e.next_observations.row(t));
      append(act_, e.actions.row(t));
      append(qpos_, e.qpos.row(t));
      append(qvel_, e.qvel.row(t));
      rew_.push_back(static_cast<float>(e.rewards[t]));
      term_.push_back(e.terminals[ts]);
      tout_.push_back(e.timeouts[ts]);
    }
    n_ += take;
    ++episodes_;
    if (take == e.length() && (e.terminals.back() || e.timeouts.back())) {
      ++complete_;
      return_sum_ += e.ret();
    }
    rows_.push_back(take);
  }
  /// Mean return of the complete episodes added.
  [[nodiscard]] double mean_complete_return() const {
    return complete_ ? return_sum_ / static_cast<double>(complete_)
                     : std::numeric_limits<double>::quiet_NaN();
  }
  /// Adds (or replaces) a `metadata/...` key of the built dataset.
  void set_metadata(const std::string& key, NdArray value) { meta_[key] = std::move(value); }
  /// True if every row added so far has a log-prob.
  [[nodiscard]] bool has_log_probs() const { return all_logp_ && n_ > 0; }
  /// The dataset with infos/qpos, infos/qvel, infos/action_log_probs (when every row has one) and
  /// metadata/algorithm, metadata/iteration plus whatever set_metadata added.
  Dataset build(const std::string& algorithm, std::int32_t iteration) const {
    Dataset d = build();
    d.extras()["metadata/algorithm"] = NdArray::string(algorithm);
    d.extras()["metadata/iteration"] = NdArray::from(std::vector<std::int32_t>{iteration}, {});
    return d;
  }
  /// The same without metadata/algorithm and metadata/iteration (D4RL's random, medium-expert).
  Dataset build() const {
    require(n_ > 0, "D4rlBuilder::build", "transitions", n_, ">= 1");
    DatasetArrays a;
    a.observations = to_mat(obs_, S_);
    a.next_observations = to_mat(next_, S_);
    a.actions = to_mat(act_, A_);
    a.rewards = Eigen::Map<const Vec<float>>(rew_.data(), static_cast<Index>(rew_.size()));
    a.terminals = term_;
    a.timeouts = tout_;
    const auto N = static_cast<std::size_t>(n_);
    a.extras["infos/qpos"] = NdArray::from(qpos_, {N, static_cast<std::size_t>(nq_)});
    a.extras["infos/qvel"] = NdArray::from(qvel_, {N, static_cast<std::size_t>(nv_)});
    if (has_log_probs()) a.extras["infos/action_log_probs"] = NdArray::from(logp_, {N});
    for (const auto& [k, v] : meta_) a.extras[k] = v;
    return Dataset(std::move(a));
  }

 private:
  void reserve(const EpisodeRecord& e) {
    S_ = e.observations.cols();
    A_ = e.actions.cols();
    nq_ = e.qpos.cols();
    nv_ = e.qvel.cols();
    const auto c = static_cast<std::size_t>(std::min<Index>(cap_, 4000000));
    obs_.reserve(c * static_cast<std::size_t>(S_));
    next_.reserve(c * static_cast<std::size_t>(S_));
    act_.reserve(c * static_cast<std::size_t>(A_));
  }
  template <class Row>
  static void append(std::vector<float>& v, const Row& r) {
    for (Index j = 0; j < r.size(); ++j) v.push_back(static_cast<float>(r[j]));
  }
  static Mat<float> to_mat(const std::vector<float>& v, Index cols) {
    return Eigen::Map<const Mat<float>>(v.data(), static_cast<Index>(v.size()) / cols, cols);
  }
  Index cap_, n_ = 0, episodes_ = 0, complete_ = 0;
  double return_sum_ = 0;
  Index S_ = 0, A_ = 0, nq_ = 0, nv_ = 0;
  std::vector<float> obs_, next_, act_, rew_, qpos_, qvel_;  // row-major (N, ·)
  std::vector<float> logp_;                                  // (N) while all_logp_
  bool all_logp_ = true;
  std::map<std::string, NdArray> meta_;
  std::vector<std::uint8_t> term_, tout_;
  std::vector<Index> rows_;
};

namespace detail {

/// Episodes of `policy` until `b` holds `rows` more transitions or `max_episodes` were run.
/// An episode that does not fit is cut at the budget (`allow_cut`) or dropped (then filling stops).
/// A LogProbPolicy's per-step log-probs go with each episode.
template <PhysicsEnvironment E, Policy P>
void fill_with(E& env, P& policy, D4rlBuilder& b, Index rows, std::uint64_t seed,
               std::uint64_t& episode, Index max_episodes = std::numeric_limits<Index>::max(),
               bool allow_cut = true) {
  const Index stop = b.size() + rows;
  for (Index k = 0; k < max_episodes && b.size() < stop && !b.full(); ++k) {
    EpisodeRecord e = record_episode(env, policy, episode_seed(seed ^ 0xc0113c7ULL, episode++));
    std::vector<double> lp;
    if constexpr (LogProbPolicy<P>) lp = policy.take_log_probs();
    const bool has_lp = static_cast<Index>(lp.size()) == e.length();
    const Index room = stop - b.size();
    if (e.length() <= room) {
      b.add(e, has_lp ? &lp : nullptr);
      continue;
    }
    if (!allow_cut) return;
    EpisodeRecord cut;
    cut.observations = e.observations.topRows(room);
    cut.next_observations = e.next_observations.topRows(room);
    cut.actions = e.actions.topRows(room);
    cut.rewards = e.rewards.head(room);
    cut.qpos = e.qpos.topRows(room);
    cut.qvel = e.qvel.topRows(room);
    cut.terminals.assign(e.terminals.begin(), e.terminals.begin() + room);
    cut.timeouts.assign(e.timeouts.begin(), e.timeouts.begin() + room);
    lp.resize(static_cast<std::size_t>(room));
    b.add(cut, has_lp ? &lp : nullptr);
  }
}

}  // namespace detail

}  // namespace synthrl

#include "synthrl/collect/detail/collect_impl.hpp"
