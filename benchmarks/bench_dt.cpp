// Decision Transformer and GPT pre-training updates at the paper's sizes (float):
//   BM_DtUpdate_Step/B/K/C/threads      one DtTrainer step (sample, forward, masked MSE,
//                                       backward, clip, AdamW) with 3 layers, 1 head, state 17,
//                                       action 6; the paper: B=64, K=20 (60 tokens), C=128.
//                                       Counter updates_per_s (target >= 10; PyTorch: 3.1).
//   BM_GptPretrain_Step/B/T/C/threads   one next-token update of the 3-layer GPT LM (V = 100,
//                                       tied head, transformers.AdamW); the paper: 64 x 1024.
//                                       Counters seconds_per_update, GFLOPs, frac_peak_fma
//                                       (GFLOPs / (threads x peak_GFLOPs_per_core)).
//   BM_DtUpdate_LaneSpeedup             the DT update, BM_GptPretrain_LaneSpeedup/16 the GPT
//                                       update at 16 x 1024: one-lane, two-lane and paired copies
//                                       in one run (lane_speedup.hpp); counters speedup (target
//                                       >= 1.7), ceiling (two independent copies), of_ceiling.
//   BM_DtFmaPeak                        register-blocked AVX-512/AVX2 FMA loop: one core's peak.
// FLOPs are the dense products only: 2 N P_mm (forward) x 3 (forward + backward) for the
// block/head matrices plus 2 x 2 B H T^2 D per layer for attention (x 3), N tokens.
// Threads: 2 = two lanes, each with a model replica on half the batch's sequences.
//
// Measured on a 2-core AMD EPYC VM (Zen 5, AVX-512, FMA peak 205-209 GFLOP/s per core), float,
// Release, native build (SYNTHRL_NATIVE), --benchmark_repetitions=3, 2026-12-17 06:46 UTC
// (speed drifts, see README.md here):
//   BM_DtUpdate_Step/64/20/128/1    140-145 ms per update (6.9-7.1/s), 101-105 GFLOP/s
//   BM_DtUpdate_Step/64/20/128/2    70-72 ms per update (13.8-14.3/s, 1.97x from two lanes;
//                                   target >= 10/s); 17.3/s a minute earlier in
//                                   scripts/bench-vs-torch, where PyTorch with OpenBLAS ran 3.0/s
//                                   (its best setting): 5.8x in the same run. The serial part
//                                   between the lanes (replica copy, gradient sum, clip,
//                                   schedule) is ~1.8 ms; a step waits for the slower lane.
//   BM_GptPretrain_Step/8/1024/128/1   0.51-0.52 s per update (132-134 GFLOP/s, 64% of one core)
//   BM_GptPretrain_Step/64/1024/128/2  2.29-2.49 s per update (219-238 GFLOP/s = 53-57% of the
//                                      2-core peak; target 50%); 2.20 s (249 GFLOP/s, 62%) at 08:08
//                                      after causal attention stopped re-zeroing what it never
//                                      writes (alternated two-lane runs: 2.21 -> 2.06 s mean)
//   At 09:48-09:58 (a fast minute: FMA peak 231-233 GFLOP/s): DT 1 thread 105 ms, 2 threads
//   51.2 ms (19.5/s, 2.05x); GPT 8 x 1024 one thread 0.372 s, 64 x 1024 two threads 1.56 s
//   (75% of the peak by the counter's FLOPs). BM_DtUpdate_LaneSpeedup: speedup 1.84-1.98
//   (ceiling 1.79-1.96); BM_GptPretrain_LaneSpeedup/16: 1.76-1.96 (ceiling 1.55-1.91), 1.58-1.66
//   in a loaded minute whose ceiling was 1.16-1.78. At 64 x 1024 two independent copies reached
//   only 1.31x and 0.78x in two runs (each holds ~3 GB of activations); separate processes
//   alternated gave 2.92-3.07 s on one lane and 1.52-1.64 s on two (1.8-1.9x).
//   Before the GEMM kernel's k loop became its own function (GCC had spilled a B register beside
//   the fused epilogues), in the same minutes: DT one thread 162-167 ms, two 72-74 ms; GPT
//   8 x 1024 on one thread 0.56-0.72 s. On a 2-core Xeon VM earlier: DT 82.5 ms on two threads.
//   The paper's pre-training (20k updates of 64 x 1024 tokens) is therefore ~13-14 h of two
//   cores here (80k updates: ~53 h); a Slurm array runs the cells side by side, each still ~13 h
//   on two CPUs. Demos use scaled-down runs (examples/dt_pendulum.cpp: 400 updates of 8 x 256
//   tokens, C = 64, 2 layers).
#include <benchmark/benchmark.h>

#include <immintrin.h>
#include "fma_peak.hpp"
#include "lane_speedup.hpp"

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
  std::vector<std::uint8_t> term(static_cast<std::size_t>(N), 0),
      tout(static_cast<std::size_t>(N), 0);
  for (Index e = 0; e < episodes; ++e) tout[static_cast<std::size_t>((e + 1) * len - 1)] = 1;
  return DtTrajectories<float>(obs, act, rew, term, tout, 1000.0);
}

// A Decision Transformer with its trainer at the paper's sizes (3 layers, 1 head, state 17,
// action 6) on random trajectories.
struct DtCase {
  DtCase(Index B, Index K, Index C, int threads)
      : data(random_data(17, 6, 100, 1000)),
        rng(1),
        model(model_config(C), rng),
        opt(make_dt_optimizer(model, train_config(B, K, threads))),
        trainer(model, opt, train_config(B, K, threads)) {
    for (int k = 0; k < 2; ++k) step();  // warm-up: buffers sized, pages touched
  }
  static DtModelConfig model_config(Index C) {
    DtModelConfig mc;
    mc.state_dim = 17;
    mc.act_dim = 6;
    mc.max_timestep = 1024;
    mc.gpt.n_embd = C;
    mc.gpt.n_inner = 4 * C;
    return mc;
  }
  static DtTrainConfig train_config(Index B, Index K, int threads) {
    DtTrainConfig tc;
    tc.batch = B;
    tc.context = K;
    tc.threads = threads;
    return tc;
  }
  double step() { return trainer.step(data); }
  DtTrajectories<float> data;
  Rng rng;
  PretrainedDt<float> model;
  AdamW<float> opt;
  DtTrainer<PretrainedDt<float>> trainer;
};

void BM_DtUpdate_Step(benchmark::State& state) {
  const Index B = state.range(0), K = state.range(1), C = state.range(2);
  set_threads(state, static_cast<int>(state.range(3)));
  DtCase c(B, K, C, static_cast<int>(state.range(3)));
  for (auto _ : state) benchmark::DoNotOptimize(c.step());
  const double N = static_cast<double>(B * 3 * K);
  const double flops =
      3.0 * (stack_forward_flops(N, static_cast<double>(B), 3.0 * static_cast<double>(K),
                                 static_cast<double>(C), 3, 4.0 * static_cast<double>(C)));
  state.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["GFLOPs"] = benchmark::Counter(
      flops * 1e-9 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetItemsProcessed(state.iterations() * B * K);
}
BENCHMARK(BM_DtUpdate_Step)
    ->Args({64, 20, 128, 1})
    ->Args({64, 20, 128, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The 3-layer GPT LM (V = 100, tied head) with its next-token trainer on fixed random tokens.
struct GptCase {
  GptCase(Index B, Index T, Index C, int threads)
      : rng(2),
        lm(lm_config(T, C), rng),
        opt(make_pretrain_optimizer(lm, pretrain_config(threads))),
        trainer(lm, opt, pretrain_config(threads), paper_schedule(20000)),
        tok(B, T) {
    for (Index i = 0; i < tok.size(); ++i)
      tok.data()[i] = static_cast<std::int32_t>(rng.below(100));
    for (int k = 0; k < 2; ++k) step();  // warm-up: the second step still touches new pages
  }
  static GptLmConfig lm_config(Index T, Index C) {
    GptLmConfig lc;
    lc.vocab = 100;
    lc.positions = T;
    lc.gpt.n_embd = C;
    return lc;
  }
  static NextTokenConfig pretrain_config(int threads) {
    NextTokenConfig nc;
    nc.threads = threads;
    return nc;
  }
  double step() { return trainer.step(tok); }
  Rng rng;
  GptLm<float> lm;
  AdamW<float> opt;
  NextTokenTrainer<float> trainer;
  TokenMat tok;
};

void BM_GptPretrain_Step(benchmark::State& state) {
  const Index B = state.range(0), T = state.range(1), C = state.range(2);
  set_threads(state, static_cast<int>(state.range(3)));
  GptCase c(B, T, C, static_cast<int>(state.range(3)));
  for (auto _ : state) benchmark::DoNotOptimize(c.step());
  const double N = static_cast<double>(B * T);
  const double flops =
      3.0 * (stack_forward_flops(N, static_cast<double>(B), static_cast<double>(T),
                                 static_cast<double>(C), 3, 4.0 * static_cast<double>(C)) +
             2.0 * N * static_cast<double>(C) * 100.0);
  const double it = static_cast<double>(state.iterations());
  state.counters["seconds_per_update"] =
      benchmark::Counter(it, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  const double gf = flops * 1e-9;
  state.counters["GFLOPs"] = benchmark::Counter(gf * it, benchmark::Counter::kIsRate);
  const double peak = peak_gflops();
  state.counters["peak_GFLOPs_per_core"] = peak;
  state.counters["frac_peak_fma"] =  // of the peak of the cores used
      benchmark::Counter(gf * it / (peak * static_cast<double>(state.range(3))),
                         benchmark::Counter::kIsRate);
  state.SetItemsProcessed(state.iterations() * B * T);
}
BENCHMARK(BM_GptPretrain_Step)
    ->Args({8, 1024, 128, 1})
    ->Args({64, 1024, 128, 2})
    ->Iterations(2)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// One- and two-lane copies and a pair of one-lane copies in one run (lane_speedup.hpp):
// counters speedup, ceiling and of_ceiling.
void BM_DtUpdate_LaneSpeedup(benchmark::State& state) {
  set_threads(state, 1);  // the one-lane copy: Eigen's own products on one thread too
  DtCase one(64, 20, 128, 1), other(64, 20, 128, 1), two(64, 20, 128, 2);
  bench::lane_speedup(
      state, 4, [&] { benchmark::DoNotOptimize(one.step()); },
      [&] { benchmark::DoNotOptimize(other.step()); },
      [&] { benchmark::DoNotOptimize(two.step()); });
}
BENCHMARK(BM_DtUpdate_LaneSpeedup)->Iterations(5)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GptPretrain_LaneSpeedup(benchmark::State& state) {
  set_threads(state, 1);
  const Index B = state.range(0);
  GptCase one(B, 1024, 128, 1), other(B, 1024, 128, 1), two(B, 1024, 128, 2);
  bench::lane_speedup(
      state, 1, [&] { benchmark::DoNotOptimize(one.step()); },
      [&] { benchmark::DoNotOptimize(other.step()); },
      [&] { benchmark::DoNotOptimize(two.step()); });
}
// 16 sequences: four copies of the LM at 64 x 1024 tokens would hold ~13 GB.
BENCHMARK(BM_GptPretrain_LaneSpeedup)
    ->Arg(16)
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
