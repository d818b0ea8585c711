#pragma once
/// @file run/checkpoint_names.hpp
/// The names inside a run's checkpoint.h5 (io/checkpoint.hpp), written by the runs of run/ and
/// read back by resume and by run/load_run.hpp:
///
///   entry            kind        runs
///   update           counter     every run: updates done
///   milliseconds     counter     train dt, pretrain gpt: wall time at the checkpoint
///   config           attribute   every run: config.json's text
///   kind             attribute   train cql "cql", pretrain cql "cql_pretrain"
///   data_fraction    attribute   train cql, train dt: the fraction of the episodes (shortest
///   decimal) fraction_mode    attribute   train cql, train dt: "first", "random" (or "reference")
///   model            module      train dt (a DT), pretrain gpt (a GptLm; counters lm.*)
///   optimizer        optimiser   train dt, pretrain gpt
///   dropout_rng      Rng         train dt, pretrain gpt
///   rng              Rng         train cql (minibatches), pretrain cql (forward-dynamics batches)
///   qf1, qf2         module      train cql, pretrain cql: the critics (train cql: every module
///                                of CqlLearner::visit_modules)
///   qf_opt           optimiser   pretrain cql: the critics' optimiser

#include <cstdint>

#include "synthrl/io/checkpoint.hpp"

namespace synthrl::ckpt {

inline constexpr const char* kUpdate = "update";
inline constexpr const char* kMilliseconds = "milliseconds";
inline constexpr const char* kConfig = "config";
inline constexpr const char* kKind = "kind";
inline constexpr const char* kDataFraction = "data_fraction";
inline constexpr const char* kFractionMode = "fraction_mode";
inline constexpr const char* kModel = "model";
inline constexpr const char* kOptimizer = "optimizer";
inline constexpr const char* kDropoutRng = "dropout_rng";
inline constexpr const char* kRng = "rng";
inline constexpr const char* kCritic1 = "qf1";
inline constexpr const char* kCritic2 = "qf2";
inline constexpr const char* kCriticOptimizer = "qf_opt";

/// Values of the `kind` attribute.
inline constexpr const char* kKindCql = "cql";
inline constexpr const char* kKindCqlPretrain = "cql_pretrain";

/// The update counter of a checkpoint, in [0, kMaxCheckpointUpdates].
inline std::int64_t read_update(const CheckpointReader& r) {
  return r.counter(kUpdate, 0, kMaxCheckpointUpdates);
}

}  // namespace synthrl::ckpt
