#pragma once
/// @file env/registry.hpp
/// Environments by name, type-erased for the program and the demo (library templates take the
/// concrete types through the `Environment` concept instead).
///
/// Names: hopper, halfcheetah, walker2d, ant (need MuJoCo), pendulum, mountaincar. Gym ids
/// ("Hopper-v3", "Pendulum-v1", "MountainCarContinuous-v0") and D4RL dataset names
/// ("hopper-medium-replay-v2") resolve to their environment.

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "synthrl/env/env.hpp"
#include "synthrl/env/mountain_car.hpp"
#include "synthrl/env/pendulum.hpp"
#include "synthrl/eval/scores.hpp"
#ifdef SYNTHRL_HAVE_MUJOCO
#include "synthrl/env/mujoco/locomotion.hpp"
#endif

namespace synthrl {

/// Options of `make_env`.
struct EnvOptions {
  bool legacy_mass = false;  ///< locomotion: mujoco-py (MuJoCo ≤ 2.1.0) masses
};

/// A type-erased environment with its `EnvInfo`. Satisfies `PhysicsEnvironment`.
class AnyEnv {
 public:
  template <PhysicsEnvironment E>
  AnyEnv(E env, EnvInfo info)
      : self_(std::make_unique<Holder<E>>(std::move(env))), info_(std::move(info)) {}

  [[nodiscard]] Index obs_dim() const { return self_->obs_dim(); }
  [[nodiscard]] Index act_dim() const { return self_->act_dim(); }
  [[nodiscard]] Index max_steps() const { return self_->max_steps(); }
  [[nodiscard]] Vec<double> action_low() const { return self_->action_low(); }
  [[nodiscard]] Vec<double> action_high() const { return self_->action_high(); }
  Vec<double> reset(std::uint64_t seed) { return self_->reset(seed); }
  StepResult step(std::span<const double> a) { return self_->step(a); }
  [[nodiscard]] Vec<double> qpos() const { return self_->qpos(); }
  [[nodiscard]] Vec<double> qvel() const { return self_->qvel(); }
  [[nodiscard]] const EnvInfo& info() const { return info_; }

 private:
  struct Base {
    virtual ~Base() = default;
    [[nodiscard]] virtual Index obs_dim() const = 0;
    [[nodiscard]] virtual Index act_dim() const = 0;
    [[nodiscard]] virtual Index max_steps() const = 0;
    [[nodiscard]] virtual Vec<double> action_low() const = 0;
    [[nodiscard]] virtual Vec<double> action_high() const = 0;
    virtual Vec<double> reset(std::uint64_t seed) = 0;
    virtual StepResult step(std::span<const double> a) = 0;
    [[nodiscard]] virtual Vec<double> qpos() const = 0;
    [[nodiscard]] virtual Vec<double> qvel() const = 0;
  };
  template <class E>
  struct Holder final : Base {
    explicit Holder(E e) : env(std::move(e)) {}
    Index obs_dim() const override { return env.obs_dim(); }
    Index act_dim() const override { return env.act_dim(); }
    Index max_steps() const override { return env.max_steps(); }
    Vec<double> action_low() const override { return env.action_low(); }
    Vec<double> action_high() const override { return env.action_high(); }
    Vec<double> reset(std::uint64_t seed) override { return env.reset(seed); }
    StepResult step(std::span<const double> a) override { return env.step(a); }
    Vec<double> qpos() const override { return env.qpos(); }
    Vec<double> qvel() const override { return env.qvel(); }
    E env;
  };
  std::unique_ptr<Base> self_;
  EnvInfo info_;
};

/// True when this build can run MuJoCo tasks.
inline constexpr bool kHaveMujoco =
#ifdef SYNTHRL_HAVE_MUJOCO
    true;
#else
    false;
#endif

namespace detail {
struct EnvEntry {
  const char* name;
  const char* gym_id;
  Index obs_dim, act_dim, max_steps;
  bool needs_mujoco;
};
inline constexpr std::array<EnvEntry, 6> kEnvTable{{
    {"halfcheetah", "HalfCheetah-v3", 17, 6, 1000, true},
    {"hopper", "Hopper-v3", 11, 3, 1000, true},
    {"walker2d", "Walker2d-v3", 17, 6, 1000, true},
    {"ant", "Ant-v3", 111, 8, 1000, true},
    {"pendulum", "Pendulum-v1", 3, 1, 200, false},
    {"mountaincar", "MountainCarContinuous-v0", 2, 1, 999, false},
}};
inline EnvInfo to_info(const EnvEntry& e) {
  const ReferenceScores ref = reference_scores(e.name);
  return EnvInfo{e.name,      e.gym_id, e.obs_dim, e.act_dim,
                 e.max_steps, ref.min,  ref.max,   e.needs_mujoco};
}
}  // namespace detail

/// Registry name for an env name, gym id or D4RL dataset name; InvalidArgument if unknown.
inline std::string resolve_env_name(std::string_view name) {
  std::string s = detail::strip_version(name);
  s = s.substr(0, s.find('-'));
  std::erase(s, '_');  // "half_cheetah"
  for (const auto& e : detail::kEnvTable)
    if (s == e.name) return e.name;
  fail<InvalidArgument>("resolve_env_name", "environment", std::string(name),
                        "one of halfcheetah, hopper, walker2d, ant, pendulum, mountaincar (or a "
                        "gym id / D4RL dataset name of one)");
}

/// Facts about every registered environment (MuJoCo ones included even if not built).
inline std::vector<EnvInfo> list_envs() {
  std::vector<EnvInfo> out;
  for (const auto& e : detail::kEnvTable) out.push_back(detail::to_info(e));
  return out;
}

/// Facts about one environment (any accepted spelling).
inline EnvInfo env_info(std::string_view name) {
  const std::string n = resolve_env_name(name);
  for (const auto& e : detail::kEnvTable)
    if (n == e.name) return detail::to_info(e);
  fail<LogicError>("env_info", "registry inconsistent for " + n);
}

/// A ready environment by name. MuJoCo tasks in a build without MuJoCo are an InvalidArgument.
inline AnyEnv make_env(std::string_view name, EnvOptions opt = {}) {
  EnvInfo info = env_info(name);
  if (info.name == "pendulum") return AnyEnv(Pendulum{}, info);
  if (info.name == "mountaincar") return AnyEnv(MountainCar{}, info);
#ifdef SYNTHRL_HAVE_MUJOCO
  LocomotionOptions lo;
  lo.legacy_mass = opt.legacy_mass;
  if (info.name == "halfcheetah") return AnyEnv(HalfCheetah(lo), info);
  if (info.name == "hopper") return AnyEnv(Hopper(lo), info);
  if (info.name == "walker2d") return AnyEnv(Walker2d(lo), info);
  if (info.name == "ant") return AnyEnv(Ant(lo), info);
#else
  (void)opt;
#endif
  fail<InvalidArgument>("make_env", "environment", info.name,
                        "a classic-control task (this build has no MuJoCo)");
}

/// A type-erased policy `obs -> action`.
using AnyPolicy = std::function<Vec<double>(const Vec<double>&)>;

/// The scripted expert of a classic-control task, with action noise σ = `noise`.
inline AnyPolicy make_scripted_policy(std::string_view env, double noise, std::uint64_t seed) {
  const std::string n = resolve_env_name(env);
  if (n == "pendulum") {
    PendulumExpert::Config c;
    c.noise = noise;
    c.seed = seed;
    return PendulumExpert(c);
  }
  if (n == "mountaincar") return MountainCarExpert(MountainCarExpert::Config{noise, seed});
  fail<InvalidArgument>("make_scripted_policy", "environment", n,
                        "pendulum or mountaincar (locomotion tasks use ARS policies)");
}

}  // namespace synthrl
