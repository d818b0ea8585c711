#pragma once
/// @file env/episode_record.hpp
/// One recorded episode in the D4RL step layout: row t holds (s_t, a_t, r_t, s_{t+1}) and the
/// simulator state of s_t. `timeouts[t]` = the time limit was reached at step t; otherwise
/// `terminals[t]` = the env terminated at step t (D4RL's `collect_data.py` convention, where the
/// timeout wins if both happen on the last step).

#include <cstdint>
#include <vector>

#include "synthrl/env/env.hpp"
#include "synthrl/env/policy.hpp"

namespace synthrl {

/// A recorded episode. Row t of every array is step t.
struct EpisodeRecord {
  Mat<double> observations;       // (T, S)
  Mat<double> actions;            // (T, A)  the actions the env executed (after clipping)
  Mat<double> next_observations;  // (T, S)
  Vec<double> rewards;            // (T)
  std::vector<std::uint8_t> terminals, timeouts;  // (T)
  Mat<double> qpos, qvel;                         // (T, nq), (T, nv)  state of s_t
  [[nodiscard]] Index length() const { return rewards.size(); }
  [[nodiscard]] double ret() const { return rewards.sum(); }
};

/// Appends step rows to an episode; sized for the env's horizon once.
class EpisodeRecorder {
 public:
  template <PhysicsEnvironment E>
  void begin(const E& env, const Vec<double>& obs0) {
    const Index T = env.max_steps();
    const Index nq = env.qpos().size(), nv = env.qvel().size();
    rec_.observations.resize(T, env.obs_dim());
    rec_.next_observations.resize(T, env.obs_dim());
    rec_.actions.resize(T, env.act_dim());
    rec_.rewards.resize(T);
    rec_.qpos.resize(T, nq);
    rec_.qvel.resize(T, nv);
    rec_.terminals.assign(static_cast<std::size_t>(T), 0);
    rec_.timeouts.assign(static_cast<std::size_t>(T), 0);
    low_ = env.action_low();
    high_ = env.action_high();
    t_ = 0;
    obs_ = obs0;
    qpos_ = env.qpos();
    qvel_ = env.qvel();
  }
  /// Records the step just taken (`action` as given to env.step, clipped here to the box).
  template <PhysicsEnvironment E>
  void record(const E& env, const Vec<double>& action, const StepResult& r) {
    require(t_ < rec_.rewards.size(), "EpisodeRecorder::record", "steps", t_ + 1,
            "<= the env's horizon");
    rec_.observations.row(t_) = obs_.transpose();
    rec_.actions.row(t_) = action.cwiseMax(low_).cwiseMin(high_).transpose();
    rec_.rewards[t_] = r.reward;
    rec_.next_observations.row(t_) = r.obs.transpose();
    rec_.qpos.row(t_) = qpos_.transpose();
    rec_.qvel.row(t_) = qvel_.transpose();
    // D4RL's collect_data.py: the time limit wins when both happen on the same step.
    rec_.timeouts[static_cast<std::size_t>(t_)] = r.truncated ? 1 : 0;
    rec_.terminals[static_cast<std::size_t>(t_)] = r.terminated && !r.truncated ? 1 : 0;
    ++t_;
    obs_ = r.obs;
    qpos_ = env.qpos();
    qvel_ = env.qvel();
  }
  /// The episode so far, trimmed to its length.
  EpisodeRecord finish() {
    EpisodeRecord out = std::move(rec_);
    out.observations.conservativeResize(t_, Eigen::NoChange);
    out.next_observations.conservativeResize(t_, Eigen::NoChange);
    out.actions.conservativeResize(t_, Eigen::NoChange);
    out.rewards.conservativeResize(t_);
    out.qpos.conservativeResize(t_, Eigen::NoChange);
    out.qvel.conservativeResize(t_, Eigen::NoChange);
    out.terminals.resize(static_cast<std::size_t>(t_));
    out.timeouts.resize(static_cast<std::size_t>(t_));
    rec_ = EpisodeRecord{};
    t_ = 0;
    return out;
  }

 private:
  EpisodeRecord rec_;
  Index t_ = 0;
  Vec<double> obs_, qpos_, qvel_, low_, high_;
};

/// Runs and records one episode of `policy` from `env.reset(seed)`.
template <PhysicsEnvironment E, Policy P>
EpisodeRecord record_episode(E& env, P& policy, std::uint64_t seed) {
  EpisodeRecorder rec;
  Vec<double> obs = env.reset(seed);
  rec.begin(env, obs);
  for (;;) {
    const Vec<double> a = policy(obs);
    StepResult r = env.step(as_span(a));
    rec.record(env, a, r);
    if (r.done()) return rec.finish();
    obs = std::move(r.obs);
  }
}

}  // namespace synthrl
