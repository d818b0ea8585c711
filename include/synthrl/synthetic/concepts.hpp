#pragma once
/// @file synthetic/concepts.hpp
/// What a pre-training loop or a file writer needs from a synthetic data source.
///
///   TokenSource        next(tokens)            fills (N, L) int32 ids in [0, states())
///   TargetTokenSource  next(tokens, targets)   plus a (N, L) target per position, ids in
///                                            [0, target_states())
///   TransitionSource   next(s, a, s2)          fills equal-length id arrays (state, action,
///                                            next state), s in [0, state_count()), a in
///                                            [0, action_count())
/// Every source continues where the last call stopped and can `seek()` to a position, so a
/// training loop can pull batches straight from the generator ("online" mode) and resume.
///
/// Feeding a pre-training loop: NextTokenTrainer (algo/pretrain/next_token.hpp) takes a
/// TokenBatchSource; `StreamBatches<Source>(source, batch, length)` makes one of any TokenSource
/// or TargetTokenSource (and `TokenRows` of a token file). ForwardDynamicsPretrainer
/// (algo/pretrain/forward_dynamics.hpp) takes the ids a TransitionSource filled, with IndexTables.

#include <concepts>
#include <cstdint>
#include <span>

#include "synthrl/core/types.hpp"

namespace synthrl {

template <class G>
concept TokenSource = requires(G& g, const G& cg, Eigen::Ref<TokenMat> out, Index pos) {
  { cg.states() } -> std::convertible_to<Index>;
  { cg.length() } -> std::convertible_to<Index>;
  g.next(out);
  g.seek(pos);
};

template <class G>
concept TargetTokenSource = requires(G& g, const G& cg, Eigen::Ref<TokenMat> x,
                                     Eigen::Ref<TokenMat> y, Index pos) {
  { cg.states() } -> std::convertible_to<Index>;
  { cg.target_states() } -> std::convertible_to<Index>;
  { cg.length() } -> std::convertible_to<Index>;
  g.next(x, y);
  g.seek(pos);
};

template <class G>
concept TransitionSource = requires(G& g, const G& cg, std::span<std::int32_t> ids, Index pos) {
  { cg.state_count() } -> std::convertible_to<Index>;
  { cg.action_count() } -> std::convertible_to<Index>;
  g.next(ids, ids, ids);
  g.seek(pos);
};

}  // namespace synthrl
