#pragma once
// `--data-fraction X` and `--fraction-mode first|random|reference` of `train cql` and `train dt`:
// the paper's data-ratio study (fine-tuning on a fraction x of the offline data; FractionMode in
// data/dataset.hpp).
#include <CLI/CLI.hpp>

#include <exception>
#include <string>

#include "synthrl/data/dataset.hpp"

namespace synthrl::app {

/// Accepts a number in (0, 1]; anything else is a usage error naming the value.
inline CLI::Validator fraction_validator() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        try {
          std::size_t used = 0;
          const double x = std::stod(s, &used);
          if (used == s.size() && x > 0.0 && x <= 1.0) return {};
        } catch (const std::exception&) {
        }
        return "fraction (got " + s + ", expected a number in (0, 1])";
      },
      "FRACTION in (0, 1]");
}

/// Adds both options to a `train` sub-command; `mode` holds "first" or "random".
inline void add_fraction_options(CLI::App* cmd, double& fraction, std::string& mode) {
  cmd->add_option(
         "--data-fraction", fraction,
         "Fine-tune on this fraction of the dataset's episodes: ceil(x * episodes), at least 1")
      ->capture_default_str()
      ->check(fraction_validator());
  cmd->add_option(
         "--fraction-mode", mode,
         "first: the first episodes in file order; random: a uniform subset drawn with --seed; "
         "reference: the paper's rule, one subset for every seed (np.random.seed(0), int(x * n) "
         "of the n trajectories for DT, of the n transitions for CQL)")
      ->capture_default_str()
      ->check(CLI::IsMember({"first", "random", "reference"}));
}

inline FractionMode fraction_mode_of(const std::string& mode) { return parse_fraction_mode(mode); }

}  // namespace synthrl::app
