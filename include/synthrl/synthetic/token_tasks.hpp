#pragma once
/// @file synthetic/token_tasks.hpp
/// Identity and token-mapping tasks (paper appendix "Other DT Pre-training Strategies";
/// docs/reference.md 1.3: the reference generator is lost, so synthrl defines them here).
///
///   IdentityTask : target_t = x_t             (predict the current token)
///   MappingTask  : target_t = m(x_t), m an injection [0, V) -> [0, V2), V2 >= V:
///                  m = RandomState(map_seed).permutation(V2)[:V]   (numpy legacy permutation)
/// The inputs come from any TokenSource (the paper used IID tokens, V = 3500).

#include <cstdint>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/random_state.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/synthetic/concepts.hpp"

namespace synthrl {

/// The fixed one-to-one map of MappingTask: the first V entries of a seeded permutation of
/// [0, V2). (V,)
inline std::vector<std::int32_t> make_token_map(Index V, Index V2, std::uint32_t seed) {
  require(V >= 1, "make_token_map", "states", V, ">= 1");
  require(V2 >= V && V2 <= std::numeric_limits<std::int32_t>::max(), "make_token_map",
          "target_states", V2, ">= states (" + std::to_string(V) + ") and < 2^31");
  np::RandomState rs(seed);
  const auto perm = rs.permutation(V2);
  return std::vector<std::int32_t>(perm.begin(), perm.begin() + V);
}

/// Input tokens from `Source`, target = the token itself.
/// @tparam Source  TokenSource
template <TokenSource Source>
class IdentityTask {
 public:
  explicit IdentityTask(Source source) : src_(std::move(source)) {}
  Index states() const { return src_.states(); }
  Index target_states() const { return src_.states(); }
  Index length() const { return src_.length(); }
  /// x, y: (N, L)
  void next(Eigen::Ref<TokenMat> x, Eigen::Ref<TokenMat> y) {
    check_same_shape("IdentityTask::next", "targets", y, x);
    src_.next(x);
    y = x;
  }
  void seek(Index sequence) { src_.seek(sequence); }
  Source& source() { return src_; }

 private:
  Source src_;
};

/// Input tokens from `Source`, target = m(token) for a fixed seeded injection m.
/// @tparam Source  TokenSource
template <TokenSource Source>
class MappingTask {
 public:
  /// `target_states` = V2 >= V; the map is make_token_map(V, V2, map_seed).
  MappingTask(Source source, Index target_states, std::uint32_t map_seed)
      : src_(std::move(source)),
        map_(make_token_map(src_.states(), target_states, map_seed)),
        v2_(target_states) {}
  Index states() const { return src_.states(); }
  Index target_states() const { return v2_; }
  Index length() const { return src_.length(); }
  /// The map m. (V,)
  const std::vector<std::int32_t>& map() const { return map_; }
  /// x, y: (N, L)
  void next(Eigen::Ref<TokenMat> x, Eigen::Ref<TokenMat> y) {
    check_same_shape("MappingTask::next", "targets", y, x);
    src_.next(x);
    for (Index r = 0; r < x.rows(); ++r)
      for (Index c = 0; c < x.cols(); ++c) y(r, c) = map_[static_cast<std::size_t>(x(r, c))];
  }
  void seek(Index sequence) { src_.seek(sequence); }
  Source& source() { return src_; }

 private:
  Source src_;
  std::vector<std::int32_t> map_;  // (V,)
  Index v2_;
};

}  // namespace synthrl
