// Offline dataset I/O and derived views: reading D4RL files (float32 vs float64 replay-style,
// gzip vs plain), Minari files, and building qlearning transitions / return-to-go / obs stats.
// Sizes: N = 100k steps, obs_dim 17, act_dim 6 (halfcheetah), 1000-step episodes.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "synthrl/core/rng.hpp"
#include "synthrl/data/dataset.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/data/format.hpp"
#endif

namespace {
using namespace synthrl;

Dataset make_dataset(Index n, bool next_obs) {
  DatasetArrays a;
  Rng rng(1);
  a.observations.resize(n, 17);
  a.actions.resize(n, 6);
  a.rewards.resize(n);
  rng.fill_normal(a.observations, 0.0, 1.0);
  rng.fill_uniform(a.actions, -1.0, 1.0);
  for (Index i = 0; i < n; ++i) a.rewards[i] = static_cast<float>(rng.normal());
  a.terminals.assign(static_cast<std::size_t>(n), 0);
  a.timeouts.assign(static_cast<std::size_t>(n), 0);
  for (Index i = 999; i < n; i += 1000) a.timeouts[static_cast<std::size_t>(i)] = 1;
  if (next_obs) {
    a.next_observations = Mat<float>(n, 17);
    rng.fill_normal(*a.next_observations, 0.0, 1.0);
  }
  return Dataset(std::move(a));
}

const Dataset& dataset() {
  static const Dataset d = make_dataset(100000, true);
  return d;
}

void BM_Dataset_Qlearning(benchmark::State& state) {
  const Dataset& d = dataset();
  for (auto _ : state) benchmark::DoNotOptimize(d.qlearning_transitions().size());
  state.SetItemsProcessed(state.iterations() * d.size());
}
BENCHMARK(BM_Dataset_Qlearning)->Unit(benchmark::kMillisecond);

void BM_Dataset_ReturnsToGo(benchmark::State& state) {
  const Dataset& d = dataset();
  for (auto _ : state) benchmark::DoNotOptimize(d.returns_to_go().data());
  state.SetItemsProcessed(state.iterations() * d.size());
}
BENCHMARK(BM_Dataset_ReturnsToGo)->Unit(benchmark::kMillisecond);

void BM_Dataset_ObsStats(benchmark::State& state) {
  const Dataset& d = dataset();
  for (auto _ : state) benchmark::DoNotOptimize(d.obs_stats().mean.data());
  state.SetItemsProcessed(state.iterations() * d.size());
}
BENCHMARK(BM_Dataset_ObsStats)->Unit(benchmark::kMillisecond);

#ifdef SYNTHRL_HAVE_HDF5
/// Args: {gzip level, float64 on disk}.
void BM_D4rl_Read(benchmark::State& state) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("synthrl_bench_d4rl_" + std::to_string(state.range(0)) + "_" +
                             std::to_string(state.range(1)) + ".hdf5"))
                               .string();
  {
    auto f = h5::File::create(path);
    const Dataset& d = dataset();
    const h5::WriteOptions z{static_cast<int>(state.range(0)), 0};
    if (state.range(1)) {
      f.root().write("observations", Mat<double>(d.observations().cast<double>()), z);
      f.root().write("next_observations", Mat<double>(d.next_observations().cast<double>()), z);
      f.root().write("actions", Mat<double>(d.actions().cast<double>()), z);
    } else {
      f.root().write("observations", d.observations(), z);
      f.root().write("next_observations", d.next_observations(), z);
      f.root().write("actions", d.actions(), z);
    }
    f.root().write("rewards", d.rewards().data(), h5::Shape{static_cast<std::size_t>(d.size())}, z);
    f.root().write_bool("terminals", d.terminals().data(), h5::Shape{d.terminals().size()}, z);
    f.root().write_bool("timeouts", d.timeouts().data(), h5::Shape{d.timeouts().size()}, z);
    f.commit();
  }
  for (auto _ : state) benchmark::DoNotOptimize(read_d4rl(path).size());
  state.SetItemsProcessed(state.iterations() * dataset().size());
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::filesystem::remove(path);
}
BENCHMARK(BM_D4rl_Read)->Args({0, 0})->Args({4, 0})->Args({0, 1})->Unit(benchmark::kMillisecond);

void BM_Minari_Read(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() / "synthrl_bench_minari";
  std::filesystem::remove_all(dir);
  write_minari(dir.string(), dataset());
  for (auto _ : state) benchmark::DoNotOptimize(read_minari(dir.string()).size());
  state.SetItemsProcessed(state.iterations() * dataset().size());
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Minari_Read)->Unit(benchmark::kMillisecond);
#endif
}  // namespace
