// numpy-compatible generators: reseed costs (the MDP generator reseeds MT19937 before every
// draw) and raw / distribution throughput.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "synthrl/core/generator.hpp"
#include "synthrl/core/mt19937.hpp"
#include "synthrl/core/random_state.hpp"

using synthrl::np::Generator;
using synthrl::np::Mt19937;
using synthrl::np::RandomState;

// Reseed + k draws, eager 624-word init and full twist (numpy's path).
static void BM_Mt19937_ReseedFull(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  Mt19937 g(0);
  std::uint32_t s = 1, acc = 0;
  for (auto _ : state) {
    g.seed_full(s++);
    for (int i = 0; i < k; ++i) acc += g.next32();
  }
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations());
  state.counters["draws/reseed"] = k;
}
BENCHMARK(BM_Mt19937_ReseedFull)->Arg(2)->Arg(200);

// Reseed + k draws with the lazily twisted first block.
static void BM_Mt19937_ReseedLazy(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  Mt19937 g(0);
  std::uint32_t s = 1, acc = 0;
  for (auto _ : state) {
    g.seed(s++);
    for (int i = 0; i < k; ++i) acc += g.next32();
  }
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations());
  state.counters["draws/reseed"] = k;
}
BENCHMARK(BM_Mt19937_ReseedLazy)->Arg(2)->Arg(200);

// The MDP pattern: seed, choice(100, p) (one double).
static void BM_RandomState_ReseedChoice(benchmark::State& state) {
  std::vector<double> p(100, 0.01);
  RandomState rs(0);
  std::uint32_t s = 1;
  std::int64_t acc = 0;
  for (auto _ : state) {
    rs.seed(s++);
    acc += rs.choice(100, p.data());
  }
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RandomState_ReseedChoice);

static void BM_Mt19937_Next32(benchmark::State& state) {
  Mt19937 g(5);
  std::uint32_t acc = 0;
  for (auto _ : state) acc += g.next32();
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Mt19937_Next32);

static void BM_Pcg64_Next64(benchmark::State& state) {
  Generator g(5);
  auto& bits = g.bit_generator();
  std::uint64_t acc = 0;
  for (auto _ : state) acc += bits.next64();
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Pcg64_Next64);

static void BM_Generator_Random(benchmark::State& state) {
  Generator g(5);
  std::vector<double> out(1024);  // (1024,)
  for (auto _ : state) {
    g.random(out.data(), 1024);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * 1024);
}
BENCHMARK(BM_Generator_Random);

// default_rng(seed) + random(V): one Markov-chain row (V = 100).
static void BM_Generator_ReseedRow(benchmark::State& state) {
  Generator g(0);
  std::vector<double> out(100);  // (V,)
  std::uint64_t s = 667;
  for (auto _ : state) {
    g.reseed(s++);
    g.random(out.data(), 100);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Generator_ReseedRow);

// multinomial(1, p) for one row of V categories (uniform p: about V/2 doubles per row).
static void BM_Generator_Multinomial1Row(benchmark::State& state) {
  const int V = static_cast<int>(state.range(0));
  std::vector<double> p(static_cast<std::size_t>(V), 1.0 / V);  // (V,)
  Generator g(5);
  std::int64_t acc = 0;
  for (auto _ : state) acc += g.multinomial1(p.data(), V);
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Generator_Multinomial1Row)->Arg(100);

static void BM_Generator_StandardNormal(benchmark::State& state) {
  Generator g(5);
  double acc = 0;
  for (auto _ : state) acc += g.standard_normal();
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Generator_StandardNormal);

// The same row with the precomputed table (no exp/log per category).
static void BM_Generator_Multinomial1TableRow(benchmark::State& state) {
  const int V = static_cast<int>(state.range(0));
  std::vector<double> p(static_cast<std::size_t>(V), 1.0 / V);  // (V,)
  const synthrl::np::Multinomial1Table table(p.data(), V);
  Generator g(5);
  std::int64_t acc = 0;
  for (auto _ : state) acc += g.multinomial1(table);
  benchmark::DoNotOptimize(acc);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Generator_Multinomial1TableRow)->Arg(100);
