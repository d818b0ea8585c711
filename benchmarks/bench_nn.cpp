// Speed of the nn layers (forward + backward = one training step of the layer), float.
//
//   BM_FmaPeak_*        register-blocked FMA loops: the single-core peak of this machine
//                       (AVX-512 / AVX2 FMA, whatever the CPU has) and of the instruction set
//                       this program was compiled for (what Eigen can use).
//   BM_Linear_Step      CQL shapes: batch 256, 17->256, 256->256, 256->1
//   BM_Mlp_Step         CQL critic 17->256->256->1, batch 256
//   BM_Attention_Step   causal self-attention, args {B, T, C, H, threads}
//   BM_GptBlock_Step    pre-LN block (n_inner 4C, relu), args {B, T, C, H, threads}
//   BM_GptStack_Step    3 blocks + ln_f (the paper's trunk), args {B, T, C, H, threads}
//
// Counters: GFLOPs (executed multiply-adds x2 per wall second), GFLOPs_cpu (per CPU second of
// the process, all threads), frac_peak_isa / frac_peak_fma (GFLOPs_cpu over the peak of the
// compiled ISA / of the machine's FMA units; meaningful for thr=1), allocs (heap allocations per
// step after warm-up; 0 expected), items = tokens (rows). On a shared machine compare
// GFLOPs_cpu for one thread; thread scaling needs an otherwise idle machine (wall time).
// Threads only take effect when built with OpenMP (synthrl::openmp). One-thread float products
// on AVX-512 CPUs run synthrl's kernel (nn/detail/sgemm_avx512.hpp), OpenMP ones Eigen's.
// Measured (2-core Xeon VM, native build): Linear 256x256 batch 256 140-142 GFLOP/s = 66% of one
// core's FMA peak (target >= 55%); the kernel alone on cache-resident tiles reaches 87-90%.
// Run: bench_nn --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <immintrin.h>
#include "fma_peak.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <new>

#include "../tests/support/alloc_counter.hpp"
#include "synthrl/nn/causal_self_attention.hpp"
#include "synthrl/nn/fused_mlp.hpp"
#include "synthrl/nn/gpt.hpp"
#include "synthrl/nn/gpt_block.hpp"
#include "synthrl/nn/linear.hpp"

using namespace synthrl;

namespace {

using bench::Isa;
using bench::peak_gflops;
using bench::process_cpu_seconds;
using bench::run_peak;
using bench::set_threads;

void BM_FmaPeak_Machine(benchmark::State& state) {
  double flops = 0;
  for (auto _ : state) flops += run_peak(Isa::kNative, 1'000'000);
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsRate);
  state.SetLabel(__builtin_cpu_supports("avx512f") ? "avx512 fma" : "avx2 fma");
}
BENCHMARK(BM_FmaPeak_Machine);

void BM_FmaPeak_CompiledIsa(benchmark::State& state) {
  double flops = 0;
  for (auto _ : state) flops += run_peak(Isa::kCompiled, 1'000'000);
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsRate);
  state.SetLabel(std::to_string(int(Eigen::internal::packet_traits<float>::size)) + " float lanes");
}
BENCHMARK(BM_FmaPeak_CompiledIsa);

// Times `step` and reports GFLOP/s, fractions of peak, tokens and allocations.
template <class Step>
void run(benchmark::State& state, double flops_per_step, Index tokens, Step&& step) {
  step();  // warm-up: buffers take their shapes
  long steps = 0, allocs = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = process_cpu_seconds();
  for (auto _ : state) {
    const long a = alloc_counter::count();
    step();
    allocs += alloc_counter::count() - a;
    ++steps;
  }
  const double cpu = process_cpu_seconds() - c0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double flops = flops_per_step * static_cast<double>(steps);
  const double gflops = flops / std::max(wall, 1e-12) * 1e-9;
  // CPU-time rate (all threads): the compute throughput while scheduled; with 1 thread it is
  // what the wall rate would be on an idle machine.
  const double gflops_cpu = flops / std::max(cpu, 1e-12) * 1e-9;
  state.counters["GFLOPs"] = gflops;
  state.counters["GFLOPs_cpu"] = gflops_cpu;
  state.counters["frac_peak_isa"] = gflops_cpu / peak_gflops(Isa::kCompiled);
  state.counters["frac_peak_fma"] = gflops_cpu / peak_gflops(Isa::kNative);
  state.counters["allocs"] = static_cast<double>(allocs) / static_cast<double>(std::max(1L, steps));
  state.SetItemsProcessed(static_cast<std::int64_t>(tokens) * steps);
}

// FLOPs of one Linear forward + backward (y, dW, dx).
double linear_flops(double n, double in, double out) { return 3 * 2 * n * in * out; }

// FLOPs of attention products as executed (causal row blocks of 64 queries).
double attention_core_flops(double B, double T, double C, double H) {
  const Index L = static_cast<Index>(T), blk = 64;
  double pairs = 0;  // sum over row blocks of rows x keys
  for (Index r0 = 0; r0 < L; r0 += blk) {
    const Index r1 = std::min(L, r0 + blk);
    pairs += static_cast<double>((r1 - r0) * r1);
  }
  const double D = C / H;
  return B * H * 6 * 2 * pairs * D;  // 2 forward + 4 backward products
}
double attention_flops(double B, double T, double C, double H) {
  return linear_flops(B * T, C, 3 * C) + linear_flops(B * T, C, C) +
         attention_core_flops(B, T, C, H);
}
double block_flops(double B, double T, double C, double H) {
  return attention_flops(B, T, C, H) + 2 * linear_flops(B * T, C, 4 * C);
}

Mat<float> rand_mat(Index r, Index c, std::uint64_t seed) {
  Rng rng(seed);
  Mat<float> m(r, c);
  rng.fill_uniform(m, -1.0, 1.0);
  return m;
}

void BM_Linear_Step(benchmark::State& state) {
  const Index N = state.range(0), in = state.range(1), out = state.range(2);
  set_threads(state, static_cast<int>(state.range(3)));
  Rng rng(1);
  Linear<float> lin(in, out, rng);
  const Mat<float> x = rand_mat(N, in, 2), dy = rand_mat(N, out, 3);
  run(state, linear_flops(double(N), double(in), double(out)), N, [&] {
    benchmark::DoNotOptimize(lin.forward(x).data());
    benchmark::DoNotOptimize(lin.backward(dy).data());
  });
}
BENCHMARK(BM_Linear_Step)
    ->ArgNames({"N", "in", "out", "thr"})
    ->Args({256, 17, 256, 1})
    ->Args({256, 256, 256, 1})
    ->Args({256, 256, 1, 1})
    ->Args({256, 256, 256, 2})
    ->UseRealTime();

void BM_Mlp_Step(benchmark::State& state) {
  const Index N = state.range(0);
  set_threads(state, static_cast<int>(state.range(1)));
  Rng rng(1);
  FusedMlp<float> mlp(17, {256, 256}, 1, rng);
  const Mat<float> x = rand_mat(N, 17, 2), dy = rand_mat(N, 1, 3);
  const double flops = linear_flops(double(N), 17, 256) + linear_flops(double(N), 256, 256) +
                       linear_flops(double(N), 256, 1);
  run(state, flops, N, [&] {
    benchmark::DoNotOptimize(mlp.forward(x).data());
    mlp.backward(dy, N, 0, 0);
    benchmark::DoNotOptimize(mlp.input_grad().data());
  });
}
BENCHMARK(BM_Mlp_Step)->ArgNames({"N", "thr"})->Args({256, 1})->Args({256, 2})->UseRealTime();

GptConfig bench_config(Index C, Index H) {
  GptConfig cfg;
  cfg.n_embd = C;
  cfg.n_head = H;
  cfg.attn_pdrop = cfg.resid_pdrop = 0.0;
  return cfg;
}

void BM_Attention_Step(benchmark::State& state) {
  const Index B = state.range(0), T = state.range(1), C = state.range(2), H = state.range(3);
  set_threads(state, static_cast<int>(state.range(4)));
  Rng rng(1);
  CausalSelfAttention<float> att(bench_config(C, H), rng);
  const Mat<float> x = rand_mat(B * T, C, 2), dy = rand_mat(B * T, C, 3);
  run(state, attention_flops(double(B), double(T), double(C), double(H)), B * T, [&] {
    benchmark::DoNotOptimize(att.forward(x, B, T).data());
    benchmark::DoNotOptimize(att.backward(dy).data());
  });
}

void BM_GptBlock_Step(benchmark::State& state) {
  const Index B = state.range(0), T = state.range(1), C = state.range(2), H = state.range(3);
  set_threads(state, static_cast<int>(state.range(4)));
  Rng rng(1);
  GptBlock<float> blk(bench_config(C, H), rng);
  const Mat<float> x = rand_mat(B * T, C, 2), dy = rand_mat(B * T, C, 3);
  run(state, block_flops(double(B), double(T), double(C), double(H)), B * T, [&] {
    benchmark::DoNotOptimize(blk.forward(x, B, T).data());
    benchmark::DoNotOptimize(blk.backward(dy).data());
  });
}

void BM_GptStack_Step(benchmark::State& state) {
  const Index B = state.range(0), T = state.range(1), C = state.range(2), H = state.range(3);
  set_threads(state, static_cast<int>(state.range(4)));
  Rng rng(1);
  GptStack<float> gpt(bench_config(C, H), rng);
  const Mat<float> x = rand_mat(B * T, C, 2), dy = rand_mat(B * T, C, 3);
  run(state, 3 * block_flops(double(B), double(T), double(C), double(H)), B * T, [&] {
    benchmark::DoNotOptimize(gpt.forward(x, B, T).data());
    benchmark::DoNotOptimize(gpt.backward(dy).data());
  });
}

// {B, T, C, H, threads}: DT fine-tuning (64 x 60 tokens) and pre-training (1024 tokens).
#define SYNTHRL_TRANSFORMER_ARGS        \
  ArgNames({"B", "T", "C", "H", "thr"}) \
      ->Args({64, 60, 128, 1, 1})       \
      ->Args({64, 60, 128, 1, 2})       \
      ->Args({4, 1024, 128, 1, 1})      \
      ->Args({4, 1024, 128, 1, 2})      \
      ->Unit(benchmark::kMillisecond)   \
      ->UseRealTime()
BENCHMARK(BM_Attention_Step)->SYNTHRL_TRANSFORMER_ARGS;
BENCHMARK(BM_GptBlock_Step)->SYNTHRL_TRANSFORMER_ARGS;
BENCHMARK(BM_GptStack_Step)->SYNTHRL_TRANSFORMER_ARGS;

}  // namespace
