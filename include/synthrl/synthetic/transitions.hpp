#pragma once
/// @file synthetic/transitions.hpp
/// IID transitions, identity and mapping targets, and the index-to-vector tables that turn
/// (state, action) ids into the continuous inputs of the CQL critic (docs/reference.md 4).
///
///   IndexTables      : RandomState(0): S_vec = float32(2 rand(S, dS) - 1), then
///                      A_vec = float32(2 rand(A, dA) - 1) from the same stream (state table first)
///   IidTransitions   : RandomState(seed): s = randint(S, size=N), one more randint(S) for the last
///                      next state, a = randint(A, size=N); s'_i = s_{i+1}. (The reference drew
///                      these unseeded; synthrl seeds them.) Fast mode: Rng streams instead.
///   IdentityTransitions : target of (s, a) = (s, a), i.e. the vector concat(S_vec[s], A_vec[a])
///   MappingTransitions  : target of (s, a) = (s2, a2) = divmod(m[s A + a], A) with
///                      m = RandomState(map_seed).permutation(S A): a fixed one-to-one map of
///                      pairs, target vector concat(S_vec[s2], A_vec[a2])

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/random_state.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/synthetic/concepts.hpp"
#include "synthrl/synthetic/sampling.hpp"

namespace synthrl {

/// The fixed random vectors of every state and action id.
class IndexTables {
 public:
  /// Tables for S states of dimension dS and A actions of dimension dA, from RandomState(seed).
  IndexTables(Index S, Index A, Index dS, Index dA, std::uint32_t seed = 0) {
    const char* where = "IndexTables::IndexTables";
    require(S >= 1 && A >= 1, where, "states and actions", std::min(S, A), ">= 1");
    require(dS >= 1 && dA >= 1, where, "state_dim and action_dim", std::min(dS, dA), ">= 1");
    np::RandomState rs(seed);
    std::vector<double> u(static_cast<std::size_t>(std::max(S * dS, A * dA)));
    states_.resize(S, dS);
    rs.rand(u.data(), S * dS);
    for (Index i = 0; i < S * dS; ++i)
      states_.data()[i] = static_cast<float>(2.0 * u[static_cast<std::size_t>(i)] - 1.0);
    actions_.resize(A, dA);
    rs.rand(u.data(), A * dA);
    for (Index i = 0; i < A * dA; ++i)
      actions_.data()[i] = static_cast<float>(2.0 * u[static_cast<std::size_t>(i)] - 1.0);
  }
  /// (S, dS)
  const Mat<float>& states() const { return states_; }
  /// (A, dA)
  const Mat<float>& actions() const { return actions_; }

  /// Rows of the tables for id arrays. ids: (N,) -> out (N, dS) / (N, dA)
  void state_vectors(std::span<const std::int32_t> ids, Mat<float>& out) const {
    gather("IndexTables::state_vectors", states_, ids, out);
  }
  void action_vectors(std::span<const std::int32_t> ids, Mat<float>& out) const {
    gather("IndexTables::action_vectors", actions_, ids, out);
  }
  /// concat(S_vec[s], A_vec[a]) per row. out: (N, dS + dA)
  void pair_vectors(std::span<const std::int32_t> s, std::span<const std::int32_t> a,
                    Mat<float>& out) const {
    require(s.size() == a.size(), "IndexTables::pair_vectors", "actions length", a.size(),
            s.size());
    const Index dS = states_.cols(), dA = actions_.cols();
    out.resize(static_cast<Index>(s.size()), dS + dA);
    for (Index i = 0; i < out.rows(); ++i) {
      const auto si = s[static_cast<std::size_t>(i)], ai = a[static_cast<std::size_t>(i)];
      check_id("IndexTables::pair_vectors", "state", si, states_.rows());
      check_id("IndexTables::pair_vectors", "action", ai, actions_.rows());
      out.row(i).head(dS) = states_.row(si);
      out.row(i).tail(dA) = actions_.row(ai);
    }
  }

 private:
  static void check_id(const char* where, const char* what, std::int32_t id, Index n) {
    require<OutOfRange>(id >= 0 && id < n, where, what, id, "in [0, " + std::to_string(n) + ")");
  }
  static void gather(const char* where, const Mat<float>& t, std::span<const std::int32_t> ids,
                     Mat<float>& out) {
    out.resize(static_cast<Index>(ids.size()), t.cols());
    for (Index i = 0; i < out.rows(); ++i) {
      const auto id = ids[static_cast<std::size_t>(i)];
      check_id(where, "id", id, t.rows());
      out.row(i) = t.row(id);
    }
  }
  Mat<float> states_;   // (S, dS)
  Mat<float> actions_;  // (A, dA)
};

/// Parameters of the IID transitions.
struct IidTransitionsConfig {
  Index states = 100;     ///< S
  Index actions = 100;    ///< A
  Index count = 1000000;  ///< N transitions (the reference: 10^6)
  std::uint32_t seed = 0;
};

/// IID transitions: s, a uniform, s' = the next s. A finite data set of `count` transitions,
/// generated at construction (12 bytes per transition); `next()` wraps around.
/// @tparam Policy  SamplingPolicy
template <SamplingPolicy Policy = ExactSampling>
class IidTransitions {
 public:
  explicit IidTransitions(const IidTransitionsConfig& cfg) : cfg_(cfg) {
    const char* where = "IidTransitions::IidTransitions";
    require(cfg.states >= 1 && cfg.states <= std::numeric_limits<std::int32_t>::max(), where,
            "states", cfg.states, "in [1, 2^31-1]");
    require(cfg.actions >= 1 && cfg.actions <= std::numeric_limits<std::int32_t>::max(), where,
            "actions", cfg.actions, "in [1, 2^31-1]");
    require(cfg.count >= 1, where, "count", cfg.count, ">= 1");
    const auto N = static_cast<std::size_t>(cfg.count);
    s_.resize(N);
    a_.resize(N);
    s2_.resize(N);
    if constexpr (kReferenceSampling<Policy>) {
      np::RandomState rs(cfg.seed);
      std::vector<std::int64_t> tmp(N);
      rs.randint(cfg.states, tmp.data(), cfg.count);
      for (std::size_t i = 0; i < N; ++i) s_[i] = static_cast<std::int32_t>(tmp[i]);
      const auto last = static_cast<std::int32_t>(rs.randint(cfg.states));
      rs.randint(cfg.actions, tmp.data(), cfg.count);
      for (std::size_t i = 0; i < N; ++i) a_[i] = static_cast<std::int32_t>(tmp[i]);
      for (std::size_t i = 0; i + 1 < N; ++i) s2_[i] = s_[i + 1];
      s2_[N - 1] = last;
    } else {
      Rng rs(cfg.seed, 0x696964ULL), ra(cfg.seed, 0x696965ULL);
      for (std::size_t i = 0; i < N; ++i)
        s_[i] = static_cast<std::int32_t>(rs.below(static_cast<std::uint64_t>(cfg.states)));
      const auto last = static_cast<std::int32_t>(rs.below(static_cast<std::uint64_t>(cfg.states)));
      for (std::size_t i = 0; i < N; ++i)
        a_[i] = static_cast<std::int32_t>(ra.below(static_cast<std::uint64_t>(cfg.actions)));
      for (std::size_t i = 0; i + 1 < N; ++i) s2_[i] = s_[i + 1];
      s2_[N - 1] = last;
    }
  }
  Index state_count() const { return cfg_.states; }
  Index action_count() const { return cfg_.actions; }
  Index size() const { return cfg_.count; }
  const std::vector<std::int32_t>& states() const { return s_; }
  const std::vector<std::int32_t>& actions() const { return a_; }
  const std::vector<std::int32_t>& next_states() const { return s2_; }

  /// The next s.size() transitions (wrapping around). s, a, s2: (n,)
  void next(std::span<std::int32_t> s, std::span<std::int32_t> a, std::span<std::int32_t> s2) {
    require(a.size() == s.size() && s2.size() == s.size(), "IidTransitions::next", "buffer sizes",
            a.size(), s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
      const auto k = static_cast<std::size_t>(position_++ % cfg_.count);
      s[i] = s_[k];
      a[i] = a_[k];
      s2[i] = s2_[k];
    }
  }
  void seek(Index index) {
    require(index >= 0, "IidTransitions::seek", "index", index, ">= 0");
    position_ = index;
  }

 private:
  IidTransitionsConfig cfg_;
  std::vector<std::int32_t> s_, a_, s2_;  // (N,)
  Index position_ = 0;
};

/// The fixed one-to-one map of (s, a) pairs: m = RandomState(seed).permutation(S A). (S A,)
inline std::vector<std::int32_t> make_pair_map(Index S, Index A, std::uint32_t seed) {
  require(S >= 1 && A >= 1 &&
              static_cast<double>(S) * static_cast<double>(A) <=
                  static_cast<double>(std::numeric_limits<std::int32_t>::max()),
          "make_pair_map", "states * actions", static_cast<double>(S) * static_cast<double>(A),
          "in [1, 2^31-1]");
  np::RandomState rs(seed);
  const auto perm = rs.permutation(S * A);
  return std::vector<std::int32_t>(perm.begin(), perm.end());
}

/// Transitions from `Source` with the identity target (s, a).
/// @tparam Source  TransitionSource
template <TransitionSource Source>
class IdentityTransitions {
 public:
  explicit IdentityTransitions(Source source) : src_(std::move(source)) {}
  Index state_count() const { return src_.state_count(); }
  Index action_count() const { return src_.action_count(); }
  void next(std::span<std::int32_t> s, std::span<std::int32_t> a, std::span<std::int32_t> s2) {
    src_.next(s, a, s2);
  }
  /// Target ids of (s, a): (s, a) itself. ts, ta: (n,)
  void targets(std::span<const std::int32_t> s, std::span<const std::int32_t> a,
               std::span<std::int32_t> ts, std::span<std::int32_t> ta) const {
    require(ts.size() == s.size() && ta.size() == a.size() && a.size() == s.size(),
            "IdentityTransitions::targets", "buffer sizes", ts.size(), s.size());
    std::copy(s.begin(), s.end(), ts.begin());
    std::copy(a.begin(), a.end(), ta.begin());
  }
  void seek(Index index) { src_.seek(index); }
  Source& source() { return src_; }

 private:
  Source src_;
};

/// Transitions from `Source` with the target pair (s2, a2) = divmod(m[s A + a], A).
/// @tparam Source  TransitionSource
template <TransitionSource Source>
class MappingTransitions {
 public:
  MappingTransitions(Source source, std::uint32_t map_seed)
      : src_(std::move(source)),
        map_(make_pair_map(src_.state_count(), src_.action_count(), map_seed)) {}
  Index state_count() const { return src_.state_count(); }
  Index action_count() const { return src_.action_count(); }
  const std::vector<std::int32_t>& map() const { return map_; }
  void next(std::span<std::int32_t> s, std::span<std::int32_t> a, std::span<std::int32_t> s2) {
    src_.next(s, a, s2);
  }
  /// Target ids of (s, a). ts, ta: (n,)
  void targets(std::span<const std::int32_t> s, std::span<const std::int32_t> a,
               std::span<std::int32_t> ts, std::span<std::int32_t> ta) const {
    require(ts.size() == s.size() && ta.size() == a.size() && a.size() == s.size(),
            "MappingTransitions::targets", "buffer sizes", ts.size(), s.size());
    const Index A = src_.action_count(), S = src_.state_count();
    for (std::size_t i = 0; i < s.size(); ++i) {
      require<OutOfRange>(s[i] >= 0 && s[i] < S && a[i] >= 0 && a[i] < A,
                          "MappingTransitions::targets", "pair", Index{s[i]} * A + a[i],
                          "in [0, states * actions)");
      const Index m = map_[static_cast<std::size_t>(Index{s[i]} * A + a[i])];
      ts[i] = static_cast<std::int32_t>(m / A);
      ta[i] = static_cast<std::int32_t>(m % A);
    }
  }
  void seek(Index index) { src_.seek(index); }
  Source& source() { return src_; }

 private:
  Source src_;
  std::vector<std::int32_t> map_;  // (S A,)
};

}  // namespace synthrl
