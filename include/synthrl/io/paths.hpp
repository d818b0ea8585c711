#pragma once
/// @file io/paths.hpp
/// Output paths checked against input paths before anything is written, so that no command can
/// replace the file it reads (`dataset convert x.h5 x.h5`, a Slurm script onto its sweep file):
///
///   check_outputs_not_inputs("dataset convert", {{"OUT", out}}, {{"IN", in}});
///
/// Two paths name the same file when both exist and std::filesystem::equivalent says so (hard
/// and symbolic links included), or, when one does not exist yet, when their weakly canonical
/// forms are equal. Needs only the standard library.

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "synthrl/core/check.hpp"

namespace synthrl {

/// A path with the flag (or argument name) it came from, for messages.
struct NamedPath {
  std::string flag;
  std::filesystem::path path;
};

/// True when `a` and `b` name the same file or directory (see the file header).
inline bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  namespace fs = std::filesystem;
  if (a.empty() || b.empty()) return false;
  std::error_code ea, eb;
  if (fs::exists(a, ea) && fs::exists(b, eb)) {
    std::error_code e;
    const bool same = fs::equivalent(a, b, e);
    if (!e) return same;
  }
  std::error_code ca, cb;
  const fs::path x = fs::weakly_canonical(fs::absolute(a), ca);
  const fs::path y = fs::weakly_canonical(fs::absolute(b), cb);
  return !ca && !cb && x == y;
}

/// InvalidArgument naming both flags when an output is one of the inputs. Empty paths are
/// skipped (flags not given).
inline void check_outputs_not_inputs(std::string_view where, const std::vector<NamedPath>& outputs,
                                     const std::vector<NamedPath>& inputs) {
  for (const auto& out : outputs)
    for (const auto& in : inputs)
      if (same_file(out.path, in.path))
        fail<InvalidArgument>(where, out.flag, "'" + out.path.string() + "'",
                              "a path other than the input " + in.flag + " '" + in.path.string() +
                                  "' (it would be overwritten)");
}

/// InvalidArgument unless `path` is an existing regular file: a FIFO would block a reader and
/// /dev/zero would never end. Empty paths (flags not given) are skipped.
inline void require_regular_file(std::string_view where, std::string_view flag,
                                 const std::filesystem::path& path) {
  std::error_code ec;
  if (!path.empty() && !std::filesystem::is_regular_file(path, ec))
    fail<InvalidArgument>(where, flag, "'" + path.string() + "'", "an existing regular file");
}

}  // namespace synthrl
