#pragma once
/// @file run/data_fraction.hpp
/// The data a run trains on, as its checkpoint records it: `data_fraction` (shortest decimal of
/// the fraction x in (0, 1] of the episodes, Dataset::fraction) and `fraction_mode` ("first",
/// "random", or "reference" for `train cql`'s transition subset). A checkpoint without them used
/// all the data, "first". Resuming with different values is an error (train cql, train dt).

#include <string>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/format.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/run/checkpoint_names.hpp"

namespace synthrl {

/// (name, text) string attributes of a checkpoint.
using CheckpointAttrs = std::vector<std::pair<std::string, std::string>>;

/// Resuming must train on the same data: InvalidArgument when the checkpoint `r` records a
/// different fraction or mode (checkpoints without the attributes used all the data, "first").
/// `where` names the run in the message.
inline void check_resume_fraction(const CheckpointReader& r, const char* where, double fraction,
                                  FractionMode mode) {
  const std::string f =
      r.has_attr(ckpt::kDataFraction) ? r.attr(ckpt::kDataFraction) : shortest_decimal(1.0);
  const std::string m = r.has_attr(ckpt::kFractionMode) ? r.attr(ckpt::kFractionMode) : "first";
  if (f != shortest_decimal(fraction) || m != fraction_mode_name(mode))
    fail<InvalidArgument>(where, "data fraction on resume",
                          shortest_decimal(fraction) + " " + fraction_mode_name(mode),
                          f + " " + m + " (as recorded in " + r.path() + ")");
}

/// The attributes that record the data a run trains on (config.json records them too).
inline CheckpointAttrs data_fraction_attrs(double fraction, FractionMode mode) {
  return {{ckpt::kDataFraction, shortest_decimal(fraction)},
          {ckpt::kFractionMode, fraction_mode_name(mode)}};
}

}  // namespace synthrl
