// Synthetic data generators: tokens/s and transitions/s.
//   bench_synthetic --benchmark_filter=MarkovChain --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <vector>

#include "synthrl/synthetic/iid_tokens.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/mdp.hpp"

using namespace synthrl;

// Args: V, n, threads. One iteration = the reference batch of 256 x 1024 tokens, W = 8.
template <class P>
static void BM_MarkovChain(benchmark::State& state) {
  MarkovChainConfig c;
  c.states = state.range(0);
  c.order = state.range(1);
  c.threads = static_cast<int>(state.range(2));
  MarkovChain<P> mc(c);
  TokenMat out(c.batch, c.length);
  Index itr = 0;
  for (auto _ : state) {
    mc.generate_iteration(itr++, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["tokens/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(out.size()),
                         benchmark::Counter::kIsRate);
  state.counters["row_MB"] = static_cast<double>(mc.row_bytes()) / 1e6;
}
BENCHMARK(BM_MarkovChain<ExactSampling>)
    ->Name("BM_MarkovChain_Exact")
    ->Args({100, 1, 1})
    ->Args({100, 1, 2})
    ->Args({1000, 1, 2})
    ->Args({100, 2, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_MarkovChain<FastSampling>)
    ->Name("BM_MarkovChain_Fast")
    ->Args({100, 1, 1})
    ->Args({100, 1, 2})
    ->Args({1000, 1, 1})
    ->Args({100, 2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// V = 100,000 with the default 1 GiB budget: a few sequences only (every token rebuilds a row).
template <class P>
static void BM_MarkovChain_V100k(benchmark::State& state) {
  MarkovChainConfig c;
  c.states = 100000;
  c.batch = 8;
  c.streams = 8;
  c.length = 16;
  c.threads = 2;
  MarkovChain<P> mc(c);
  TokenMat out(c.batch, c.length);
  Index itr = 0;
  for (auto _ : state) {
    mc.generate_iteration(itr++, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["tokens/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(out.size()),
                         benchmark::Counter::kIsRate);
  state.counters["row_MB"] = static_cast<double>(mc.row_bytes()) / 1e6;
}
BENCHMARK(BM_MarkovChain_V100k<ExactSampling>)
    ->Name("BM_MarkovChain_Exact_V100k")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
BENCHMARK(BM_MarkovChain_V100k<FastSampling>)
    ->Name("BM_MarkovChain_Fast_V100k")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

template <class P>
static void BM_IidTokens(benchmark::State& state) {
  IidTokensConfig c;
  c.states = state.range(0);
  c.threads = static_cast<int>(state.range(1));
  IidTokens<P> g(c);
  TokenMat out(c.batch, c.length);
  Index itr = 0;
  for (auto _ : state) {
    g.generate_iteration(itr++, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["tokens/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(out.size()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_IidTokens<ExactSampling>)
    ->Name("BM_IidTokens_Exact")
    ->Args({100, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_IidTokens<FastSampling>)
    ->Name("BM_IidTokens_Fast")
    ->Args({100, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The paper's MDP data set: 1000 trajectories x 1000 steps, S = A = 100, tau = 1. Args: threads.
template <class P>
static void BM_SyntheticMdp(benchmark::State& state) {
  MdpConfig c;
  c.threads = static_cast<int>(state.range(0));
  SyntheticMdp<P> mdp(c);
  const auto N = static_cast<std::size_t>(mdp.size());
  std::vector<std::int32_t> s(N), a(N), s2(N);
  for (auto _ : state) {
    mdp.generate(0, c.trajectories, s, a, s2);
    benchmark::DoNotOptimize(s2.data());
  }
  state.counters["transitions/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(N),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SyntheticMdp<ExactSampling>)
    ->Name("BM_SyntheticMdp_Exact")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_SyntheticMdp<FastSampling>)
    ->Name("BM_SyntheticMdp_Fast")
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Construction of the MDP (all 10^4 transition rows and 100 policy rows).
static void BM_SyntheticMdp_Rows(benchmark::State& state) {
  MdpConfig c;
  c.threads = 1;
  for (auto _ : state) {
    SyntheticMdp<ExactSampling> mdp(c);
    benchmark::DoNotOptimize(&mdp);
  }
}
BENCHMARK(BM_SyntheticMdp_Rows)->Unit(benchmark::kMillisecond)->UseRealTime();
