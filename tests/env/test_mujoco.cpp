// MuJoCo locomotion tasks: sizes, masses (exact and legacy), reward terms, termination rules,
// action clipping, seeded resets, truncation and Ant's contact-force block.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "synthrl/env/episode_record.hpp"
#include "synthrl/env/mujoco/locomotion.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/env/rollout.hpp"

using namespace synthrl;

static_assert(PhysicsEnvironment<Hopper> && PhysicsEnvironment<HalfCheetah>);
static_assert(PhysicsEnvironment<Walker2d> && PhysicsEnvironment<Ant>);

namespace {
constexpr double kPi = std::numbers::pi;
// Masses from inertiafromgeom at density rho: exact capsule, and MuJoCo <= 2.1.0's cylinder of
// length 2*half + r.
double capsule_mass(double rho, double r, double half) {
  return rho * (kPi * r * r * 2 * half + 4.0 / 3.0 * kPi * r * r * r);
}
double legacy_mass(double rho, double r, double half) { return rho * kPi * r * r * (2 * half + r); }

template <class E>
E make(bool legacy) {
  LocomotionOptions o;
  o.legacy_mass = legacy;
  return E(o);
}
Vec<double> vec(std::initializer_list<double> v) {
  Vec<double> out(static_cast<Index>(v.size()));
  Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}
}  // namespace

TEST_CASE("Locomotion: observation, action and state sizes", "[env][mujoco]") {
  Hopper h;
  HalfCheetah c;
  Walker2d w;
  Ant a;
  CHECK(h.obs_dim() == 11);
  CHECK(h.act_dim() == 3);
  CHECK(c.obs_dim() == 17);
  CHECK(c.act_dim() == 6);
  CHECK(w.obs_dim() == 17);
  CHECK(w.act_dim() == 6);
  CHECK(a.obs_dim() == 111);
  CHECK(a.act_dim() == 8);
  CHECK(h.reset(0).size() == 11);
  CHECK(c.reset(0).size() == 17);
  CHECK(w.reset(0).size() == 17);
  CHECK(a.reset(0).size() == 111);
  CHECK(h.qpos().size() == 6);
  CHECK(h.qvel().size() == 6);
  CHECK(c.qpos().size() == 9);
  CHECK(w.qvel().size() == 9);
  CHECK(a.qpos().size() == 15);
  CHECK(a.qvel().size() == 14);
  CHECK(h.dt() == Approx(0.008));
  CHECK(c.dt() == Approx(0.05));
  CHECK(w.dt() == Approx(0.008));
  CHECK(a.dt() == Approx(0.05));
  CHECK(h.max_steps() == 1000);
  for (Index i = 0; i < 6; ++i) {
    CHECK(c.action_low()[i] == -1.0);
    CHECK(c.action_high()[i] == 1.0);
  }
}

TEST_CASE("Locomotion: body masses, exact (2.2.2) and legacy (mujoco-py)", "[env][mujoco]") {
  SECTION("hopper") {
    const Vec<double> exact = make<Hopper>(false).body_masses();
    const Vec<double> legacy = make<Hopper>(true).body_masses();
    REQUIRE(exact.size() == 5);
    // torso r 0.05 half 0.2, thigh r 0.05 half 0.225, leg r 0.04 half 0.25, foot r 0.06 half 0.195.
    const double r[4] = {0.05, 0.05, 0.04, 0.06}, hl[4] = {0.2, 0.225, 0.25, 0.195};
    for (int i = 0; i < 4; ++i) {
      CHECK(exact[i + 1] == Approx(capsule_mass(1000, r[i], hl[i])).epsilon(1e-12));
      CHECK(legacy[i + 1] == Approx(legacy_mass(1000, r[i], hl[i])).epsilon(1e-12));
    }
    // The values printed from mujoco-py.
    const double printed[4] = {3.53429174, 3.92699082, 2.71433605, 5.0893801};
    for (int i = 0; i < 4; ++i) CHECK(legacy[i + 1] == Approx(printed[i]).margin(5e-9));
    CHECK(exact.sum() == Approx(15.820).margin(5e-4));
    CHECK(legacy.sum() == Approx(15.265).margin(5e-4));
  }
  SECTION("halfcheetah") {
    const Vec<double> exact = make<HalfCheetah>(false).body_masses();
    const Vec<double> legacy = make<HalfCheetah>(true).body_masses();
    REQUIRE(legacy.size() == 8);
    const double printed[7] = {6.36031332, 1.53524804, 1.58093995, 1.0691906,
                               1.42558747, 1.17885117, 0.84986945};
    for (int i = 0; i < 7; ++i) CHECK(legacy[i + 1] == Approx(printed[i]).margin(5e-9));
    CHECK(exact.sum() == Approx(14.0).epsilon(1e-12));
    CHECK(legacy.sum() == Approx(14.0).epsilon(1e-12));
    CHECK(exact[1] == Approx(6.250).margin(5e-4));
    CHECK(exact[7] == Approx(0.885).margin(5e-4));
  }
  SECTION("walker2d and ant totals") {
    CHECK(make<Walker2d>(false).body_masses().sum() == Approx(23.677).margin(5e-4));
    CHECK(make<Walker2d>(true).body_masses().sum() == Approx(22.698).margin(5e-4));
    const Vec<double> ant = make<Ant>(false).body_masses();
    CHECK(ant.sum() == Approx(0.9109).margin(5e-5));
    CHECK(make<Ant>(true).body_masses().sum() == Approx(0.8787).margin(5e-5));
    // Torso sphere r 0.25 at density 5 is the same in both modes.
    CHECK(ant[1] == Approx(5 * 4.0 / 3.0 * kPi * 0.25 * 0.25 * 0.25).epsilon(1e-12));
    CHECK(make<Ant>(true).body_masses()[1] == ant[1]);
  }
}

TEST_CASE("Locomotion: reward terms follow the gym formulas", "[env][mujoco]") {
  const Vec<double> act = vec({0.3, -0.7, 0.5, 0.2, -0.1, 0.9});
  SECTION("halfcheetah: fwd - 0.1 sum a^2") {
    HalfCheetah env;
    env.reset(1);
    const double x0 = env.qpos()[0];
    const StepResult r = env.step(as_span(act));
    const double fwd = (env.qpos()[0] - x0) / 0.05;
    CHECK(r.reward == Approx(fwd - 0.1 * act.squaredNorm()).epsilon(1e-12));
    CHECK(r.obs.head(8) == env.qpos().tail(8));
    CHECK(r.obs.tail(9) == env.qvel());
  }
  SECTION("hopper: fwd + 1 - 1e-3 sum a^2, clipped velocities in obs") {
    Hopper env;
    Vec<double> qv = Vec<double>::Zero(6);
    qv[3] = 25.0;                       // above the ±10 observation clip
    const Vec<double> q0 = env.qpos();  // qpos0 of a fresh env
    const Vec<double> o = env.set_state(as_span(q0), as_span(qv));
    CHECK(o[5 + 3] == 10.0);
    const double x0 = env.qpos()[0];
    const Vec<double> a = act.head(3);
    const StepResult r = env.step(as_span(a));
    CHECK(r.reward ==
          Approx((env.qpos()[0] - x0) / 0.008 + 1.0 - 1e-3 * a.squaredNorm()).epsilon(1e-12));
  }
  SECTION("walker2d: fwd + 1 - 1e-3 sum a^2") {
    Walker2d env;
    env.reset(2);
    const double x0 = env.qpos()[0];
    const StepResult r = env.step(as_span(act));
    CHECK(r.reward ==
          Approx((env.qpos()[0] - x0) / 0.008 + 1.0 - 1e-3 * act.squaredNorm()).epsilon(1e-12));
  }
  SECTION("ant: torso xpos progress - 0.5 sum a^2 + 1, contact block zero") {
    Ant env;
    env.reset(3);
    const Vec<double> a = vec({0.1, 0.2, -0.3, 0.4, -0.5, 0.6, -0.7, 0.8});
    double x0 = env.data()->xpos[3];
    StepResult r;
    for (int t = 0; t < 20; ++t) {
      x0 = env.data()->xpos[3];
      r = env.step(as_span(a));
      REQUIRE_FALSE(r.terminated);
    }
    CHECK(r.reward ==
          Approx((env.data()->xpos[3] - x0) / 0.05 - 0.5 * a.squaredNorm() + 1.0).epsilon(1e-12));
    // The torso xpos trails qpos by one physics step.
    CHECK(env.data()->xpos[3] != env.qpos()[0]);
    CHECK(env.data()->ncon > 0);
    CHECK(r.obs.tail(84).cwiseAbs().maxCoeff() == 0.0);
    CHECK(r.obs.head(13) == env.qpos().tail(13));
  }
}

TEST_CASE("Locomotion: actions are clipped to [-1, 1] before use", "[env][mujoco]") {
  Hopper a, b;
  a.reset(4);
  b.reset(4);
  const Vec<double> big = vec({5.0, -3.0, 0.5}), clipped = vec({1.0, -1.0, 0.5});
  const StepResult ra = a.step(as_span(big));
  const StepResult rb = b.step(as_span(clipped));
  CHECK(ra.reward == rb.reward);
  CHECK(ra.obs == rb.obs);
}

TEST_CASE("Locomotion: termination rules", "[env][mujoco]") {
  const Vec<double> zero3 = Vec<double>::Zero(3), zero6 = Vec<double>::Zero(6);
  SECTION("hopper: z > 0.7 and |angle| < 0.2") {
    Hopper env;
    Vec<double> q = env.qpos();
    Vec<double> v = Vec<double>::Zero(6);
    env.set_state(as_span(q), as_span(v));
    StepResult r = env.step(as_span(zero3));
    CHECK_FALSE(r.terminated);
    CHECK(r.reward == Approx(1.0).margin(0.5));  // healthy bonus, little motion
    q[1] = 0.5;                                  // torso too low
    env.set_state(as_span(q), as_span(v));
    r = env.step(as_span(zero3));
    CHECK(r.terminated);
    CHECK(r.reward > 0.0);  // the healthy bonus is still paid on the terminating step
    CHECK_THROWS_AS(env.step(as_span(zero3)), LogicError);
    q[1] = 1.25;
    q[2] = 0.3;  // tilted
    env.set_state(as_span(q), as_span(v));
    CHECK(env.step(as_span(zero3)).terminated);
  }
  SECTION("walker2d: 0.8 < z < 2 and -1 < angle < 1") {
    Walker2d env;
    Vec<double> q = env.qpos();
    const Vec<double> v = Vec<double>::Zero(9);
    env.set_state(as_span(q), as_span(v));
    CHECK_FALSE(env.step(as_span(zero6)).terminated);
    q[1] = 2.5;
    env.set_state(as_span(q), as_span(v));
    CHECK(env.step(as_span(zero6)).terminated);
    q[1] = 1.25;
    q[2] = -1.2;
    env.set_state(as_span(q), as_span(v));
    CHECK(env.step(as_span(zero6)).terminated);
  }
  SECTION("ant: 0.2 <= z <= 1") {
    Ant env;
    Vec<double> q = env.qpos();
    const Vec<double> v = Vec<double>::Zero(14), a = Vec<double>::Zero(8);
    env.set_state(as_span(q), as_span(v));
    CHECK_FALSE(env.step(as_span(a)).terminated);
    q[2] = 1.5;
    env.set_state(as_span(q), as_span(v));
    CHECK(env.step(as_span(a)).terminated);
  }
  SECTION("halfcheetah: never terminates, truncates at 1000 steps") {
    HalfCheetah env;
    env.reset(0);
    Index n = 0;
    StepResult r;
    do {
      r = env.step(as_span(zero6));
      ++n;
      REQUIRE_FALSE(r.terminated);
    } while (!r.done());
    CHECK(r.truncated);
    CHECK(n == 1000);
  }
}

TEST_CASE("Locomotion: seeded reset noise and deterministic stepping", "[env][mujoco]") {
  Hopper a, b;
  const Vec<double> q0 = a.qpos();  // qpos0 before any reset
  CHECK(a.reset(42) == b.reset(42));
  CHECK(a.reset(42) != a.reset(43));
  for (std::uint64_t s = 0; s < 20; ++s) {
    a.reset(s);
    CHECK((a.qpos() - q0).cwiseAbs().maxCoeff() <= 0.005);
    CHECK(a.qvel().cwiseAbs().maxCoeff() <= 0.005);
  }
  HalfCheetah c1, c2;
  c1.reset(5);
  CHECK(c1.qpos().cwiseAbs().maxCoeff() <= 0.1);
  CHECK(c1.qvel().cwiseAbs().maxCoeff() > 0.0);
  UniformPolicy p1 = UniformPolicy::for_env(c1, 7), p2 = UniformPolicy::for_env(c2, 7);
  const auto r1 = run_episodes(c1, p1, 2, 9);
  const auto r2 = run_episodes(c2, p2, 2, 9);
  CHECK(r1[0].ret == r2[0].ret);
  CHECK(r1[1].ret == r2[1].ret);
  CHECK(r1[0].ret != r1[1].ret);
  CHECK(c1.qpos() == c2.qpos());
}

TEST_CASE("Locomotion: registry builds MuJoCo tasks; bad MJCF is a DataError", "[env][mujoco]") {
  AnyEnv env = make_env("walker2d-medium-v2", EnvOptions{true});
  CHECK(env.obs_dim() == 17);
  Walker2d direct(LocomotionOptions{true, 1000});
  CHECK(env.reset(3) == direct.reset(3));
  CHECK(env.qpos() == direct.qpos());
  CHECK_THROWS_AS(
      mujoco::load_model_from_string(
          "<mujoco><worldbody><body><geom type=\"nosuch\"/></body></worldbody></mujoco>"),
      DataError);
}

TEST_CASE("EpisodeRecorder: timeout wins over terminal on the last step (D4RL)", "[env][mujoco]") {
  Hopper env(LocomotionOptions{false, 1});
  Vec<double> q = env.qpos();
  q[1] = 0.5;  // falls at once
  const Vec<double> obs = env.set_state(as_span(q), as_span(Vec<double>::Zero(6).eval()));
  EpisodeRecorder rec;
  rec.begin(env, obs);
  const Vec<double> a = Vec<double>::Zero(3);
  const StepResult r = env.step(as_span(a));
  REQUIRE(r.terminated);
  REQUIRE(r.truncated);
  rec.record(env, a, r);
  const EpisodeRecord e = rec.finish();
  REQUIRE(e.length() == 1);
  CHECK(e.timeouts[0] == 1);
  CHECK(e.terminals[0] == 0);
  CHECK(e.qpos.row(0) == q.transpose());
  CHECK(e.next_observations.row(0) == r.obs.transpose());
}
