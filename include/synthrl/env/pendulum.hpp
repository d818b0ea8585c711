#pragma once
/// @file env/pendulum.hpp
/// Gymnasium Pendulum-v1 (g = 10, m = l = 1, dt = 0.05, |u| <= 2, |θ̇| <= 8, 200 steps).
///
///   u    = clip(a, -2, 2)
///   r    = -(norm(θ)² + 0.1 θ̇² + 0.001 u²),   norm(x) = ((x + π) mod 2π) - π   (θ = 0 upright)
///   θ̇'   = clip(θ̇ + (3g/(2l) sin θ + 3/(m l²) u) dt, -8, 8)
///   θ'   = θ + θ̇' dt
///   obs  = (cos θ, sin θ, θ̇)                     never terminates; truncates at step 200
///   reset: θ ~ U(-π, π), θ̇ ~ U(-1, 1)
///
/// Arithmetic is double throughout, like Gymnasium's float64 state.
/// `PendulumExpert` is a scripted behaviour policy: energy pumping far from the top,
/// PD control near it (cos θ > 0.8), optional Gaussian action noise σ:
///   E = θ̇²/2 + (3g/2l) cos θ,  u = k_E (E_top − E) sign(θ̇)  or  u = −(k_p norm(θ) + k_d θ̇).

#include <cmath>
#include <numbers>

#include "synthrl/core/rng.hpp"
#include "synthrl/env/env.hpp"

namespace synthrl {

/// Gymnasium's Pendulum-v1 swing-up task.
class Pendulum {
 public:
  static constexpr double kG = 10.0, kM = 1.0, kL = 1.0, kDt = 0.05;
  static constexpr double kMaxSpeed = 8.0, kMaxTorque = 2.0;
  static constexpr Index kMaxSteps = 200;

  Pendulum() = default;

  [[nodiscard]] Index obs_dim() const { return 3; }
  [[nodiscard]] Index act_dim() const { return 1; }
  [[nodiscard]] Index max_steps() const { return clock_.max_steps(); }
  [[nodiscard]] Vec<double> action_low() const { return Vec<double>::Constant(1, -kMaxTorque); }
  [[nodiscard]] Vec<double> action_high() const { return Vec<double>::Constant(1, kMaxTorque); }

  /// Starts an episode from θ ~ U(±π), θ̇ ~ U(±1) drawn from `Rng(seed)`.
  Vec<double> reset(std::uint64_t seed) {
    Rng rng(seed);
    const double th = rng.uniform(-std::numbers::pi, std::numbers::pi);
    const double thdot = rng.uniform(-1.0, 1.0);
    return set_state(th, thdot);
  }
  /// Starts an episode from a given state (tests, scripted starts).
  Vec<double> set_state(double theta, double theta_dot) {
    th_ = theta;
    thdot_ = theta_dot;
    clock_.start();
    return observation();
  }

  StepResult step(std::span<const double> action) {
    clock_.before_step("Pendulum::step", action, 1);
    const double u = detail::clip(action[0], -kMaxTorque, kMaxTorque);
    const double cost =
        angle_normalize(th_) * angle_normalize(th_) + 0.1 * thdot_ * thdot_ + 0.001 * (u * u);
    double newthdot =
        thdot_ + (3.0 * kG / (2.0 * kL) * std::sin(th_) + 3.0 / (kM * kL * kL) * u) * kDt;
    newthdot = detail::clip(newthdot, -kMaxSpeed, kMaxSpeed);
    th_ = th_ + newthdot * kDt;
    thdot_ = newthdot;
    StepResult r;
    r.obs = observation();
    r.reward = -cost;
    r.terminated = false;
    r.truncated = clock_.after_step(false);
    return r;
  }

  /// qpos = (θ), qvel = (θ̇).
  [[nodiscard]] Vec<double> qpos() const { return Vec<double>::Constant(1, th_); }
  [[nodiscard]] Vec<double> qvel() const { return Vec<double>::Constant(1, thdot_); }
  [[nodiscard]] double theta() const { return th_; }
  [[nodiscard]] double theta_dot() const { return thdot_; }
  [[nodiscard]] Index t() const { return clock_.t(); }

  /// ((x + π) mod 2π) − π with Python's floor-mod semantics.
  static double angle_normalize(double x) {
    const double two_pi = 2.0 * std::numbers::pi;
    double m = std::fmod(x + std::numbers::pi, two_pi);
    if (m < 0) m += two_pi;
    return m - std::numbers::pi;
  }

 private:
  [[nodiscard]] Vec<double> observation() const {
    Vec<double> o(3);
    o << std::cos(th_), std::sin(th_), thdot_;
    return o;
  }
  double th_ = 0.0, thdot_ = 0.0;
  detail::EpisodeClock clock_{kMaxSteps};
};

/// Scripted Pendulum controller (energy pumping + PD), optionally with N(0, σ²) action noise.
class PendulumExpert {
 public:
  struct Config {
    double k_energy = 1.0, k_p = 10.0, k_d = 3.0;
    double switch_cos = 0.8;  ///< PD control when cos(θ) > switch_cos
    double noise = 0.0;       ///< σ of the Gaussian added to the action (then clipped)
    std::uint64_t seed = 0;
  };
  PendulumExpert() : PendulumExpert(Config{}) {}
  explicit PendulumExpert(Config cfg) : cfg_(cfg), rng_(cfg.seed, 0x70656e64) {
    require(cfg.noise >= 0.0 && std::isfinite(cfg.noise), "PendulumExpert::PendulumExpert", "noise",
            cfg.noise, ">= 0");
  }
  /// obs = (cos θ, sin θ, θ̇) -> action (1).
  Vec<double> operator()(const Vec<double>& obs) {
    require(obs.size() == 3, "PendulumExpert::operator()", "obs size", obs.size(), 3);
    const double th = std::atan2(obs[1], obs[0]);
    const double thdot = obs[2];
    double u;
    if (obs[0] > cfg_.switch_cos) {
      u = -(cfg_.k_p * th + cfg_.k_d * thdot);
    } else {
      const double top = 3.0 * Pendulum::kG / (2.0 * Pendulum::kL);
      const double e = 0.5 * thdot * thdot + top * obs[0];
      u = cfg_.k_energy * (top - e) * (thdot >= 0.0 ? 1.0 : -1.0);
    }
    if (cfg_.noise > 0.0) u += cfg_.noise * rng_.normal();
    return Vec<double>::Constant(1, detail::clip(u, -Pendulum::kMaxTorque, Pendulum::kMaxTorque));
  }

 private:
  Config cfg_;
  Rng rng_;
};

}  // namespace synthrl
