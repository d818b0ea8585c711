#pragma once
/// @file synthetic/detail/threads.hpp
/// Splitting a generator's work over std::threads: `work(t)` runs for t in [0, T) with
/// T = min(threads, units), inline when T <= 1. Each `work(t)` picks its own units (u = t, t + T,
/// ...), so the output never depends on the thread count.

#include <algorithm>
#include <thread>
#include <vector>

#include "synthrl/core/types.hpp"

namespace synthrl::detail {

template <class F>
void run_threads(Index threads, Index units, F&& work) {
  const int T = static_cast<int>(std::min<Index>(threads, units));
  if (T <= 1) {
    work(0);
    return;
  }
  std::vector<std::thread> pool;
  for (int t = 0; t < T; ++t) pool.emplace_back(work, t);
  for (auto& th : pool) th.join();
}

}  // namespace synthrl::detail
