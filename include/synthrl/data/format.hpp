#pragma once
/// @file data/format.hpp
/// Layout detection and format-independent load/save/describe (needs `synthrl::hdf5`).
///   D4RL   : one HDF5 file with an `observations` dataset at the root;
///   Minari : a directory with data/main_data.hdf5, or that file (root groups episode_{i}).

#include <filesystem>
#include <string>
#include <vector>

#include "synthrl/data/d4rl.hpp"
#include "synthrl/data/minari.hpp"

namespace synthrl {

enum class DataFormat { D4rl, Minari };

inline const char* format_name(DataFormat f) { return f == DataFormat::D4rl ? "d4rl" : "minari"; }

/// The HDF5 file behind `path` (a Minari directory resolves to its main_data.hdf5).
inline std::string dataset_hdf5_path(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec) ? MinariPaths::resolve(path).hdf5 : path;
}

/// Detects the layout; IoError/DataError for unreadable files or neither layout.
inline DataFormat detect_format(const std::string& path) {
  const auto file = h5::File::open(dataset_hdf5_path(path));
  if (is_d4rl_layout(file.root())) return DataFormat::D4rl;
  if (is_minari_layout(file.root())) return DataFormat::Minari;
  throw DataError(
      "detect_format: neither D4RL (no 'observations' dataset) nor Minari (no 'episode_0' group) "
      "layout '" +
      path + "'");
}

/// Loads either layout into one Dataset.
inline Dataset load_dataset(const std::string& path, const D4rlReadOptions& opt = {}) {
  return detect_format(path) == DataFormat::D4rl ? read_d4rl(path, opt) : read_minari(path);
}

/// One stored dataset of a file: path, shape, dtype name.
struct MemberSummary {
  std::string path;
  std::vector<std::size_t> shape;
  std::string dtype;
};

/// Every dataset of the file. For Minari, members of episode groups are merged per relative
/// path ("episode_*/observations") with rows summed over episodes.
inline std::vector<MemberSummary> describe_members(const std::string& path) {
  const auto file = h5::File::open(dataset_hdf5_path(path));
  std::vector<MemberSummary> out;
  for (const auto& m : file.root().visit()) {
    if (m.kind != h5::Kind::Dataset) continue;
    const auto ds = file.root().dataset(m.path);
    MemberSummary s{m.path, ds.shape(), ds.type().name()};
    const auto slash = m.path.find('/');
    if (m.path.rfind("episode_", 0) == 0 && slash != std::string::npos) {
      s.path = "episode_*" + m.path.substr(slash);
      auto it = std::find_if(out.begin(), out.end(),
                             [&](const MemberSummary& o) { return o.path == s.path; });
      if (it != out.end()) {
        if (!it->shape.empty() && !s.shape.empty()) it->shape[0] += s.shape[0];
        continue;
      }
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace synthrl
