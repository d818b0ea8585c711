// Environment steps per second for every task, against the bare physics (`frame_skip` ×
// mj_step on the same model, no observation/reward work) as the baseline of the same run.
//   bench_env --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include "synthrl/env/mountain_car.hpp"
#include "synthrl/env/pendulum.hpp"
#include "synthrl/env/policy.hpp"
#ifdef SYNTHRL_HAVE_MUJOCO
#include "synthrl/env/mujoco/locomotion.hpp"
#endif

namespace {
using namespace synthrl;

template <class E>
void BM_Env_Step(benchmark::State& state) {
  E env;
  UniformPolicy pol = UniformPolicy::for_env(env, 1);
  std::uint64_t episode = 0;
  env.reset(episode);
  const Vec<double> a = pol(Vec<double>());
  for (auto _ : state) {
    StepResult r = env.step(as_span(a));
    benchmark::DoNotOptimize(r.reward);
    if (r.done()) env.reset(++episode);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Env_Step<Pendulum>);
BENCHMARK(BM_Env_Step<MountainCar>);

#ifdef SYNTHRL_HAVE_MUJOCO
// Bare physics: the env's own model and data, ctrl fixed, frame_skip mj_step calls per item.
template <class E>
void BM_MjStep_Baseline(benchmark::State& state) {
  E env;
  UniformPolicy pol = UniformPolicy::for_env(env, 1);
  env.reset(0);
  const Vec<double> a = pol(Vec<double>());
  const mjModel* m = env.model();
  mjData* d = env.data();
  for (int i = 0; i < m->nu; ++i) d->ctrl[i] = a[i];
  std::uint64_t episode = 0;
  for (auto _ : state) {
    for (int k = 0; k < env.frame_skip(); ++k) mj_step(m, d);
    benchmark::DoNotOptimize(d->qpos[0]);
    if (!std::isfinite(d->qpos[0]) || d->time > 1000 * env.dt()) {
      env.reset(++episode);
      for (int i = 0; i < m->nu; ++i) d->ctrl[i] = a[i];
    }
  }
  state.SetItemsProcessed(state.iterations());
}
// Env steps include the resets after falls, as in data collection.
BENCHMARK(BM_Env_Step<HalfCheetah>);
BENCHMARK(BM_MjStep_Baseline<HalfCheetah>);
BENCHMARK(BM_Env_Step<Hopper>);
BENCHMARK(BM_MjStep_Baseline<Hopper>);
BENCHMARK(BM_Env_Step<Walker2d>);
BENCHMARK(BM_MjStep_Baseline<Walker2d>);
BENCHMARK(BM_Env_Step<Ant>);
BENCHMARK(BM_MjStep_Baseline<Ant>);
#endif
}  // namespace
