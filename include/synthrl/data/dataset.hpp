#pragma once
/// @file data/dataset.hpp
/// `Dataset`: one in-memory copy of an offline RL dataset in the D4RL flat layout (float32,
/// row-major, contiguous), with the episode structure and the derived views the trainers need.
///
/// Episodes (d4rl.sequence_dataset / the DT download script): an episode ends at step i when
/// terminals[i] or timeouts[i]; the last episode of a file may end with neither ("unterminated").
///
/// qlearning_transitions() reproduces d4rl.qlearning_dataset(env, terminate_on_end=False):
///   for i in 0 .. N-2:  skip if timeouts[i];  (obs[i], act[i], rew[i], obs[i+1],
///   done=terminals[i])
/// (the stored next_observations key is not used, exactly like D4RL).
///
/// Return-to-go (DT's discount_cumsum, per episode, in float32 like numpy on float32 rewards):
///   rtg[end-1] = r[end-1];  rtg[t] = float(double(r[t]) + gamma * double(rtg[t+1]))
///
/// Observation statistics follow numpy on a float32 (N, d) array: per column a sequential float32
/// sum, mean = sum / float(N), std = sqrt(sum((x - mean)^2) / float(N)) in float32, then + eps.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/nd_array.hpp"
#include "synthrl/core/random_state.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Steps [start, start + length) of one episode.
struct Episode {
  Index start = 0;
  Index length = 0;
  bool terminal = false;  ///< ended by terminals[end-1]
  bool timeout = false;   ///< ended by timeouts[end-1]
  double ret = 0.0;       ///< undiscounted return, summed in double
  [[nodiscard]] Index end() const { return start + length; }
  [[nodiscard]] bool complete() const { return terminal || timeout; }
};

/// The arrays a Dataset is built from (moved in: no copy).
struct DatasetArrays {
  Mat<float> observations;                      ///< (N, obs_dim)
  Mat<float> actions;                           ///< (N, act_dim)
  Vec<float> rewards;                           ///< (N)
  std::vector<std::uint8_t> terminals;          ///< (N) 0/1
  std::vector<std::uint8_t> timeouts;           ///< (N) 0/1; empty = the file has no `timeouts`
  std::optional<Mat<float>> next_observations;  ///< (N, obs_dim) when stored
  std::map<std::string, NdArray> extras;        ///< every other file member, bit-exact
  Index max_episode_steps = 0;  ///< without `timeouts`: synthesize them like D4RL's step counter
};

/// Per-column observation statistics, (1, obs_dim) each.
struct ObsStats {
  RowVec<float> mean, std;
};

/// How a fraction x of the offline data is picked (the paper's data-ratio study):
///   First      the first ceil(x E) of the E episodes, in file order
///   Random     a uniform subset of ceil(x E) episodes drawn with the run's seed
///   Reference  the authors' rule (docs/reference.md section 3 for DT, 6.1 for CQL): one subset
///              for every training seed, np.random.seed(0) then
///              np.random.choice(n, int(n x), replace=False) over the n trajectories (DT) or the
///              n d4rl.qlearning_dataset transitions (CQL); see reference_subset.
enum class FractionMode { First, Random, Reference };
/// "first", "random" or "reference" (as in config.json and checkpoints).
inline std::string fraction_mode_name(FractionMode m) {
  switch (m) {
    case FractionMode::Random:
      return "random";
    case FractionMode::Reference:
      return "reference";
    case FractionMode::First:
      break;
  }
  return "first";
}
/// The inverse of fraction_mode_name; InvalidArgument for any other text.
inline FractionMode parse_fraction_mode(std::string_view s) {
  if (s == "first") return FractionMode::First;
  if (s == "random") return FractionMode::Random;
  if (s == "reference") return FractionMode::Reference;
  fail<InvalidArgument>("parse_fraction_mode", "fraction mode", std::string(s),
                        "first, random or reference");
}

/// The authors' subset of a fraction x of n items: np.random.seed(0);
/// np.random.choice(n, int(n * x), replace=False), i.e. the first int(n x) entries of the legacy
/// MT19937 permutation of arange(n) (int() truncates), returned in ascending order (the order of
/// the items in the file; sampling is uniform over them, so the order changes nothing).
/// InvalidArgument when x is not in (0, 1] or int(n x) is 0.
inline std::vector<Index> reference_subset(Index n, double x) {
  const char* where = "reference_subset";
  if (!(x > 0.0 && x <= 1.0)) fail<InvalidArgument>(where, "fraction", x, "in (0, 1]");
  const auto k = static_cast<Index>(static_cast<double>(n) * x);
  require(k >= 1, where, "int(n * fraction) for n = " + std::to_string(n), k,
          ">= 1 (a larger fraction or more data)");
  np::RandomState rs(0);
  const std::vector<std::int64_t> perm = rs.permutation(static_cast<std::int64_t>(n));
  std::vector<Index> ids(perm.begin(), perm.begin() + k);
  std::sort(ids.begin(), ids.end());
  return ids;
}

class Dataset;

/// d4rl.qlearning_dataset as indices into one Dataset: no copy of observations.
/// Memory: 8 bytes per transition (the row index) instead of (2*obs_dim + act_dim + 2) * 4 bytes.
/// The Dataset must outlive this object and stay where it is (not moved).
class Transitions {
 public:
  Transitions(const Dataset& d, std::vector<Index> rows) : d_(&d), rows_(std::move(rows)) {}
  [[nodiscard]] Index size() const { return static_cast<Index>(rows_.size()); }
  /// Dataset row i of transition k (observation i, next observation i + 1).
  [[nodiscard]] Index row(Index k) const { return rows_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] const std::vector<Index>& rows() const { return rows_; }
  inline auto observation(Index k) const;
  inline auto next_observation(Index k) const;
  inline auto action(Index k) const;
  inline float reward(Index k) const;
  inline bool done(Index k) const;

 private:
  const Dataset* d_;
  std::vector<Index> rows_;  // (M) row indices i, each < N - 1
};

/// One validated, contiguous float32 copy of an offline dataset.
class Dataset {
 public:
  /// Validates and takes ownership. Throws DataError naming the key for an empty dataset, a length
  /// mismatch, NaN/Inf (key and index), or flags other than 0/1.
  explicit Dataset(DatasetArrays a) : a_(std::move(a)) {
    const char* where = "Dataset::Dataset";
    const Index n = a_.observations.rows();
    if (n == 0) fail<DataError>(where, "observations rows", 0, ">= 1 (empty dataset)");
    auto len = [&](const char* key, Index got) {
      if (got != n)
        fail<DataError>(where, std::string(key) + " length", got,
                        std::to_string(n) + " (observations rows)");
    };
    len("actions", a_.actions.rows());
    len("rewards", a_.rewards.size());
    len("terminals", static_cast<Index>(a_.terminals.size()));
    if (!a_.timeouts.empty()) len("timeouts", static_cast<Index>(a_.timeouts.size()));
    if (a_.next_observations) {
      len("next_observations", a_.next_observations->rows());
      if (a_.next_observations->cols() != a_.observations.cols())
        fail<DataError>(where, "next_observations columns", a_.next_observations->cols(),
                        a_.observations.cols());
    }
    check_finite(where, "observations", a_.observations);
    check_finite(where, "actions", a_.actions);
    if (a_.next_observations) check_finite(where, "next_observations", *a_.next_observations);
    for (Index i = 0; i < n; ++i)
      if (!std::isfinite(a_.rewards[i]))
        fail<DataError>(where, "rewards[" + std::to_string(i) + "]", a_.rewards[i],
                        "a finite number");
    auto flags = [&](const char* key, const std::vector<std::uint8_t>& v) {
      for (std::size_t i = 0; i < v.size(); ++i)
        if (v[i] > 1)
          fail<DataError>(where, std::string(key) + "[" + std::to_string(i) + "]", int(v[i]),
                          "0 or 1");
    };
    flags("terminals", a_.terminals);
    flags("timeouts", a_.timeouts);
    has_timeouts_ = !a_.timeouts.empty();
    if (!has_timeouts_) synthesize_timeouts();
    build_episodes();
  }

  [[nodiscard]] Index size() const { return a_.observations.rows(); }
  [[nodiscard]] Index obs_dim() const { return a_.observations.cols(); }
  [[nodiscard]] Index act_dim() const { return a_.actions.cols(); }
  [[nodiscard]] const Mat<float>& observations() const { return a_.observations; }  // (N, obs_dim)
  [[nodiscard]] const Mat<float>& actions() const { return a_.actions; }            // (N, act_dim)
  [[nodiscard]] const Vec<float>& rewards() const { return a_.rewards; }            // (N)
  [[nodiscard]] const std::vector<std::uint8_t>& terminals() const { return a_.terminals; }  // (N)
  /// (N); all zero (or synthesized) when the source had no `timeouts` key.
  [[nodiscard]] const std::vector<std::uint8_t>& timeouts() const { return a_.timeouts; }
  [[nodiscard]] bool has_timeouts() const { return has_timeouts_; }
  [[nodiscard]] bool has_next_observations() const { return a_.next_observations.has_value(); }
  /// (N, obs_dim); LogicError if absent.
  [[nodiscard]] const Mat<float>& next_observations() const {
    if (!a_.next_observations)
      fail<LogicError>("Dataset::next_observations", "dataset has no next_observations");
    return *a_.next_observations;
  }
  [[nodiscard]] const std::map<std::string, NdArray>& extras() const { return a_.extras; }
  [[nodiscard]] std::map<std::string, NdArray>& extras() { return a_.extras; }

  /// Every episode in file order; the last may be unterminated (`complete() == false`).
  [[nodiscard]] const std::vector<Episode>& episodes() const { return episodes_; }
  [[nodiscard]] std::vector<double> episode_returns() const {
    std::vector<double> r;
    for (const auto& e : episodes_) r.push_back(e.ret);
    return r;
  }
  [[nodiscard]] std::vector<Index> episode_lengths() const {
    std::vector<Index> r;
    for (const auto& e : episodes_) r.push_back(e.length);
    return r;
  }
  /// Number of steps inside complete episodes (the DT trajectories; drops an unterminated tail).
  [[nodiscard]] Index complete_steps() const {
    return (!episodes_.empty() && !episodes_.back().complete()) ? episodes_.back().start : size();
  }

  /// Column mean and std of the observations (numpy float32 semantics, see file header);
  /// `eps` is added to std (DT uses 1e-6). `complete_only`: only rows of complete episodes
  /// (what DT's trajectories contain).
  [[nodiscard]] ObsStats obs_stats(float eps = 1e-6f, bool complete_only = false) const {
    const Index n = complete_only ? complete_steps() : size();
    const Index d = obs_dim();
    if (n == 0) fail<DataError>("Dataset::obs_stats", "rows", 0, ">= 1 (no complete episode)");
    ObsStats s{RowVec<float>::Zero(d), RowVec<float>::Zero(d)};
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j < d; ++j) s.mean[j] += a_.observations(i, j);
    const float fn = static_cast<float>(n);
    for (Index j = 0; j < d; ++j) s.mean[j] /= fn;
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j < d; ++j) {
        const float x = a_.observations(i, j) - s.mean[j];
        s.std[j] += x * x;
      }
    for (Index j = 0; j < d; ++j) s.std[j] = std::sqrt(s.std[j] / fn) + eps;
    return s;
  }

  /// Per-step return-to-go inside each episode, (N); gamma = 1 gives DT's undiscounted RTG.
  [[nodiscard]] Vec<float> returns_to_go(double gamma = 1.0) const {
    if (!(gamma >= 0.0 && gamma <= 1.0))
      fail<InvalidArgument>("Dataset::returns_to_go", "gamma", gamma, "in [0, 1]");
    Vec<float> rtg(size());
    for (const auto& e : episodes_) {
      Index t = e.end() - 1;
      rtg[t] = a_.rewards[t];
      for (--t; t >= e.start; --t)
        rtg[t] = static_cast<float>(double(a_.rewards[t]) + gamma * double(rtg[t + 1]));
    }
    return rtg;
  }

  /// d4rl.qlearning_dataset semantics (file header). `terminate_on_end` keeps the timeout steps.
  [[nodiscard]] Transitions qlearning_transitions(bool terminate_on_end = false) const {
    std::vector<Index> rows;
    rows.reserve(static_cast<std::size_t>(size()));
    for (Index i = 0; i + 1 < size(); ++i) {
      if (!terminate_on_end && a_.timeouts[static_cast<std::size_t>(i)]) continue;
      rows.push_back(i);
    }
    return Transitions(*this, std::move(rows));
  }

  /// A new Dataset holding the given episodes (ascending ids), per-step extras included.
  [[nodiscard]] Dataset select_episodes(const std::vector<Index>& ids) const {
    const char* where = "Dataset::select_episodes";
    if (ids.empty()) fail<InvalidArgument>(where, "episode count", 0, ">= 1");
    std::vector<Index> rows;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const Index id = ids[k];
      if (id < 0 || id >= static_cast<Index>(episodes_.size()))
        fail<OutOfRange>(where, "episode id", id, "< " + std::to_string(episodes_.size()));
      if (k > 0 && id <= ids[k - 1])
        fail<InvalidArgument>(where, "episode ids", "not strictly ascending", "ascending");
      for (Index t = episodes_[static_cast<std::size_t>(id)].start;
           t < episodes_[static_cast<std::size_t>(id)].end(); ++t)
        rows.push_back(t);
    }
    return select_rows(rows);
  }

  /// The paper's data-ratio study on episodes (FractionMode): ceil(x * E) of the E episodes (at
  /// least 1), the first ones or a uniformly random subset drawn with `Rng(seed)`; or the
  /// reference's int(x * E) trajectories (reference_subset, `seed` unused). File order is kept.
  [[nodiscard]] Dataset fraction(double x, FractionMode mode = FractionMode::First,
                                 std::uint64_t seed = 0) const {
    if (!(x > 0.0 && x <= 1.0))
      fail<InvalidArgument>("Dataset::fraction", "fraction", x, "in (0, 1]");
    const auto e = static_cast<Index>(episodes_.size());
    if (mode == FractionMode::Reference) return select_episodes(reference_subset(e, x));
    const Index k =
        std::clamp<Index>(static_cast<Index>(std::ceil(x * static_cast<double>(e) - 1e-9)), 1, e);
    std::vector<Index> ids(static_cast<std::size_t>(e));
    for (Index i = 0; i < e; ++i) ids[static_cast<std::size_t>(i)] = i;
    if (mode == FractionMode::Random) {  // partial Fisher-Yates: the first k are a uniform subset
      Rng rng(seed);
      for (Index i = 0; i < k; ++i) {
        const auto j = i + static_cast<Index>(rng.below(static_cast<std::uint64_t>(e - i)));
        std::swap(ids[static_cast<std::size_t>(i)], ids[static_cast<std::size_t>(j)]);
      }
    }
    ids.resize(static_cast<std::size_t>(k));
    std::sort(ids.begin(), ids.end());
    return select_episodes(ids);
  }

  /// Non-fatal findings (both flags on one step, unterminated tail, synthesized timeouts, ...).
  [[nodiscard]] const std::vector<std::string>& problems() const { return problems_; }
  void add_problem(std::string p) { problems_.push_back(std::move(p)); }

  /// Per-step extras: not under `metadata/`, rank >= 1 and first dimension N.
  [[nodiscard]] bool is_per_step(const std::string& key, const NdArray& a) const {
    return key.rfind("metadata/", 0) != 0 && a.dtype != DType::String && !a.shape.empty() &&
           a.shape[0] == static_cast<std::size_t>(size());
  }

 private:
  void synthesize_timeouts() {
    a_.timeouts.assign(static_cast<std::size_t>(size()), 0);
    if (a_.max_episode_steps <= 0) return;
    Index step = 0;  // d4rl: final_timestep = (episode_step == max_episode_steps - 1)
    for (std::size_t i = 0; i < a_.timeouts.size(); ++i) {
      const bool final_step = step == a_.max_episode_steps - 1;
      a_.timeouts[i] = final_step ? 1 : 0;
      step = (a_.terminals[i] || final_step) ? 0 : step + 1;
    }
    problems_.push_back("no timeouts key: timeouts synthesized every " +
                        std::to_string(a_.max_episode_steps) + " steps");
  }
  void build_episodes() {
    Index start = 0, both = 0;
    double ret = 0.0;
    for (Index i = 0; i < size(); ++i) {
      ret += a_.rewards[i];
      const bool term = a_.terminals[static_cast<std::size_t>(i)] != 0,
                 tout = a_.timeouts[static_cast<std::size_t>(i)] != 0;
      both += term && tout;
      if (term || tout || i + 1 == size()) {
        episodes_.push_back({start, i + 1 - start, term, tout, ret});
        start = i + 1;
        ret = 0.0;
      }
    }
    if (both > 0)
      problems_.push_back(std::to_string(both) + " steps have both terminal and timeout set");
    if (!episodes_.back().complete())
      problems_.push_back("last episode (" + std::to_string(episodes_.back().length) +
                          " steps) ends with neither terminal nor timeout");
  }
  [[nodiscard]] Dataset select_rows(const std::vector<Index>& rows) const {
    DatasetArrays b;
    const auto m = static_cast<Index>(rows.size());
    b.observations.resize(m, obs_dim());
    b.actions.resize(m, act_dim());
    b.rewards.resize(m);
    if (a_.next_observations) b.next_observations = Mat<float>(m, obs_dim());
    for (Index k = 0; k < m; ++k) {
      const Index i = rows[static_cast<std::size_t>(k)];
      b.observations.row(k) = a_.observations.row(i);
      b.actions.row(k) = a_.actions.row(i);
      b.rewards[k] = a_.rewards[i];
      b.terminals.push_back(a_.terminals[static_cast<std::size_t>(i)]);
      b.timeouts.push_back(a_.timeouts[static_cast<std::size_t>(i)]);  // possibly synthesized
      if (a_.next_observations) b.next_observations->row(k) = a_.next_observations->row(i);
    }
    for (const auto& [key, arr] : a_.extras) {
      if (!is_per_step(key, arr)) {
        b.extras.emplace(key, arr);
        continue;
      }
      NdArray s = arr;
      s.shape[0] = rows.size();
      const std::size_t row_bytes = arr.bytes.size() / arr.shape[0];
      s.bytes.resize(rows.size() * row_bytes);
      for (std::size_t k = 0; k < rows.size(); ++k)
        std::copy_n(arr.bytes.begin() +
                        static_cast<std::ptrdiff_t>(static_cast<std::size_t>(rows[k]) * row_bytes),
                    row_bytes, s.bytes.begin() + static_cast<std::ptrdiff_t>(k * row_bytes));
      b.extras.emplace(key, std::move(s));
    }
    Dataset out(std::move(b));
    out.has_timeouts_ = has_timeouts_;
    return out;
  }

  DatasetArrays a_;
  bool has_timeouts_ = true;
  std::vector<Episode> episodes_;
  std::vector<std::string> problems_;
};

inline auto Transitions::observation(Index k) const { return d_->observations().row(row(k)); }
inline auto Transitions::next_observation(Index k) const {
  return d_->observations().row(row(k) + 1);
}
inline auto Transitions::action(Index k) const { return d_->actions().row(row(k)); }
inline float Transitions::reward(Index k) const { return d_->rewards()[row(k)]; }
inline bool Transitions::done(Index k) const {
  return d_->terminals()[static_cast<std::size_t>(row(k))] != 0;
}

}  // namespace synthrl
