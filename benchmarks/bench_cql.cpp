// Speed of one full SAC+CQL update (REFERENCE.md section 6.1) and of one forward-dynamics
// pre-training update (section 5) at the paper's configuration: obs 17, act 6, 2x256 critics
// and actor, batch 256, cql_n_actions 3. Args: {threads, hidden}.
// Items processed = updates, so "items_per_second" is updates/s. PyTorch reference: 17.6/s.
// Measured on a 2-core Xeon VM (AVX-512), native build, --benchmark_repetitions=3, runs between
// 07:13 and 08:34 UTC; the machine's speed drifts by up to 1.5x from minute to minute (see
// benchmarks/README.md):
//   BM_CqlUpdate_Step/1/256        21.0-22.1 ms (45-48 updates/s); loaded minutes 22-34 ms
//   BM_CqlUpdate_Step/2/256        10.9-11.5 ms (87-92 updates/s = 4.9-5.2x the 17.6/s reference;
//                                  target >= 53) at 08:32; 13.6-17.9 ms (56-74/s) in loaded
//                                  minutes before the lanes spun 2 ms. Same run as PyTorch with
//                                  OpenBLAS (scripts/bench-vs-torch, 08:34): 86.2 vs 25.7/s = 3.35x
//   BM_ForwardDynamics_Step/1/256  2.00-2.06 ms (485-501/s)
//   BM_ForwardDynamics_Step/2/256  1.00-1.04 ms (963-1003/s: 100k pre-training updates in
//                                  100-104 s; target 120 s) at 08:32; 1.18-1.47 ms in loaded
//                                  minutes. Same run as PyTorch with OpenBLAS: 933 vs 299/s = 3.1x
// Products run synthrl's AVX-512 kernel (nn/detail/sgemm_avx512.hpp) with bias+ReLU, the ReLU
// gate and the bias-gradient sums fused into their stores; the critics walk 256-row blocks
// through all layers (detail/relu_mlp.hpp); the optimiser steps run on both lanes, the actor at
// s' beside the actor at s, the actor backward beside the Q step. Two lanes give 1.84-1.95x
// (CQL) and 1.95-2.0x (forward dynamics) in quiet minutes, 1.45-1.75x in loaded ones (then two
// independent one-thread CQL processes side by side also run 16-20% slower than one alone).
#include <benchmark/benchmark.h>

#include <vector>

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

void BM_CqlUpdate_Step(benchmark::State& state) {
  const CqlConfig cfg = paper_config(static_cast<int>(state.range(0)), state.range(1));
  Rng rng(0);
  CqlLearner<float> L(cfg, rng);
  L.set_q_max(100.0);
  CqlBatch<float> b;
  b.resize(cfg.batch, cfg.obs_dim, cfg.act_dim);
  rng.fill_normal(b.obs, 0.0, 1.0);
  rng.fill_normal(b.next_obs, 0.0, 1.0);
  rng.fill_uniform(b.act, -0.999, 0.999);
  for (Index i = 0; i < cfg.batch; ++i) {
    b.rew(i) = static_cast<float>(rng.uniform());
    b.done(i) = 0;
  }
  CqlNoise<float> nz;
  nz.resize(cfg.batch, cfg.act_dim, cfg.cql_n_actions);
  for (int k = 0; k < 3; ++k) {  // warm up: buffers sized
    nz.draw(rng);
    L.update(b, nz);
  }
  for (auto _ : state) {
    nz.draw(rng);  // part of a real update
    const CqlStats st = L.update(b, nz);
    benchmark::DoNotOptimize(st.qf1_loss);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CqlUpdate_Step)->Args({1, 256})->Args({2, 256})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ForwardDynamics_Step(benchmark::State& state) {
  const CqlConfig cfg = paper_config(static_cast<int>(state.range(0)), state.range(1));
  Rng rng(0);
  CqlLearner<float> L(cfg, rng);
  const Index N = 100000, S = 100, A = 100;
  std::vector<std::int32_t> s(N), a(N), s2(N);
  for (Index i = 0; i < N; ++i) {
    s[i] = static_cast<std::int32_t>(rng.below(S));
    a[i] = static_cast<std::int32_t>(rng.below(A));
    s2[i] = static_cast<std::int32_t>(rng.below(S));
  }
  Mat<float> st(S, cfg.obs_dim), at(A, cfg.act_dim);
  rng.fill_uniform(st, -1.0, 1.0);
  rng.fill_uniform(at, -1.0, 1.0);
  ForwardDynamicsConfig pc;
  pc.threads = cfg.threads;
  ForwardDynamicsPretrainer<float> pre(L.critic(0), L.critic(1), L.q_optimizer(),
                                       {s, a, s2, &st, &at}, pc);
  for (int k = 0; k < 3; ++k) pre.step();
  for (auto _ : state) benchmark::DoNotOptimize(pre.step());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ForwardDynamics_Step)->Args({1, 256})->Args({2, 256})->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
