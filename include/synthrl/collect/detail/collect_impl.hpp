#pragma once
/// @file collect/detail/collect_impl.hpp
/// Bodies of `collect_dataset` (see collect/collect.hpp for the recipes).

#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

namespace synthrl {

namespace detail {

inline double reward_shift_for(const std::string& env) {
  return (env == "hopper" || env == "walker2d" || env == "ant") ? 1.0 : 0.0;
}

inline void say(const CollectConfig& cfg, const std::string& s) {
  if (cfg.log) cfg.log(s);
}

/// Classic control: scripted expert, ε-mixtures for medium and medium-replay.
template <PhysicsEnvironment E>
Dataset collect_scripted(E& env, const std::string& name, const CollectConfig& cfg,
                         CollectReport& rep) {
  const ReferenceScores ref = reference_scores(name);
  const std::uint64_t seed = cfg.seed;
  auto mix = [&](double eps, std::uint64_t s) {
    return ScriptedBehaviour(name, env.action_low(), env.action_high(), cfg.action_noise, eps, s);
  };
  auto score_of = [&](double eps) {
    ScriptedBehaviour p = mix(eps, seed ^ 0x5c0eULL);
    return normalized_score(mean_return(run_episodes(env, p, 20, seed ^ 0xe7a1ULL)), ref);
  };
  const double expert_score = score_of(0.0);
  rep.expert_return = ref.min + expert_score / 100.0 * (ref.max - ref.min);
  // ε whose score is the medium fraction of the random→expert range (bisection; score falls with
  // ε).
  double eps_medium = 0.0;
  if (cfg.kind != DatasetKind::Expert) {
    const double want = 100.0 * cfg.medium_fraction;
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 10; ++i) {
      const double mid = 0.5 * (lo + hi);
      (score_of(mid) >= want ? lo : hi) = mid;
    }
    eps_medium = 0.5 * (lo + hi);
    rep.medium_return = ref.min + score_of(eps_medium) / 100.0 * (ref.max - ref.min);
    say(cfg, "medium: epsilon " + std::to_string(eps_medium) + ", return " +
                 std::to_string(rep.medium_return));
  }
  D4rlBuilder b(cfg.transitions);
  std::uint64_t episode = 0;
  switch (cfg.kind) {
    case DatasetKind::Expert: {
      ScriptedBehaviour p = mix(0.0, seed);
      fill_with(env, p, b, cfg.transitions, seed, episode);
      rep.behaviour_return = rep.expert_return;
      for (auto& [k, v] : scripted_policy_metadata(name, cfg.action_noise, 0.0))
        b.set_metadata(k, std::move(v));
      break;
    }
    case DatasetKind::Medium: {
      ScriptedBehaviour p = mix(eps_medium, seed);
      fill_with(env, p, b, cfg.transitions, seed, episode);
      rep.behaviour_return = rep.medium_return;
      for (auto& [k, v] : scripted_policy_metadata(name, cfg.action_noise, eps_medium))
        b.set_metadata(k, std::move(v));
      break;
    }
    case DatasetKind::MediumExpert: {
      ScriptedBehaviour pm = mix(eps_medium, seed), pe = mix(0.0, seed + 7);
      fill_with(env, pm, b, cfg.transitions / 2, seed, episode, std::numeric_limits<Index>::max(),
                false);
      fill_with(env, pe, b, cfg.transitions - b.size(), seed, episode);
      rep.target_reached = true;
      return b.build();  // D4RL's medium-expert files carry no metadata
    }
    case DatasetKind::MediumReplay: {
      // A "learning curve": ε falls linearly from 1 to the medium ε over the file.
      ScriptedBehaviour p = mix(1.0, seed);
      const double K = std::max(
          1.0, static_cast<double>(cfg.transitions) / static_cast<double>(env.max_steps()));
      while (!b.full()) {
        p.set_epsilon(
            std::max(eps_medium, 1.0 - (1.0 - eps_medium) * static_cast<double>(episode) / K));
        fill_with(env, p, b, cfg.transitions - b.size(), seed, episode, 1);  // one more episode
      }
      break;
    }
    case DatasetKind::Random:
      break;
  }
  rep.target_reached = true;
  return b.build("scripted", 0);
}

/// The rollouts of a training run, thinned to fit `rows`: every rollout while they fit, else
/// every 2^k-th one (rollout index i with i % 2^k == 0) for the smallest k that fits, so a long
/// run is sampled evenly from start to end instead of cut after its first rows.
class ReplaySubsample {
 public:
  explicit ReplaySubsample(Index rows) : cap_(rows) {}
  void add(EpisodeRecord&& e) {
    const std::uint64_t id = next_++;
    if (id % stride_ != 0) return;
    rows_ += e.length();
    ids_.push_back(id);
    kept_.push_back(std::move(e));
    while (rows_ > cap_ && kept_.size() > 1) thin();
  }
  /// The kept rollouts in training order (a single rollout longer than `rows` is cut later).
  [[nodiscard]] const std::vector<EpisodeRecord>& kept() const { return kept_; }

 private:
  void thin() {  // double the stride: keep the rollouts whose id is a multiple of it
    stride_ *= 2;
    std::size_t w = 0;
    rows_ = 0;
    for (std::size_t r = 0; r < kept_.size(); ++r) {
      if (ids_[r] % stride_ != 0) continue;
      if (w != r) {  // (a self-move would empty the record's std::vectors)
        ids_[w] = ids_[r];
        kept_[w] = std::move(kept_[r]);
      }
      rows_ += kept_[w++].length();
    }
    ids_.resize(w);
    kept_.resize(w);
  }
  Index cap_, rows_ = 0;
  std::uint64_t next_ = 0, stride_ = 1;
  std::vector<std::uint64_t> ids_;  // training-order index of each kept rollout
  std::vector<EpisodeRecord> kept_;
};

/// Locomotion: ARS behaviour policies.
template <PhysicsEnvironment E, class Factory>
Dataset collect_ars(Factory& make, const std::string& name, const CollectConfig& cfg,
                    CollectReport& rep) {
  using Clock = std::chrono::steady_clock;
  const double target =
      std::isnan(cfg.expert_target) ? default_expert_target(name) : cfg.expert_target;
  check_positive("collect_dataset", "expert_target", target);
  const double medium_target = cfg.medium_fraction * target;
  const bool need_expert = cfg.kind == DatasetKind::Expert || cfg.kind == DatasetKind::MediumExpert;
  rep.target = need_expert ? target : medium_target;

  ArsConfig acfg = cfg.ars;
  acfg.seed = cfg.seed;
  acfg.reward_shift = reward_shift_for(name);
  Ars<E> ars(make, acfg);
  D4rlBuilder b(cfg.transitions);
  bool recording = cfg.kind == DatasetKind::MediumReplay;
  ReplaySubsample replay(cfg.transitions);
  if (recording)
    ars.set_recorder([&](EpisodeRecord&& e) {
      if (recording) replay.add(std::move(e));
    });

  std::optional<LinearPolicy> medium, expert, best;
  std::int32_t medium_it = 0, expert_it = 0, best_it = 0;  // ARS iterations behind each policy
  double best_return = -std::numeric_limits<double>::infinity();
  const auto t0 = Clock::now();
  Index it = 0;
  for (; it < cfg.max_iterations; ++it) {
    const ArsIterationStats st = ars.iterate();
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    const bool last =
        it + 1 == cfg.max_iterations || (cfg.max_seconds > 0 && secs >= cfg.max_seconds);
    if ((it + 1) % cfg.eval_every == 0 || last) {
      const double ev = ars.evaluate(
          cfg.eval_episodes, episode_seed(cfg.seed ^ 0xe7a1ULL, static_cast<std::uint64_t>(it)));
      std::ostringstream os;
      os << "ARS iteration " << it + 1 << ": eval return " << ev << ", env steps " << st.env_steps
         << ", " << static_cast<int>(secs) << " s";
      say(cfg, os.str());
      if (ev > best_return) {
        best_return = ev;
        best = ars.policy();
        best_it = static_cast<std::int32_t>(it + 1);
      }
      if (!medium && ev >= medium_target) {
        medium = ars.policy();
        medium_it = static_cast<std::int32_t>(it + 1);
        rep.medium_return = ev;
        recording = false;  // the replay buffer ends at the medium policy
        if (!need_expert) {
          ++it;
          break;
        }
      }
      if (need_expert && ev >= target) {
        expert = ars.policy();
        expert_it = static_cast<std::int32_t>(it + 1);
        rep.expert_return = ev;
        ++it;
        break;
      }
    }
    if (last) {
      ++it;
      break;
    }
  }
  rep.ars_iterations = it;
  rep.ars_env_steps = ars.env_steps();
  rep.ars_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!medium) {
    medium = best;
    medium_it = best_it;
    rep.medium_return = best_return;
    rep.target_reached = false;
  }
  if (need_expert && !expert) {
    expert = best;
    expert_it = best_it;
    rep.expert_return = best_return;
    rep.target_reached = false;
  }
  if (cfg.kind == DatasetKind::MediumReplay) {
    rep.behaviour_return = rep.medium_return;
    rep.medium_policy = *medium;
    // The replay buffer of the run up to the medium policy (its iteration).
    for (const EpisodeRecord& e : replay.kept()) b.add(e);
    return b.build("ARS", medium_it);
  }
  E& env = ars.env();
  std::uint64_t episode = 0;
  medium->set_action_noise(cfg.action_noise, cfg.seed ^ 0xa11ULL);
  rep.medium_policy = *medium;
  if (expert) {
    expert->set_action_noise(cfg.action_noise, cfg.seed ^ 0xe11ULL);
    rep.expert_policy = *expert;
  }
  LoggedLinearPolicy lm(*medium);
  std::optional<LoggedLinearPolicy> le;
  if (expert) le.emplace(*expert);
  auto policy_metadata = [&](const LinearPolicy& p) {
    for (auto& [k, v] : linear_policy_metadata(p)) b.set_metadata(k, std::move(v));
  };
  switch (cfg.kind) {
    case DatasetKind::Medium:
      fill_with(env, lm, b, cfg.transitions, cfg.seed, episode);
      rep.behaviour_return = rep.medium_return;
      policy_metadata(*medium);
      return b.build("ARS", medium_it);
    case DatasetKind::Expert:
      fill_with(env, *le, b, cfg.transitions, cfg.seed, episode);
      rep.behaviour_return = rep.expert_return;
      policy_metadata(*expert);
      return b.build("ARS", expert_it);
    case DatasetKind::MediumExpert:
      fill_with(env, lm, b, cfg.transitions / 2, cfg.seed, episode,
                std::numeric_limits<Index>::max(), false);
      fill_with(env, *le, b, cfg.transitions - b.size(), cfg.seed, episode);
      return b.build();  // D4RL's medium-expert files carry no metadata
    default:
      break;
  }
  fail<LogicError>("collect_dataset", "unexpected dataset kind " + rep.kind);
}

}  // namespace detail

/// Collects a D4RL-layout dataset on the environment built by `make()` (called once per ARS
/// worker). `env_name` selects the recipe (locomotion: ARS; pendulum/mountaincar: scripted).
/// Deterministic for a seed unless `max_seconds` ends the ARS run.
template <class Factory>
Dataset collect_dataset(Factory make, std::string_view env_name, const CollectConfig& cfg,
                        CollectReport* report = nullptr) {
  using E = std::decay_t<decltype(make())>;
  static_assert(PhysicsEnvironment<E>, "collect_dataset: make() must return a PhysicsEnvironment");
  const char* where = "collect_dataset";
  require(cfg.transitions >= 1, where, "transitions", cfg.transitions, ">= 1");
  require(cfg.transitions <= Index{100000000}, where, "transitions", cfg.transitions, "<= 1e8");
  require(cfg.action_noise >= 0 && std::isfinite(cfg.action_noise), where, "action_noise",
          cfg.action_noise, ">= 0");
  require(cfg.medium_fraction > 0 && cfg.medium_fraction < 1, where, "medium_fraction",
          cfg.medium_fraction, "in (0, 1)");
  require(cfg.eval_every >= 1, where, "eval_every", cfg.eval_every, ">= 1");
  require(cfg.eval_episodes >= 1, where, "eval_episodes", cfg.eval_episodes, ">= 1");
  require(cfg.max_iterations >= 1, where, "max_iterations", cfg.max_iterations, ">= 1");
  const std::string name = resolve_env_name(env_name);
  CollectReport rep;
  rep.env = name;
  rep.kind = to_string(cfg.kind);
  std::optional<Dataset> d;
  if (cfg.kind == DatasetKind::Random) {
    E env = make();
    LoggedUniformPolicy p(env.action_low(), env.action_high(), cfg.seed);
    D4rlBuilder b(cfg.transitions);
    std::uint64_t episode = 0;
    detail::fill_with(env, p, b, cfg.transitions, cfg.seed, episode);
    d.emplace(b.build());  // D4RL's random files carry no metadata
  } else if (!env_info(name).needs_mujoco) {
    E env = make();
    d.emplace(detail::collect_scripted(env, name, cfg, rep));
  } else {
    d.emplace(detail::collect_ars<E>(make, name, cfg, rep));
  }
  rep.transitions = d->size();
  double sum = 0;
  Index complete = 0;
  for (const auto& ep : d->episodes())
    if (ep.complete()) {
      sum += ep.ret;
      ++complete;
    }
  rep.episodes = static_cast<Index>(d->episodes().size());
  rep.mean_episode_return =
      complete ? sum / static_cast<double>(complete) : std::numeric_limits<double>::quiet_NaN();
  if (report) *report = std::move(rep);
  return std::move(*d);
}

}  // namespace synthrl
