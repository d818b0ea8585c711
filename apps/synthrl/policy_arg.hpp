#pragma once
// The `--policy` argument of `synthrl env rollout` and `synthrl collect`: "random", "scripted"
// (classic-control experts), or a saved ARS policy file.
#include <filesystem>
#include <string>

#include "synthrl/env/registry.hpp"

namespace synthrl::app {

inline AnyPolicy make_policy_arg(const std::string& spec, const AnyEnv& env, double noise,
                                 std::uint64_t seed) {
  if (spec == "random") return UniformPolicy(env.action_low(), env.action_high(), seed);
  if (spec == "scripted") return make_scripted_policy(env.info().name, noise, seed);
  fail<InvalidArgument>("--policy", "policy", spec,
                        "random, scripted, or an ARS policy file written by `synthrl collect`");
}

}  // namespace synthrl::app
