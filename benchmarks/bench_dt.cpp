// Decision Transformer and GPT pre-training updates at the paper's sizes (float):
//   BM_DtUpdate_Step/B/K/C/threads      one DtTrainer step (sample, forward, masked MSE,
//                                       backward, clip, AdamW) with 3 layers, 1 head, state 17,
//                                       action 6; the paper: B=64, K=20 (60 tokens), C=128.
//                                       Counter updates_per_s (target >= 10; PyTorch: 3.1).
//   BM_GptPretrain_Step/B/T/C/threads   one next-token update of the 3-layer GPT LM (V = 100,
//                                       tied head, transformers.AdamW); the paper: 64 x 1024.
//                                       Counters seconds_per_update, GFLOPs, frac_peak_fma.
//   BM_DtFmaPeak                        register-blocked AVX-512/AVX2 FMA loop: one core's peak.
// FLOPs are the dense products only: 2 N P_mm (forward) x 3 (forward + backward) for the
// block/head matrices plus 2 x 2 B H T^2 D per layer for attention (x 3), N tokens.
// Threads: 2 = two lanes, each with a model replica on half the batch's sequences.
//
// Measured on a 2-core Xeon VM (AVX-512, FMA peak 207-215 GFLOP/s per core), float, Release,
// native build (SYNTHRL_NATIVE); runs at 07:26, 07:50, 07:53 and 08:33 UTC (speed drifts, see
// README.md here):
//   BM_DtUpdate_Step/64/20/128/1    159-167 ms per update (6.0-6.3/s), 88-92 GFLOP/s
//   BM_DtUpdate_Step/64/20/128/2    82.5-82.6 ms per update (12.1/s, 1.95x from two lanes) at
//                                   08:33; 86-105 ms (9.5-11.6/s) in the earlier runs; 3.1-3.9x
//                                   the 3.1/s reference (target >= 10/s). The serial part between
//                                   the lanes (replica copy, gradient sum, clip, schedule) is
//                                   1.8 ms (was 4). The two lanes of this VM are not equally fast
//                                   in loaded minutes (two single-lane processes side by side: 84
//                                   and 114 ms) and a step waits for the slower one. Same run as
//                                   PyTorch with OpenBLAS (scripts/bench-vs-torch, 08:34): 11.5
//                                   vs 4.6/s = 2.5x
//   BM_GptPretrain_Step/8/1024/128/1   0.58-0.63 s per update (102-116 GFLOP/s, 48-54% of one core)
//   BM_GptPretrain_Step/64/1024/128/2  2.30-2.52 s per update (216-237 GFLOP/s = 51-56% of the
//                                      2-core peak; target 50%); 2.64 s (49%) at 07:26
//   Profile of a 1-thread DT step: matrix products ~79% (109 GFLOP/s = 51% of peak in place:
//   operands come from memory, the kernel alone reaches 87-90%), dropout ~5%, LayerNorm ~4%,
//   the rest bias sums, residual adds and the optimiser. The paper's pre-training (20k updates
//   of 64 x 1024 tokens) is therefore ~13 h of two cores here (80k updates: ~53 h); a Slurm
//   array runs the cells side by side, each still ~13 h on two CPUs. Demos use scaled-down
//   runs (examples/dt_pendulum.cpp: 400 updates of 8 x 256 tokens, C = 64, 2 layers).
#include <benchmark/benchmark.h>

#include "fma_peak.hpp"
#include <immintrin.h>

#include <chrono>
#include <cstdint>

#include <Eigen/Core>

#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/trainer.hpp"
#include "synthrl/algo/pretrain/next_token.hpp"
#include "synthrl/nn/gpt_lm.hpp"

using namespace synthrl;

namespace {

using bench::set_threads;
double peak_gflops() { return bench::peak_gflops(bench::Isa::kNative); }
double fma_flops(long iters) { return bench::run_peak(bench::Isa::kNative, iters); }

// Matrix-product FLOPs of one forward of a GPT stack over N tokens in B sequences of T.
double stack_forward_flops(double N, double B, double T, double C, double layers, double inner) {
  const double dense = 2.0 * N * (3 * C * C + C * C + 2 * C * inner);
  const double attn = 2.0 * 2.0 * B * T * T * C;
  return layers * (dense + attn);
}

DtTrajectories<float> random_data(Index S, Index A, Index episodes, Index len) {
  Rng rng(9);
  const Index N = episodes * len;
  Mat<float> obs(N, S), act(N, A);
  rng.fill_normal(obs, 0.0, 1.0);
  rng.fill_uniform(act, -1.0, 1.0);
  std::vector<float> rew(static_cast<std::size_t>(N));
  for (auto& r : rew) r = static_cast<float>(rng.uniform());
  std::vector<std::uint8_t> term(static_cast<std::size_t>(N), 0), tout(static_cast<std::size_t>(N), 0);
  for (Index e = 0; e < episodes; ++e) tout[static_cast<std::size_t>((e + 1) * len - 1)] = 1;
  return DtTrajectories<float>(obs, act, rew, term, tout, 1000.0);
}

void BM_DtUpdate_Step(benchmark::State& state) {
  const Index B = state.range(0), K = state.range(1), C = state.range(2);
  set_threads(state, static_cast<int>(state.range(3)));
  const DtTrajectories<float> data = random_data(17, 6, 100, 1000);
  DtModelConfig mc;
  mc.state_dim = 17;
  mc.act_dim = 6;
  mc.max_timestep = 1024;
  mc.gpt.n_embd = C;
  mc.gpt.n_inner = 4 * C;
  Rng rng(1);
  PretrainedDt<float> model(mc, rng);
  DtTrainConfig tc;
  tc.batch = B;
  tc.context = K;
  tc.threads = static_cast<int>(state.range(3));
  AdamW<float> opt = make_dt_optimizer(model, tc);
  DtTrainer<PretrainedDt<float>> trainer(model, opt, tc);
  for (int k = 0; k < 2; ++k) trainer.step(data);  // warm-up: buffers sized, pages touched
  for (auto _ : state) benchmark::DoNotOptimize(trainer.step(data));
  const double N = static_cast<double>(B * 3 * K);
  const double flops = 3.0 * (stack_forward_flops(N, static_cast<double>(B), 3.0 * static_cast<double>(K),
                                                  static_cast<double>(C), 3, 4.0 * static_cast<double>(C)));
  state.counters["updates_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate);
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9 * static_cast<double>(state.iterations()),
                                                benchmark::Counter::kIsRate);
  state.SetItemsProcessed(state.iterations() * B * K);
}
BENCHMARK(BM_DtUpdate_Step)
    ->Args({64, 20, 128, 1})
    ->Args({64, 20, 128, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_GptPretrain_Step(benchmark::State& state) {
  const Index B = state.range(0), T = state.range(1), C = state.range(2);
  set_threads(state, static_cast<int>(state.range(3)));
  GptLmConfig lc;
  lc.vocab = 100;
  lc.positions = T;
  lc.gpt.n_embd = C;
  Rng rng(2);
  GptLm<float> lm(lc, rng);
  NextTokenConfig nc;
  nc.threads = static_cast<int>(state.range(3));
  AdamW<float> opt = make_pretrain_optimizer(lm, nc);
  NextTokenTrainer<float> trainer(lm, opt, nc, paper_schedule(20000));
  TokenMat tok(B, T);
  for (Index i = 0; i < tok.size(); ++i) tok.data()[i] = static_cast<std::int32_t>(rng.below(100));
  for (int k = 0; k < 2; ++k) trainer.step(tok);  // warm-up: the second step still touches new pages
  for (auto _ : state) benchmark::DoNotOptimize(trainer.step(tok));
  const double N = static_cast<double>(B * T);
  const double flops = 3.0 * (stack_forward_flops(N, static_cast<double>(B), static_cast<double>(T),
                                                  static_cast<double>(C), 3, 4.0 * static_cast<double>(C)) +
                              2.0 * N * static_cast<double>(C) * 100.0);
  const double it = static_cast<double>(state.iterations());
  state.counters["seconds_per_update"] = benchmark::Counter(it, benchmark::Counter::kIsRate |
                                                                    benchmark::Counter::kInvert);
  const double gf = flops * 1e-9;
  state.counters["GFLOPs"] = benchmark::Counter(gf * it, benchmark::Counter::kIsRate);
  state.counters["peak_GFLOPs_per_core"] = peak_gflops();
  state.SetItemsProcessed(state.iterations() * B * T);
}
BENCHMARK(BM_GptPretrain_Step)
    ->Args({8, 1024, 128, 1})
    ->Args({64, 1024, 128, 2})
    ->Iterations(2)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

void BM_DtFmaPeak(benchmark::State& state) {
  double f = 0;
  for (auto _ : state) f += fma_flops(1'000'000);
  state.counters["GFLOPs"] = benchmark::Counter(f * 1e-9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DtFmaPeak);

}  // namespace
