#pragma once
/// @file env/mountain_car.hpp
/// Gymnasium MountainCarContinuous-v0 (999 steps).
///
///   f  = clip(a, -1, 1)
///   v' = clip(v + 0.0015 f − 0.0025 cos(3x), −0.07, 0.07)
///   x' = clip(x + v', −1.2, 0.6);   if x' = −1.2 and v' < 0: v' = 0
///   terminated = x' ≥ 0.45 and v' ≥ 0
///   r  = 100·terminated − 0.1 a²         (Gymnasium charges the *unclipped* action here)
///   state ← float32(x', v')              (Gymnasium stores the state as float32; the update
///                                         itself runs in float64, as NumPy 1.x promotes)
///   reset: x ~ U(−0.6, −0.4), v = 0 (kept in float64 until the first step)
///
/// `MountainCarExpert` pushes in the direction of the velocity (+1 at rest), optionally with
/// N(0, σ²) noise: about +89 in 106 steps.

#include <cmath>

#include "synthrl/core/rng.hpp"
#include "synthrl/env/env.hpp"

namespace synthrl {

/// Gymnasium's continuous mountain car.
class MountainCar {
 public:
  static constexpr double kMinPos = -1.2, kMaxPos = 0.6, kMaxSpeed = 0.07;
  static constexpr double kGoalPos = 0.45, kGoalVel = 0.0, kPower = 0.0015;
  static constexpr Index kMaxSteps = 999;

  MountainCar() = default;

  [[nodiscard]] Index obs_dim() const { return 2; }
  [[nodiscard]] Index act_dim() const { return 1; }
  [[nodiscard]] Index max_steps() const { return clock_.max_steps(); }
  [[nodiscard]] Vec<double> action_low() const { return Vec<double>::Constant(1, -1.0); }
  [[nodiscard]] Vec<double> action_high() const { return Vec<double>::Constant(1, 1.0); }

  /// Starts an episode at x ~ U(−0.6, −0.4) from `Rng(seed)`, v = 0.
  Vec<double> reset(std::uint64_t seed) {
    Rng rng(seed);
    return set_state(rng.uniform(-0.6, -0.4), 0.0);
  }
  /// Starts an episode from a given state. The observation is the float32 rounding.
  Vec<double> set_state(double x, double v) {
    x_ = x;
    v_ = v;
    clock_.start();
    return observation();
  }

  StepResult step(std::span<const double> action) {
    clock_.before_step("MountainCar::step", action, 1);
    const double f = detail::clip(action[0], -1.0, 1.0);
    double v = v_ + f * kPower - 0.0025 * std::cos(3.0 * x_);
    v = detail::clip(v, -kMaxSpeed, kMaxSpeed);
    double x = detail::clip(x_ + v, kMinPos, kMaxPos);
    if (x == kMinPos && v < 0) v = 0;
    const bool terminated = x >= kGoalPos && v >= kGoalVel;
    StepResult r;
    r.reward = (terminated ? 100.0 : 0.0) - action[0] * action[0] * 0.1;
    x_ = static_cast<double>(static_cast<float>(x));
    v_ = static_cast<double>(static_cast<float>(v));
    r.obs = observation();
    r.terminated = terminated;
    r.truncated = clock_.after_step(terminated);
    return r;
  }

  /// qpos = (x), qvel = (v).
  [[nodiscard]] Vec<double> qpos() const { return Vec<double>::Constant(1, x_); }
  [[nodiscard]] Vec<double> qvel() const { return Vec<double>::Constant(1, v_); }
  [[nodiscard]] Index t() const { return clock_.t(); }

 private:
  [[nodiscard]] Vec<double> observation() const {
    Vec<double> o(2);
    o << static_cast<float>(x_), static_cast<float>(v_);
    return o;
  }
  double x_ = -0.5, v_ = 0.0;
  detail::EpisodeClock clock_{kMaxSteps};
};

/// Scripted mountain-car policy: a = sign(v) (+1 at rest), plus optional N(0, σ²) noise.
class MountainCarExpert {
 public:
  struct Config {
    double noise = 0.0;
    std::uint64_t seed = 0;
  };
  MountainCarExpert() : MountainCarExpert(Config{}) {}
  explicit MountainCarExpert(Config cfg) : cfg_(cfg), rng_(cfg.seed, 0x6d636172) {
    require(cfg.noise >= 0.0 && std::isfinite(cfg.noise), "MountainCarExpert::MountainCarExpert",
            "noise", cfg.noise, ">= 0");
  }
  /// obs = (x, v) -> action (1).
  Vec<double> operator()(const Vec<double>& obs) {
    require(obs.size() == 2, "MountainCarExpert::operator()", "obs size", obs.size(), 2);
    double a = obs[1] >= 0.0 ? 1.0 : -1.0;
    if (cfg_.noise > 0.0) a += cfg_.noise * rng_.normal();
    return Vec<double>::Constant(1, detail::clip(a, -1.0, 1.0));
  }

 private:
  Config cfg_;
  Rng rng_;
};

}  // namespace synthrl
