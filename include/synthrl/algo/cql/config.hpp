#pragma once
/// @file algo/cql/config.hpp
/// Runtime configuration of SAC+CQL with the reference defaults of docs/reference.md
/// section 6.1: 2x256 critics and actor, cql_n_actions 3, min-Q weight 5,
/// lr 3e-4 everywhere, gamma 0.99, soft target 5e-3 every update, automatic alpha with target
/// entropy -act_dim, dataset actions clipped to +-0.999, batch 256, 1M updates, evaluation every
/// 5000 updates with 10 episodes, no backup entropy, Safe-Q on (section 6.2; the bound
/// max(r_max, 0) / (1 - discount) of policies.hpp, 100 r_max on the reference's data).

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/io/json_writer.hpp"

namespace synthrl {

/// Every number of a CQL run. `validate()` is called by every constructor that takes one.
struct CqlConfig {
  Index obs_dim = 0;  ///< set from the dataset / environment
  Index act_dim = 0;  ///< set from the dataset / environment
  std::vector<Index> critic_hidden{256, 256};
  std::vector<Index> actor_hidden{256, 256};
  Index batch = 256;
  Index cql_n_actions = 3;  ///< n random, n pi(s), n pi(s') actions per state
  double min_q_weight = 5.0;
  double cql_temp = 1.0;
  bool importance_sampling = true;  ///< CQL(H) with importance-sampled logsumexp
  double discount = 0.99;
  double soft_target_tau = 5e-3;
  double policy_lr = 3e-4;
  double qf_lr = 3e-4;
  double alpha_lr = 3e-4;  ///< the reference uses policy_lr for alpha
  bool automatic_entropy = true;
  double target_entropy = std::numeric_limits<double>::quiet_NaN();  ///< NaN -> -act_dim
  double fixed_alpha = 1.0;     ///< alpha when automatic_entropy is off
  bool backup_entropy = false;  ///< subtract alpha log pi(a'|s') in the target
  double action_clip = 0.999;   ///< dataset actions clipped to +-action_clip
  double reward_scale = 1.0, reward_bias = 0.0;
  bool safe_q = true;  ///< clamp the target at q_max = max(r_max, 0) / (1 - discount) (needs
                       ///< discount < 1 when r_max > 0; CqlTrainer refuses otherwise)
  double log_std_multiplier_init = 1.0, log_std_offset_init = -1.0;
  std::int64_t updates = 1'000'000;
  std::int64_t eval_every = 5000;
  Index eval_episodes = 10;
  std::uint64_t seed = 0;
  int threads = 2;  ///< 1 or 2 lanes (the two critics run in parallel)

  double effective_target_entropy() const {
    return std::isnan(target_entropy) ? -static_cast<double>(act_dim) : target_entropy;
  }

  void validate(std::string_view where = "CqlConfig::validate") const {
    require(obs_dim >= 1, where, "obs_dim", obs_dim, ">= 1");
    require(act_dim >= 1, where, "act_dim", act_dim, ">= 1");
    require(!critic_hidden.empty(), where, "critic hidden layers", 0, ">= 1");
    require(!actor_hidden.empty(), where, "actor hidden layers", 0, ">= 1");
    for (Index h : critic_hidden) require(h >= 1, where, "critic hidden size", h, ">= 1");
    for (Index h : actor_hidden) require(h >= 1, where, "actor hidden size", h, ">= 1");
    require(batch >= 1, where, "batch", batch, ">= 1");
    require(cql_n_actions >= 1, where, "cql_n_actions", cql_n_actions, ">= 1");
    require(min_q_weight >= 0 && std::isfinite(min_q_weight), where, "min_q_weight", min_q_weight,
            ">= 0 and finite");
    check_positive(where, "cql_temp", cql_temp);
    require(discount >= 0 && discount <= 1, where, "discount", discount, "in [0, 1]");
    require(soft_target_tau > 0 && soft_target_tau <= 1, where, "soft_target_tau", soft_target_tau,
            "in (0, 1]");
    check_positive(where, "policy_lr", policy_lr);
    check_positive(where, "qf_lr", qf_lr);
    check_positive(where, "alpha_lr", alpha_lr);
    require(std::isfinite(effective_target_entropy()), where, "target_entropy", target_entropy,
            "finite (or NaN for -act_dim)");
    check_positive(where, "fixed_alpha", fixed_alpha);
    require(action_clip > 0 && action_clip <= 1, where, "action_clip", action_clip, "in (0, 1]");
    require(updates >= 0, where, "updates", updates, ">= 0");
    require(eval_every >= 1, where, "eval_every", eval_every, ">= 1");
    require(eval_episodes >= 0, where, "eval_episodes", eval_episodes, ">= 0");
    require(threads == 1 || threads == 2, where, "threads", threads, "1 or 2");
  }

  JsonObject to_json() const {
    auto list = [](const std::vector<Index>& v) {
      std::vector<double> d(v.begin(), v.end());
      return d;
    };
    JsonObject j;
    j.set("obs_dim", static_cast<std::int64_t>(obs_dim))
        .set("act_dim", static_cast<std::int64_t>(act_dim))
        .set("critic_hidden", list(critic_hidden))
        .set("actor_hidden", list(actor_hidden))
        .set("batch", static_cast<std::int64_t>(batch))
        .set("cql_n_actions", static_cast<std::int64_t>(cql_n_actions))
        .set("min_q_weight", min_q_weight)
        .set("cql_temp", cql_temp)
        .set("importance_sampling", importance_sampling)
        .set("discount", discount)
        .set("soft_target_tau", soft_target_tau)
        .set("policy_lr", policy_lr)
        .set("qf_lr", qf_lr)
        .set("alpha_lr", alpha_lr)
        .set("automatic_entropy", automatic_entropy)
        .set("target_entropy", effective_target_entropy())
        .set("fixed_alpha", fixed_alpha)
        .set("backup_entropy", backup_entropy)
        .set("action_clip", action_clip)
        .set("reward_scale", reward_scale)
        .set("reward_bias", reward_bias)
        .set("safe_q", safe_q)
        .set("safe_q_bound", "max(r_max, 0) / (1 - discount)")
        .set("log_std_multiplier_init", log_std_multiplier_init)
        .set("log_std_offset_init", log_std_offset_init)
        .set("updates", updates)
        .set("eval_every", eval_every)
        .set("eval_episodes", static_cast<std::int64_t>(eval_episodes))
        .set("seed", seed)
        .set("threads", static_cast<std::int64_t>(threads));
    return j;
  }
};

}  // namespace synthrl
