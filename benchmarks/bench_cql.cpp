// Speed of one full SAC+CQL update (docs/reference.md section 6.1) and of one forward-dynamics
// pre-training update (section 5) at the paper's configuration: obs 17, act 6, 2x256 critics
// and actor, batch 256, cql_n_actions 3. Args: {threads, hidden}.
// Items processed = updates, so "items_per_second" is updates/s. PyTorch reference: 17.6/s.
// Measured on a 2-core AMD EPYC VM (Zen 5, AVX-512, FMA peak 205-209 GFLOP/s per core), native
// build, --benchmark_repetitions=3, 2026-12-17 06:43-06:46 UTC; the machine's speed drifts
// from minute to minute (see benchmarks/README.md):
//   BM_CqlUpdate_Step/1/256        16.8-17.1 ms (58-59 updates/s)
//   BM_CqlUpdate_Step/2/256        10.5-11.0 ms (91-96 updates/s = 5.2-5.4x the 17.6/s
//                                  reference; target >= 53); 9.0 ms (111/s) a minute earlier in
//                                  scripts/bench-vs-torch, where PyTorch with OpenBLAS (its best
//                                  setting, one thread) ran 23.4/s: 4.76x in the same run
//   BM_ForwardDynamics_Step/1/256  1.88-2.08 ms (481-531/s)
//   BM_ForwardDynamics_Step/2/256  0.90-0.97 ms (1028-1108/s: 100k pre-training updates in
//                                  90-97 s; target 120 s). Same run as PyTorch: 1261 vs 285/s
//                                  = 4.4x
//   BM_CqlUpdate_LaneSpeedup, BM_ForwardDynamics_LaneSpeedup: one-lane, two-lane and paired
//   one-lane copies in one run (lane_speedup.hpp); counters speedup (target >= 1.7), ceiling (two
//   independent copies on the two cores) and of_ceiling. At 09:48 UTC: CQL 1.89-1.94 (ceiling
//   1.90-1.97), forward dynamics 1.81-1.98 (ceiling 1.88-1.98); at 09:58 the /1 and /2 cases ran
//   CQL in 15.2 and 8.03 ms (124/s, 1.89x), forward dynamics in 1349 and 704 us (1421/s).
// Products run synthrl's AVX-512 kernel (nn/detail/sgemm_avx512.hpp) with bias+ReLU, the ReLU
// gate and the bias-gradient sums fused into their stores; the critics walk 256-row blocks
// through all layers (nn/fused_mlp.hpp; 128-row blocks measured 1.0-1.2x slower); the
// optimiser steps run on both lanes, the actor at s' beside the actor at s, the actor's weight
// gradients beside its input-side products; a lane done with its critic takes row blocks and
// weight gradients of the other's (core/detail/lane_help.hpp: uneven vCPUs cost less).
// Before that lane sharing, separate processes alternated gave 1.69-1.89x (1.56x in the loaded
// minute above), and the LaneSpeedup case 1.77-1.94 against 1.82-1.95 after it (medians of
// three, alternated builds).
// Before the kernel's k loop became its own function (GCC had spilled a B register beside the
// fused epilogues, one extra load per FMA) the CQL update took 23.3 ms on one thread and 12.2
// ms on two, the forward-dynamics step 2.13 and 1.10 ms, in the same minutes on this machine.
#include <benchmark/benchmark.h>

#include <optional>
#include <vector>

#include "fma_peak.hpp"
#include "lane_speedup.hpp"
#include "synthrl/algo/cql/learner.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"

using namespace synthrl;

namespace {

CqlConfig paper_config(int threads, Index hidden) {
  CqlConfig c;
  c.obs_dim = 17;
  c.act_dim = 6;
  c.critic_hidden = c.actor_hidden = {hidden, hidden};
  c.threads = threads;
  return c;
}

// One learner with its fixed minibatch; step() draws the update's noise and updates.
struct CqlUpdateCase {
  explicit CqlUpdateCase(const CqlConfig& cfg) : rng(0), learner(cfg, rng) {
    learner.set_q_max(100.0);
    batch.resize(cfg.batch, cfg.obs_dim, cfg.act_dim);
    rng.fill_normal(batch.obs, 0.0, 1.0);
    rng.fill_normal(batch.next_obs, 0.0, 1.0);
    rng.fill_uniform(batch.act, -0.999, 0.999);
    for (Index i = 0; i < cfg.batch; ++i) {
      batch.rew(i) = static_cast<float>(rng.uniform());
      batch.done(i) = 0;
    }
    noise.resize(cfg.batch, cfg.act_dim, cfg.cql_n_actions);
    for (int k = 0; k < 3; ++k) step();  // warm up: buffers sized
  }
  double step() {
    noise.draw(rng);  // part of a real update
    return learner.update(batch, noise).qf1_loss;
  }
  Rng rng;
  CqlLearner<float> learner;
  CqlBatch<float> batch;
  CqlNoise<float> noise;
};

template <class T>
bool same_learners(CqlLearner<T>& a, CqlLearner<T>& b) {
  return bench::same_params<T>(a.critic(0), b.critic(0)) &&
         bench::same_params<T>(a.critic(1), b.critic(1)) &&
         bench::same_params<T>(a.actor(), b.actor()) &&
         bench::same_params<T>(a.log_alpha(), b.log_alpha());
}

void BM_CqlUpdate_Step(benchmark::State& state) {
  CqlUpdateCase c(paper_config(static_cast<int>(state.range(0)), state.range(1)));
  for (auto _ : state) benchmark::DoNotOptimize(c.step());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CqlUpdate_Step)
    ->Args({1, 256})
    ->Args({2, 256})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Forward-dynamics pre-training of a learner's critics on a synthetic MDP's 100k transitions.
struct ForwardDynamicsCase {
  static constexpr Index N = 100000, S = 100, A = 100;
  explicit ForwardDynamicsCase(const CqlConfig& cfg)
      : rng(0), learner(cfg, rng), s(N), a(N), s2(N), st(S, cfg.obs_dim), at(A, cfg.act_dim) {
    for (Index i = 0; i < N; ++i) {
      s[i] = static_cast<std::int32_t>(rng.below(S));
      a[i] = static_cast<std::int32_t>(rng.below(A));
      s2[i] = static_cast<std::int32_t>(rng.below(S));
    }
    rng.fill_uniform(st, -1.0, 1.0);
    rng.fill_uniform(at, -1.0, 1.0);
    ForwardDynamicsConfig pc;
    pc.threads = cfg.threads;
    pre.emplace(learner.critic(0), learner.critic(1), learner.q_optimizer(),
                IndexedTransitions{s, a, s2, &st, &at}, pc);
    for (int k = 0; k < 3; ++k) step();
  }
  double step() { return pre->step(); }
  Rng rng;
  CqlLearner<float> learner;
  std::vector<std::int32_t> s, a, s2;
  Mat<float> st, at;
  std::optional<ForwardDynamicsPretrainer<float>> pre;
};

void BM_ForwardDynamics_Step(benchmark::State& state) {
  ForwardDynamicsCase c(paper_config(static_cast<int>(state.range(0)), state.range(1)));
  for (auto _ : state) benchmark::DoNotOptimize(c.step());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ForwardDynamics_Step)
    ->Args({1, 256})
    ->Args({2, 256})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// One- and two-lane copies and a pair of one-lane copies in one run (lane_speedup.hpp):
// counters speedup, ceiling and of_ceiling.
void BM_CqlUpdate_LaneSpeedup(benchmark::State& state) {
  bench::set_threads(state, 1);  // the one-lane copy: Eigen's own products on one thread too
  CqlUpdateCase one(paper_config(1, 256)), other(paper_config(1, 256)), two(paper_config(2, 256));
  bench::lane_speedup(
      state, 8, [&] { benchmark::DoNotOptimize(one.step()); },
      [&] { benchmark::DoNotOptimize(other.step()); },
      [&] { benchmark::DoNotOptimize(two.step()); },
      [&] { return same_learners(other.learner, two.learner); });
}
BENCHMARK(BM_CqlUpdate_LaneSpeedup)->Iterations(10)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ForwardDynamics_LaneSpeedup(benchmark::State& state) {
  bench::set_threads(state, 1);
  ForwardDynamicsCase one(paper_config(1, 256)), other(paper_config(1, 256)),
      two(paper_config(2, 256));
  bench::lane_speedup(
      state, 50, [&] { benchmark::DoNotOptimize(one.step()); },
      [&] { benchmark::DoNotOptimize(other.step()); },
      [&] { benchmark::DoNotOptimize(two.step()); },
      [&] { return same_learners(other.learner, two.learner); });
}
BENCHMARK(BM_ForwardDynamics_LaneSpeedup)
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
