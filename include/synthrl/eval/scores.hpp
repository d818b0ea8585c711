#pragma once
/// @file eval/scores.hpp
/// D4RL normalised scores and the per-run summaries of the paper.
///
///   normalised(R) = 100 · (R − R_min) / (R_max − R_min)
///   final  = mean of the last four evaluations ("Average Last Four")
///   best   = max over all evaluations
///
/// Reference returns are D4RL's `infos.py` (gym-mujoco v1/v2 reuse the `-random-v0` numbers;
/// Adroit v1 reuses `-human-v0`). Pendulum and MountainCar have no D4RL entry; here R_min is the
/// mean return of the uniform random policy and R_max that of the scripted expert
/// (env/pendulum.hpp, env/mountain_car.hpp), both measured over 1000 episodes with
/// `run_episodes(env, policy, 1000, 0)`: Pendulum −1239.75 / −148.73, MountainCar −33.12 / 89.34.

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "synthrl/core/check.hpp"
#include "synthrl/core/run_metrics.hpp"  // final_score, best_score

namespace synthrl {

/// The two returns that map to normalised scores 0 and 100.
struct ReferenceScores {
  double min = 0.0;
  double max = 0.0;
};

namespace detail {

struct RefEntry {
  std::string_view key;  ///< family prefix, or a full dataset name without the version
  bool exact;            ///< key must equal the whole versionless name
  double min, max;
};

// D4RL infos.py (gym-mujoco, maze2d, antmaze, adroit, kitchen, minigrid) + our classic control.
inline constexpr std::array<RefEntry, 20> kRefTable{{
    {"halfcheetah", false, -280.178953, 12135.0},
    {"hopper", false, -20.272305, 3234.3},
    {"walker2d", false, 1.629008, 4592.3},
    {"ant", false, -325.6, 3879.7},
    {"antmaze", false, 0.0, 1.0},
    {"maze2d-umaze", true, 23.85, 161.86},
    {"maze2d-medium", true, 13.13, 277.39},
    {"maze2d-large", true, 6.7, 273.99},
    {"maze2d-umaze-dense", true, 68.537689, 193.66285642381482},
    {"maze2d-medium-dense", true, 44.264742, 297.4552547777125},
    {"maze2d-large-dense", true, 30.569041, 303.4857382709002},
    {"maze2d-open", true, 0.01, 20.66},
    {"pen", false, 96.262799, 3076.8331017826877},
    {"hammer", false, -274.856578, 12794.134825156867},
    {"relocate", false, -6.425911, 4233.877797728884},
    {"door", false, -56.512833, 2880.5693087298737},
    {"kitchen", false, 0.0, 4.0},
    {"minigrid-fourrooms", true, 0.01442, 2.89685},
    {"pendulum", false, -1239.75, -148.73},
    {"mountaincar", false, -33.12, 89.34},
}};

inline std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// "Hopper-medium-v2" -> "hopper-medium"; "MountainCarContinuous-v0" -> "mountaincar".
inline std::string strip_version(std::string_view name) {
  std::string s = lower(name);
  const auto dash = s.rfind("-v");
  if (dash != std::string::npos && dash + 2 < s.size() &&
      std::all_of(s.begin() + static_cast<std::ptrdiff_t>(dash) + 2, s.end(),
                  [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }))
    s.erase(dash);
  if (s.rfind("mountaincarcontinuous", 0) == 0) s.replace(0, 21, "mountaincar");
  return s;
}

}  // namespace detail

/// Reference returns for an environment or dataset name ("hopper", "hopper-medium-v2",
/// "Hopper-v3", "maze2d-large-dense-v1", "pendulum"), or nullopt if unknown.
inline std::optional<ReferenceScores> find_reference_scores(std::string_view name) {
  const std::string s = detail::strip_version(name);
  const auto family = s.substr(0, s.find('-'));
  for (const auto& e : detail::kRefTable)
    if (e.exact && s == e.key) return ReferenceScores{e.min, e.max};
  for (const auto& e : detail::kRefTable)
    if (!e.exact && family == e.key) return ReferenceScores{e.min, e.max};
  return std::nullopt;
}

/// Like `find_reference_scores`, but an unknown name is an InvalidArgument.
inline ReferenceScores reference_scores(std::string_view name) {
  if (auto r = find_reference_scores(name)) return *r;
  fail<InvalidArgument>("reference_scores", "environment or dataset name", std::string(name),
                        "a D4RL family (halfcheetah, hopper, walker2d, ant, antmaze, maze2d-*, "
                        "pen, hammer, relocate, door, kitchen, minigrid-fourrooms) or "
                        "pendulum/mountaincar");
}

/// 100 · (ret − min) / (max − min).
inline double normalized_score(double ret, const ReferenceScores& ref) {
  require(ref.max != ref.min && std::isfinite(ref.min) && std::isfinite(ref.max),
          "normalized_score", "reference range", ref.max - ref.min, "non-zero and finite");
  return 100.0 * (ret - ref.min) / (ref.max - ref.min);
}
/// Normalised score of `ret` on the named environment or dataset.
inline double normalized_score(double ret, std::string_view name) {
  return normalized_score(ret, reference_scores(name));
}

}  // namespace synthrl
