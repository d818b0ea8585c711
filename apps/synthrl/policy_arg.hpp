#pragma once
// The `--policy` argument of `synthrl env rollout`: "random", "scripted" (classic-control
// experts) or an ARS policy file written by `synthrl collect --save-policy`.
#include <filesystem>
#include <string>

#include "synthrl/algo/ars/linear_policy.hpp"
#include "synthrl/env/registry.hpp"

namespace synthrl::app {

inline AnyPolicy make_policy_arg(const std::string& spec, const AnyEnv& env, double noise,
                                 std::uint64_t seed) {
  if (spec == "random") return UniformPolicy(env.action_low(), env.action_high(), seed);
  if (spec == "scripted") return make_scripted_policy(env.info().name, noise, seed);
  if (std::filesystem::is_regular_file(spec) && is_linear_policy_file(spec)) {
    LoadedLinearPolicy p = load_linear_policy(spec);
    if (resolve_env_name(p.env) != env.info().name)
      fail<InvalidArgument>("--policy", "policy environment", p.env, env.info().name);
    if (p.policy.obs_dim() != env.obs_dim() || p.policy.act_dim() != env.act_dim())
      fail<InvalidArgument>("--policy", "policy shape",
                            shape_str(p.policy.act_dim(), p.policy.obs_dim()),
                            shape_str(env.act_dim(), env.obs_dim()));
    p.policy.set_action_noise(noise, seed);
    return p.policy;
  }
  fail<InvalidArgument>(
      "--policy", "policy", spec,
      "random, scripted, or an ARS policy file written by `synthrl collect --save-policy`");
}

}  // namespace synthrl::app
