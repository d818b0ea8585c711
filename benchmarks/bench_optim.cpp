// Optimiser step and gradient clipping throughput. Parameters are split into tensors like a
// small GPT (a few large matrices and some vectors). Baseline in the same run: one streaming
// axpy over the same parameters (p += a g), the memory-bound floor of any element-wise update.
//   bench_optim --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "../tests/support/alloc_counter.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/optim/clip.hpp"

namespace {

using synthrl::Index;
using synthrl::Mat;
using synthrl::ParamRef;

/// `n_mat` (C, C) matrices and as many (1, C) vectors, values and gradients filled.
struct Params {
  std::vector<Mat<float>> value, grad;
  std::vector<ParamRef<float>> refs;
  Params(Index c, int n_mat) {
    for (int i = 0; i < n_mat; ++i) {
      value.push_back(Mat<float>::Random(c, c));
      grad.push_back(Mat<float>::Random(c, c) * 0.1f);
      value.push_back(Mat<float>::Random(1, c));
      grad.push_back(Mat<float>::Random(1, c) * 0.1f);
    }
    for (std::size_t i = 0; i < value.size(); ++i)
      refs.push_back({"p" + std::to_string(i), value[i].data(), grad[i].data(), value[i].rows(),
                      value[i].cols()});
  }
  std::int64_t count() const {
    std::int64_t n = 0;
    for (const auto& r : refs) n += r.size();
    return n;
  }
};

template <class Step>
void run(benchmark::State& state, Params& p, Step&& step) {
  step();  // warm-up
  const long before = alloc_counter::count();
  for (auto _ : state) {
    step();
    benchmark::ClobberMemory();
  }
  state.counters["allocs"] = static_cast<double>(alloc_counter::count() - before);
  state.SetItemsProcessed(state.iterations() * p.count());
}

void BM_Baseline_Axpy_Step(benchmark::State& state) {
  Params p(state.range(0), static_cast<int>(state.range(1)));
  run(state, p, [&] {
    for (auto& r : p.refs) {
      float* v = r.value;
      const float* g = r.grad;
      for (Index j = 0; j < r.size(); ++j) v[j] = v[j] + -1e-4f * g[j];
    }
  });
}

void BM_Adam_Step(benchmark::State& state) {
  Params p(state.range(0), static_cast<int>(state.range(1)));
  synthrl::Adam<float> opt(p.refs, synthrl::AdamConfig{1e-4, 0.9, 0.999, 1e-8, 0.0});
  run(state, p, [&] { opt.step(); });
}

void BM_AdamWTorch_Step(benchmark::State& state) {
  Params p(state.range(0), static_cast<int>(state.range(1)));
  synthrl::AdamW<float> opt(p.refs, synthrl::AdamWConfig{1e-4, 0.9, 0.999, 1e-6, 1e-4});
  run(state, p, [&] { opt.step(); });
}

void BM_AdamWHuggingFace_Step(benchmark::State& state) {
  Params p(state.range(0), static_cast<int>(state.range(1)));
  synthrl::AdamW<float> opt(p.refs, synthrl::AdamWConfig{3e-4, 0.9, 0.999, 1e-6, 1e-2,
                                                         synthrl::AdamWVariant::HuggingFace});
  run(state, p, [&] { opt.step(); });
}

void BM_ClipGradNorm_Step(benchmark::State& state) {
  Params p(state.range(0), static_cast<int>(state.range(1)));
  // max_norm far above the norm: measures the norm pass alone (no scaling, grads unchanged).
  run(state, p, [&] { benchmark::DoNotOptimize(synthrl::clip_grad_norm(p.refs, 1e30)); });
}

// {C, number of (C, C) matrices}: ~0.2M and ~0.8M parameters (the DT model is ~0.7M).
#define SYNTHRL_OPTIM_ARGS ->Args({128, 12})->Args({256, 12})->Unit(benchmark::kMicrosecond)
BENCHMARK(BM_Baseline_Axpy_Step) SYNTHRL_OPTIM_ARGS;
BENCHMARK(BM_Adam_Step) SYNTHRL_OPTIM_ARGS;
BENCHMARK(BM_AdamWTorch_Step) SYNTHRL_OPTIM_ARGS;
BENCHMARK(BM_AdamWHuggingFace_Step) SYNTHRL_OPTIM_ARGS;
BENCHMARK(BM_ClipGradNorm_Step) SYNTHRL_OPTIM_ARGS;
#undef SYNTHRL_OPTIM_ARGS

}  // namespace
