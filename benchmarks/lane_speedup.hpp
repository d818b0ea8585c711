#pragma once
// Two-lane speedup measured within one run. Copies of the same training step (same seed, same
// inputs) run in blocks of `block` steps, the order rotating from block to block, so all meet
// the same minutes of a machine whose speed drifts 1.1-1.3x (the separate /1 and /2 cases of
// a benchmark run minutes apart):
//   one    a one-lane copy;   two    a two-lane copy;
//   pair   two one-lane copies at once on the two cores (`one` here, `other` on a thread of
//          its own), sharing nothing: the machine's own ceiling for two cores on this work
//          (a VM's two vCPUs slow each other through the host's shared core resources).
// The first step of each block is untimed: it wakes the two-lane copy's worker, asleep after
// the other blocks (a real run never idles it).
// Counters (per step): one_lane_ms, two_lanes_ms, speedup = one_lane_ms / two_lanes_ms,
// ceiling = 2 one_lane_ms / pair_ms (the speedup of two independent copies) and
// of_ceiling = speedup / ceiling (what the lanes lose to hand-overs, serial parts and uneven
// halves).
// `same()`, when given, is asked at the end: the two-lane copy and `other` (which made as many
// steps) must hold identical bits (the CQL lanes never change a result; the DT and GPT
// replicas add weight gradients in another order).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstring>
#include <thread>

#include "synthrl/nn/params.hpp"

namespace synthrl::bench {

/// True when every parameter of `a` and `b` (same architecture) has the same bits.
template <class T, class Module>
bool same_params(Module& a, Module& b) {
  const auto pa = collect_params<T>(a), pb = collect_params<T>(b);
  if (pa.size() != pb.size()) return false;
  for (std::size_t i = 0; i < pa.size(); ++i)
    if (pa[i].size() != pb[i].size() ||
        std::memcmp(pa[i].value, pb[i].value, sizeof(T) * static_cast<std::size_t>(pa[i].size())) !=
            0)
      return false;
  return true;
}

template <class One, class Other, class Two, class Same>
void lane_speedup(benchmark::State& state, int block, One&& one, Other&& other, Two&& two,
                  Same&& same) {
  using clock = std::chrono::steady_clock;
  const auto seconds = [](clock::time_point t0) {
    return std::chrono::duration<double>(clock::now() - t0).count();
  };
  auto timed_block = [&](auto& step) {
    step();
    const auto t0 = clock::now();
    for (int k = 0; k < block; ++k) step();
    return seconds(t0);
  };
  auto timed_pair = [&] {
    std::thread side([&] {
      for (int k = 0; k <= block; ++k) other();
    });
    one();
    const auto t0 = clock::now();
    for (int k = 0; k < block; ++k) one();
    side.join();         // its block ends about when this one does (same work on the other core)
    return seconds(t0);  // until both blocks are done
  };
  double t_one = 0, t_two = 0, t_pair = 0;
  long steps = 0, round = 0;
  for (auto _ : state) {
    for (int k = 0; k < 3; ++k) {
      switch ((round + k) % 3) {
        case 0:
          t_one += timed_block(one);
          break;
        case 1:
          t_two += timed_block(two);
          break;
        default:
          t_pair += timed_pair();
          break;
      }
    }
    ++round;
    steps += block;
  }
  if (!same()) {
    state.SkipWithError("the two-lane copy and a one-lane copy ended with different parameters");
    return;
  }
  const double n = static_cast<double>(steps);
  state.counters["one_lane_ms"] = t_one / n * 1e3;
  state.counters["two_lanes_ms"] = t_two / n * 1e3;
  state.counters["speedup"] = t_one / t_two;
  state.counters["ceiling"] = 2.0 * t_one / t_pair;
  state.counters["of_ceiling"] = (t_one / t_two) / (2.0 * t_one / t_pair);
}

template <class One, class Other, class Two>
void lane_speedup(benchmark::State& state, int block, One&& one, Other&& other, Two&& two) {
  lane_speedup(state, block, one, other, two, [] { return true; });
}

}  // namespace synthrl::bench
