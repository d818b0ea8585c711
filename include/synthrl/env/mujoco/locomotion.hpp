#pragma once
/// @file env/mujoco/locomotion.hpp
/// The four D4RL locomotion tasks (gym v2/v3 rules) on MuJoCo 2.2.2.
///
/// Shared mechanics (gym `MujocoEnv` + D4RL `NormalizedBoxEnv`):
///   reset(seed):  mj_resetData; qpos = qpos0 + noise_q; qvel = noise_v; mj_forward
///   step(a):      a ← clip(a, −1, 1); ctrl = a; frame_skip × mj_step
///                 fwd = (x_after − x_before) / dt,  dt = timestep · frame_skip
///   truncation at 1000 steps; the healthy bonus is paid on the terminating step too.
///
///   task         obs                                          reward terminates unless HalfCheetah
///   qpos[1:] ‖ qvel                (17)          fwd − 0.1 Σa²                        never Hopper
///   qpos[1:] ‖ clip(qvel, ±10)     (11)          fwd + 1 − 1e-3 Σa² s=(qpos,qvel) finite,
///   |s[2:]|<100, z>0.7, |θ|<0.2 Walker2d     qpos[1:] ‖ clip(qvel, ±10)     (17)          fwd + 1
///   − 1e-3 Σa²                   0.8<z<2, −1<θ<1 Ant          qpos[2:] ‖ qvel ‖ clip(cfrc_ext, ±1)
///   (111)   fwd − 0.5 Σa² − 5e-4 Σclip(cfrc)² + 1  finite, 0.2≤z≤1
///
/// x is qpos[0] except for Ant, where it is the torso's `xpos` (computed by mj_step before it
/// integrates, so it trails qpos by one physics step, as in gym). Reset noise: HalfCheetah/Ant
/// qpos += U(±0.1), qvel = 0.1·N(0,1) (Ant's quaternion is not renormalised); Hopper/Walker2d
/// qpos, qvel += U(±0.005). MuJoCo 2.2.2's mj_step leaves cfrc_ext at zero, as in D4RL's ant data.

#include <cmath>
#include <cstdint>
#include <span>
#include <string>

#include "synthrl/core/rng.hpp"
#include "synthrl/env/env.hpp"
#include "synthrl/env/mujoco/models.hpp"
#include "synthrl/env/mujoco/sim.hpp"

namespace synthrl {

/// Options shared by the locomotion tasks.
struct LocomotionOptions {
  /// Masses of MuJoCo ≤ 2.1.0 / mujoco-py (the D4RL v2 physics) instead of 2.2.2's exact ones.
  bool legacy_mass = false;
  Index max_steps = 1000;
};

namespace mujoco {

struct HalfCheetahTask {
  static constexpr const char* kName = "HalfCheetah";
  static constexpr int kFrameSkip = 5, kObsDim = 17;
  static std::string mjcf(bool legacy) { return half_cheetah_mjcf(legacy); }
  static constexpr bool kUniformNoise = false;
  static constexpr double kNoise = 0.1;
};
struct HopperTask {
  static constexpr const char* kName = "Hopper";
  static constexpr int kFrameSkip = 4, kObsDim = 11;
  static std::string mjcf(bool legacy) { return hopper_mjcf(legacy); }
  static constexpr bool kUniformNoise = true;
  static constexpr double kNoise = 0.005;
};
struct Walker2dTask {
  static constexpr const char* kName = "Walker2d";
  static constexpr int kFrameSkip = 4, kObsDim = 17;
  static std::string mjcf(bool legacy) { return walker2d_mjcf(legacy); }
  static constexpr bool kUniformNoise = true;
  static constexpr double kNoise = 0.005;
};
struct AntTask {
  static constexpr const char* kName = "Ant";
  static constexpr int kFrameSkip = 5, kObsDim = 111;
  static std::string mjcf(bool legacy) { return ant_mjcf(legacy); }
  static constexpr bool kUniformNoise = false;
  static constexpr double kNoise = 0.1;
};

}  // namespace mujoco

/// A gym locomotion task on MuJoCo; `Task` is one of the `mujoco::*Task` tables.
template <class Task>
class Locomotion {
 public:
  explicit Locomotion(LocomotionOptions opt = {})
      : opt_(opt),
        model_(mujoco::load_model_from_string(Task::mjcf(opt.legacy_mass))),
        data_(mujoco::make_data(model_.get())),
        clock_(opt.max_steps) {
    require(opt.max_steps > 0, std::string(Task::kName) + "::" + Task::kName, "max_steps",
            opt.max_steps, "> 0");
    dt_ = model_->opt.timestep * Task::kFrameSkip;
    low_.resize(model_->nu);
    high_.resize(model_->nu);
    for (int i = 0; i < model_->nu; ++i) {
      low_[i] = model_->actuator_ctrlrange[2 * i];
      high_[i] = model_->actuator_ctrlrange[2 * i + 1];
    }
    obs_.resize(Task::kObsDim);
  }

  [[nodiscard]] Index obs_dim() const { return Task::kObsDim; }
  [[nodiscard]] Index act_dim() const { return model_->nu; }
  [[nodiscard]] Index max_steps() const { return clock_.max_steps(); }
  [[nodiscard]] Vec<double> action_low() const { return low_; }
  [[nodiscard]] Vec<double> action_high() const { return high_; }
  /// Seconds of simulated time per env step (timestep × frame_skip).
  [[nodiscard]] double dt() const { return dt_; }
  [[nodiscard]] int frame_skip() const { return Task::kFrameSkip; }

  /// Starts an episode with gym's reset noise drawn from `Rng(seed)` (qpos first, then qvel).
  Vec<double> reset(std::uint64_t seed) {
    Rng rng(seed);
    const mjModel* m = model_.get();
    mj_resetData(m, data_.get());
    for (int i = 0; i < m->nq; ++i)
      data_->qpos[i] = m->qpos0[i] + rng.uniform(-Task::kNoise, Task::kNoise);
    for (int i = 0; i < m->nv; ++i)
      data_->qvel[i] = Task::kUniformNoise ? rng.uniform(-Task::kNoise, Task::kNoise)
                                           : Task::kNoise * rng.normal();
    mj_forward(m, data_.get());
    clock_.start();
    return observation();
  }

  /// Starts an episode from given qpos `(nq)` and qvel `(nv)` (tests, replays).
  Vec<double> set_state(std::span<const double> qpos, std::span<const double> qvel) {
    const char* where = "Locomotion::set_state";
    require(static_cast<int>(qpos.size()) == model_->nq, where, "qpos size", qpos.size(),
            model_->nq);
    require(static_cast<int>(qvel.size()) == model_->nv, where, "qvel size", qvel.size(),
            model_->nv);
    mj_resetData(model_.get(), data_.get());
    for (int i = 0; i < model_->nq; ++i) data_->qpos[i] = qpos[i];
    for (int i = 0; i < model_->nv; ++i) data_->qvel[i] = qvel[i];
    mj_forward(model_.get(), data_.get());
    clock_.start();
    return observation();
  }

  StepResult step(std::span<const double> action) {
    clock_.before_step("Locomotion::step", action, model_->nu);
    const mjModel* m = model_.get();
    mjData* d = data_.get();
    double ctrl_sq = 0.0;
    for (int i = 0; i < m->nu; ++i) {
      const double a = detail::clip(action[static_cast<std::size_t>(i)], low_[i], high_[i]);
      d->ctrl[i] = a;
      ctrl_sq += a * a;
    }
    const double x_before = progress_coordinate();
    for (int k = 0; k < Task::kFrameSkip; ++k) mj_step(m, d);
    const double fwd = (progress_coordinate() - x_before) / dt_;

    StepResult r;
    bool healthy = true;
    if constexpr (std::is_same_v<Task, mujoco::HalfCheetahTask>) {
      r.reward = fwd - 0.1 * ctrl_sq;
    } else if constexpr (std::is_same_v<Task, mujoco::HopperTask>) {
      r.reward = fwd + 1.0 - 1e-3 * ctrl_sq;
      healthy = hopper_healthy();
    } else if constexpr (std::is_same_v<Task, mujoco::Walker2dTask>) {
      r.reward = fwd + 1.0 - 1e-3 * ctrl_sq;
      const double z = d->qpos[1], ang = d->qpos[2];
      healthy = z > 0.8 && z < 2.0 && ang > -1.0 && ang < 1.0;
    } else {
      double contact = 0.0;
      for (int i = 0; i < 6 * m->nbody; ++i) {
        const double c = detail::clip(d->cfrc_ext[i], -1.0, 1.0);
        contact += c * c;
      }
      r.reward = fwd - 0.5 * ctrl_sq - 0.5 * 1e-3 * contact + 1.0;
      healthy = state_finite() && d->qpos[2] >= 0.2 && d->qpos[2] <= 1.0;
    }
    r.obs = observation();
    r.terminated = !healthy;
    r.truncated = clock_.after_step(r.terminated);
    return r;
  }

  /// Generalised positions `(nq)` and velocities `(nv)`.
  [[nodiscard]] Vec<double> qpos() const {
    return Eigen::Map<const Vec<double>>(data_->qpos, model_->nq);
  }
  [[nodiscard]] Vec<double> qvel() const {
    return Eigen::Map<const Vec<double>>(data_->qvel, model_->nv);
  }
  /// Mass of every body, world first `(nbody)`.
  [[nodiscard]] Vec<double> body_masses() const {
    return Eigen::Map<const Vec<double>>(model_->body_mass, model_->nbody);
  }
  [[nodiscard]] Index t() const { return clock_.t(); }
  [[nodiscard]] const LocomotionOptions& options() const { return opt_; }
  [[nodiscard]] const mjModel* model() const { return model_.get(); }
  [[nodiscard]] mjData* data() { return data_.get(); }
  [[nodiscard]] const mjData* data() const { return data_.get(); }

 private:
  [[nodiscard]] double progress_coordinate() const {
    if constexpr (std::is_same_v<Task, mujoco::AntTask>)
      return data_->xpos[3 * 1];  // torso body (id 1), world-frame x
    else
      return data_->qpos[0];
  }
  [[nodiscard]] bool state_finite() const {
    for (int i = 0; i < model_->nq; ++i)
      if (!std::isfinite(data_->qpos[i])) return false;
    for (int i = 0; i < model_->nv; ++i)
      if (!std::isfinite(data_->qvel[i])) return false;
    return true;
  }
  [[nodiscard]] bool hopper_healthy() const {
    if (!state_finite()) return false;
    for (int i = 2; i < model_->nq; ++i)
      if (!(std::abs(data_->qpos[i]) < 100.0)) return false;
    for (int i = 0; i < model_->nv; ++i)
      if (!(std::abs(data_->qvel[i]) < 100.0)) return false;
    return data_->qpos[1] > 0.7 && std::abs(data_->qpos[2]) < 0.2;
  }
  [[nodiscard]] Vec<double> observation() {
    const mjModel* m = model_.get();
    const mjData* d = data_.get();
    constexpr bool kAnt = std::is_same_v<Task, mujoco::AntTask>;
    constexpr bool kClipVel =
        std::is_same_v<Task, mujoco::HopperTask> || std::is_same_v<Task, mujoco::Walker2dTask>;
    const int skip = kAnt ? 2 : 1;
    Index k = 0;
    for (int i = skip; i < m->nq; ++i) obs_[k++] = d->qpos[i];
    for (int i = 0; i < m->nv; ++i)
      obs_[k++] = kClipVel ? detail::clip(d->qvel[i], -10.0, 10.0) : d->qvel[i];
    if constexpr (kAnt)
      for (int i = 0; i < 6 * m->nbody; ++i) obs_[k++] = detail::clip(d->cfrc_ext[i], -1.0, 1.0);
    return obs_;
  }

  LocomotionOptions opt_;
  mujoco::ModelPtr model_;
  mujoco::DataPtr data_;
  detail::EpisodeClock clock_;
  double dt_ = 0.0;
  Vec<double> low_, high_;  // (A)
  Vec<double> obs_;         // (obs_dim)
};

using HalfCheetah = Locomotion<mujoco::HalfCheetahTask>;
using Hopper = Locomotion<mujoco::HopperTask>;
using Walker2d = Locomotion<mujoco::Walker2dTask>;
using Ant = Locomotion<mujoco::AntTask>;

}  // namespace synthrl
