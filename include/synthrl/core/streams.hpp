#pragma once
/// @file core/streams.hpp
/// The stream ids of `Rng(seed, stream)` that the trainers and runs draw from, named once. A
/// stream is part of a run's numbers: changing one changes every golden value and checkpoint
/// that depends on it, and a reader that rebuilds a run's initial weights (run/load_run.hpp) must
/// use the run's own stream.
///
///   stream            id        drawn by
///   kCqlInit          1         CQL critics and actor (train cql; pretrain cql starts from it too)
///   kCqlTrain         2         CQL minibatch indices and policy noise
///   kForwardDynamics  3         forward-dynamics minibatches (pretrain cql)
///   kPretrainDropout  3         GPT pre-training dropout masks (pretrain gpt)
///   kTokenOrder       7         the shuffled row order of a token file (pretrain gpt)
///   kGptInit          11        GPT LM initial weights (pretrain gpt)
///   kDtInit           13        DT initial weights (train dt; a pre-trained DT draws the LM first)
///   kDtDropout        1         DT dropout masks
///   kDtBatchBase      2^32      DT batch of update u: stream kDtBatchBase + u
/// Streams of different seeds or ids are independent (PCG64 streams, core/rng.hpp), so equal ids
/// of unrelated trainers (kCqlInit, kDtDropout) do not interact.

#include <cstdint>

namespace synthrl::streams {

inline constexpr std::uint64_t kCqlInit = 1;
inline constexpr std::uint64_t kCqlTrain = 2;
inline constexpr std::uint64_t kForwardDynamics = 3;
inline constexpr std::uint64_t kPretrainDropout = 3;
inline constexpr std::uint64_t kTokenOrder = 7;
inline constexpr std::uint64_t kGptInit = 11;
inline constexpr std::uint64_t kDtInit = 13;
inline constexpr std::uint64_t kDtDropout = 1;
inline constexpr std::uint64_t kDtBatchBase = std::uint64_t{1} << 32;

}  // namespace synthrl::streams
