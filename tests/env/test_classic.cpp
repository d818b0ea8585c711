// Classic-control tasks: Gymnasium dynamics against NumPy golden trajectories, reward terms,
// termination/truncation, seeded resets, scripted experts, and the name registry.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "csv_rows.hpp"
#include "synthrl/env/mountain_car.hpp"
#include "synthrl/env/pendulum.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/env/rollout.hpp"

using namespace synthrl;

static_assert(PhysicsEnvironment<Pendulum>);
static_assert(PhysicsEnvironment<MountainCar>);
static_assert(PhysicsEnvironment<AnyEnv>);
static_assert(Policy<PendulumExpert> && Policy<MountainCarExpert> && Policy<UniformPolicy>);
static_assert(Policy<AnyPolicy>);

namespace {
double step1(Environment auto& env, double a, StepResult* out = nullptr) {
  const double act[1] = {a};
  StepResult r = env.step(std::span<const double>(act, 1));
  if (out) *out = r;
  return r.reward;
}
}  // namespace

TEST_CASE("Pendulum: matches the NumPy Gymnasium trajectories", "[env]") {
  const auto rows =
      read_golden_csv(std::string(SYNTHRL_TEST_DATA_DIR) + "/env/pendulum_golden.csv");
  REQUIRE(rows.size() > 200);
  Pendulum env;
  double episode = -1;
  double worst = 0;
  for (const auto& r : rows) {
    if (r[0] != episode) {
      episode = r[0];
      env.set_state(r[2], r[3]);
    }
    REQUIRE(env.theta() == Approx(r[2]).epsilon(1e-13));
    StepResult s;
    const double rew = step1(env, r[4], &s);
    worst = std::max({worst, std::abs(rew - r[5]), std::abs(env.theta() - r[7]),
                      std::abs(env.theta_dot() - r[8])});
    CHECK_FALSE(s.terminated);
    CHECK(s.obs[0] == Approx(std::cos(r[7])).margin(1e-12));
    CHECK(s.obs[1] == Approx(std::sin(r[7])).margin(1e-12));
    CHECK(s.obs[2] == Approx(r[8]).margin(1e-12));
  }
  CHECK(worst < 1e-9);
}

TEST_CASE("Pendulum: reward terms, torque and speed clipping, angle wrap", "[env]") {
  Pendulum env;
  // Upright at rest with zero torque: zero cost, stays put.
  env.set_state(0.0, 0.0);
  CHECK(step1(env, 0.0) == 0.0);
  // Cost uses the clipped torque: u = 5 -> 2, cost includes 0.001 * 4.
  env.set_state(0.0, 0.0);
  CHECK(step1(env, 5.0) == Approx(-0.004).epsilon(1e-14));
  // θ = 2π + 0.5 costs like θ = 0.5.
  env.set_state(2 * std::numbers::pi + 0.5, 1.0);
  CHECK(step1(env, 0.0) == Approx(-(0.25 + 0.1)).epsilon(1e-12));
  CHECK(Pendulum::angle_normalize(-3 * std::numbers::pi + 0.1) == Approx(-std::numbers::pi + 0.1));
  // Speed clip at 8.
  env.set_state(std::numbers::pi / 2, 7.99);
  step1(env, 2.0);
  CHECK(env.theta_dot() == 8.0);
}

TEST_CASE("Pendulum: truncates at 200 steps, never terminates, rejects bad calls", "[env]") {
  Pendulum env;
  const double a[1] = {0.0};
  CHECK_THROWS_AS(env.step(std::span<const double>(a, 1)), LogicError);
  env.reset(3);
  for (int t = 0; t < 199; ++t) {
    StepResult r = env.step(std::span<const double>(a, 1));
    REQUIRE_FALSE(r.done());
  }
  StepResult last = env.step(std::span<const double>(a, 1));
  CHECK(last.truncated);
  CHECK_FALSE(last.terminated);
  CHECK_THROWS_AS(env.step(std::span<const double>(a, 1)), LogicError);
  env.reset(3);
  const double two[2] = {0.0, 0.0};
  CHECK_THROWS_AS(env.step(std::span<const double>(two, 2)), InvalidArgument);
  const double nan[1] = {std::nan("")};
  CHECK_THROWS_AS(env.step(std::span<const double>(nan, 1)), InvalidArgument);
}

TEST_CASE("Pendulum: seeded resets are reproducible and cover the reset box", "[env]") {
  Pendulum a, b;
  CHECK(a.reset(7) == b.reset(7));
  CHECK(a.reset(7) != a.reset(8));
  double lo = 10, hi = -10, vlo = 10, vhi = -10;
  for (std::uint64_t s = 0; s < 500; ++s) {
    a.reset(s);
    lo = std::min(lo, a.theta());
    hi = std::max(hi, a.theta());
    vlo = std::min(vlo, a.theta_dot());
    vhi = std::max(vhi, a.theta_dot());
  }
  CHECK(lo >= -std::numbers::pi);
  CHECK(hi <= std::numbers::pi);
  CHECK(lo < -3.0);
  CHECK(hi > 3.0);
  CHECK(vlo >= -1.0);
  CHECK(vhi <= 1.0);
  CHECK(vlo < -0.95);
  CHECK(vhi > 0.95);
}

TEST_CASE("MountainCar: matches the NumPy Gymnasium trajectories (float32 state)", "[env]") {
  const auto rows =
      read_golden_csv(std::string(SYNTHRL_TEST_DATA_DIR) + "/env/mountaincar_golden.csv");
  REQUIRE(rows.size() > 150);
  MountainCar env;
  double episode = -1;
  int terminations = 0;
  for (const auto& r : rows) {
    if (r[0] != episode) {
      episode = r[0];
      env.set_state(r[2], r[3]);
    }
    StepResult s;
    const double rew = step1(env, r[4], &s);
    REQUIRE(rew == Approx(r[5]).epsilon(1e-12));
    REQUIRE(s.terminated == (r[6] != 0));
    // float32 states: must match exactly.
    REQUIRE(s.obs[0] == r[7]);
    REQUIRE(s.obs[1] == r[8]);
    terminations += s.terminated ? 1 : 0;
  }
  CHECK(terminations == 2);
}

TEST_CASE("MountainCar: goal bonus, left wall, unclipped action cost, 999-step limit", "[env]") {
  MountainCar env;
  StepResult r;
  env.set_state(0.449, 0.06);
  CHECK(step1(env, 0.5, &r) == Approx(100.0 - 0.025));
  CHECK(r.terminated);
  env.set_state(-1.19, -0.05);
  step1(env, -1.0, &r);
  CHECK(r.obs[0] == static_cast<float>(-1.2));
  CHECK(r.obs[1] == 0.0);
  env.set_state(-0.5, 0.0);
  CHECK(step1(env, 2.0) == Approx(-0.4));  // cost of the raw action, force clipped to 1
  env.reset(1);
  const double a[1] = {0.0};
  Index n = 0;
  for (;;) {
    ++n;
    StepResult s = env.step(std::span<const double>(a, 1));
    if (s.done()) {
      CHECK(s.truncated);
      CHECK_FALSE(s.terminated);
      break;
    }
  }
  CHECK(n == 999);
}

TEST_CASE("MountainCar: seeded reset in U(-0.6, -0.4) with zero velocity", "[env]") {
  MountainCar a, b;
  CHECK(a.reset(11) == b.reset(11));
  for (std::uint64_t s = 0; s < 200; ++s) {
    const Vec<double> o = a.reset(s);
    REQUIRE(o[0] >= -0.6);
    REQUIRE(o[0] <= -0.4);
    REQUIRE(o[1] == 0.0);
  }
}

TEST_CASE("Scripted experts: returns near the documented levels", "[env]") {
  Pendulum p;
  UniformPolicy rnd = UniformPolicy::for_env(p, 1);
  PendulumExpert expert;
  PendulumExpert noisy(PendulumExpert::Config{1.0, 10.0, 3.0, 0.8, 1.0, 5});
  const double r_rand = mean_return(run_episodes(p, rnd, 100, 0));
  const double r_exp = mean_return(run_episodes(p, expert, 100, 0));
  const double r_noisy = mean_return(run_episodes(p, noisy, 100, 0));
  CHECK(r_rand == Approx(-1230).margin(80));
  CHECK(r_exp == Approx(-150).margin(15));
  CHECK(r_noisy < r_exp);
  CHECK(r_noisy > -220);

  MountainCar m;
  UniformPolicy mrnd = UniformPolicy::for_env(m, 2);
  MountainCarExpert mexp;
  const auto eps = run_episodes(m, mexp, 100, 0);
  double len = 0;
  for (const auto& e : eps) {
    CHECK(e.terminated);
    len += static_cast<double>(e.length);
  }
  CHECK(mean_return(eps) == Approx(89.3).margin(1.0));
  CHECK(len / 100 == Approx(106.5).margin(3));
  CHECK(mean_return(run_episodes(m, mrnd, 30, 0)) == Approx(-33.1).margin(2.0));
}

TEST_CASE("Scripted experts: the same seed gives the same noisy actions", "[env]") {
  PendulumExpert::Config c;
  c.noise = 0.5;
  c.seed = 9;
  PendulumExpert a(c), b(c);
  Pendulum e1, e2;
  const auto r1 = run_episodes(e1, a, 3, 4);
  const auto r2 = run_episodes(e2, b, 3, 4);
  for (std::size_t i = 0; i < r1.size(); ++i) CHECK(r1[i].ret == r2[i].ret);
  c.noise = -1;
  CHECK_THROWS_AS(PendulumExpert(c), InvalidArgument);
}

TEST_CASE("Registry: names, gym ids and dataset names resolve", "[env]") {
  CHECK(resolve_env_name("hopper-medium-replay-v2") == "hopper");
  CHECK(resolve_env_name("HalfCheetah-v3") == "halfcheetah");
  CHECK(resolve_env_name("half_cheetah") == "halfcheetah");
  CHECK(resolve_env_name("walker2d-expert-v2") == "walker2d");
  CHECK(resolve_env_name("ant-medium-expert-v2") == "ant");
  CHECK(resolve_env_name("Pendulum-v1") == "pendulum");
  CHECK(resolve_env_name("MountainCarContinuous-v0") == "mountaincar");
  CHECK_THROWS_AS(resolve_env_name("antmaze-umaze-v2"), InvalidArgument);
  CHECK_THROWS_AS(resolve_env_name("cartpole"), InvalidArgument);

  const auto all = list_envs();
  REQUIRE(all.size() == 6);
  const EnvInfo h = env_info("hopper");
  CHECK(h.obs_dim == 11);
  CHECK(h.act_dim == 3);
  CHECK(h.max_steps == 1000);
  CHECK(h.ref_min == -20.272305);
  CHECK(h.ref_max == 3234.3);
  CHECK(env_info("ant").obs_dim == 111);

  AnyEnv env = make_env("pendulum");
  CHECK(env.obs_dim() == 3);
  CHECK(env.info().max_steps == 200);
  CHECK(env.max_steps() == 200);
  Pendulum direct;
  CHECK(env.reset(5) == direct.reset(5));
  const double a[1] = {1.5};
  CHECK(env.step(std::span<const double>(a, 1)).reward ==
        direct.step(std::span<const double>(a, 1)).reward);
  CHECK(env.qpos()[0] == direct.qpos()[0]);

  AnyPolicy sp = make_scripted_policy("mountaincar", 0.0, 0);
  AnyEnv mc = make_env("MountainCarContinuous-v0");
  CHECK(run_episode(mc, sp, 0).terminated);
  CHECK_THROWS_AS(make_scripted_policy("hopper", 0.0, 0), InvalidArgument);
  if (!kHaveMujoco) CHECK_THROWS_AS(make_env("hopper"), InvalidArgument);
}
