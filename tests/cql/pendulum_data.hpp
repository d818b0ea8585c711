#pragma once
// A small offline Pendulum dataset from the scripted expert with action noise (D4RL layout:
// timeouts at the 200-step limit), for the CQL tests: the library's scripted_expert_dataset.
#include <cstdint>

#include "synthrl/collect/scripted_dataset.hpp"

namespace cqltest {

inline synthrl::Dataset pendulum_dataset(synthrl::Index episodes, std::uint64_t seed,
                                         double noise = 1.0) {
  return synthrl::scripted_expert_dataset("pendulum", episodes, seed, noise);
}

}  // namespace cqltest
