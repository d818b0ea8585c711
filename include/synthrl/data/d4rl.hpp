#pragma once
/// @file data/d4rl.hpp
/// The D4RL HDF5 layout (needs `synthrl::hdf5`). Reading mirrors d4rl.OfflineEnv.get_dataset:
/// every HDF5 dataset of the file is loaded, keyed by its path; `observations`, `actions`,
/// `rewards`, `terminals` are required; `(N, 1)` rewards/terminals/timeouts are squeezed.
///
///   observations, actions, next_observations : any float/int dtype -> float32 (float64 replay
///                                              files are rounded to nearest float32)
///   rewards                                  : (N) or (N, 1) -> (N) float32
///   terminals, timeouts                      : bool enum or numbers that are exactly 0/1
///   everything else (infos/*, metadata/*)    : kept bit-exact in Dataset::extras()
///
/// Writing produces what D4RL's collect_data.py writes: float32 arrays and bool enums, gzip
/// (level 4 by default) for arrays, extras in their own dtype, scalar strings fixed-length.

#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/io/hdf5.hpp"

namespace synthrl {

/// Options for reading a D4RL file.
struct D4rlReadOptions {
  /// Used only when the file has no `timeouts` key (D4RL's env._max_episode_steps fallback).
  Index max_episode_steps = 0;
};

/// Options for writing a D4RL file.
struct D4rlWriteOptions {
  int gzip = 4;              ///< 0 = uncompressed
  bool write_extras = true;  ///< infos/*, metadata/* and other kept keys
};

namespace detail {

inline const char* const kD4rlCore[] = {"observations", "actions",  "rewards",
                                        "terminals",    "timeouts", "next_observations"};

inline bool is_d4rl_core(const std::string& key) {
  for (const char* k : kD4rlCore)
    if (key == k) return true;
  return false;
}

/// A rank-2 float32 matrix from `key` (rank 1 becomes one column when `allow_vector`).
inline Mat<float> read_d4rl_matrix(const h5::Group& root, const std::string& key, bool allow_vector,
                                   std::vector<std::string>& notes) {
  const auto ds = root.dataset(key);
  const auto shape = ds.shape();
  const DType t = ds.dtype();
  if (t == DType::String)
    fail<DataError>("read_d4rl", key + " dtype", "string", "a numeric type ('" + ds.file() + "')");
  if (!(shape.size() == 2 || (allow_vector && shape.size() == 1)))
    fail<DataError>("read_d4rl", key + " rank", shape.size(),
                    std::string(allow_vector ? "1 or 2" : "2") + " ('" + ds.file() + "')");
  if (t != DType::Float32) notes.push_back(key + ": " + dtype_name(t) + " converted to float32");
  return ds.read_matrix<float>();  // refuses sizes the file cannot hold
}

/// A per-step vector (N) or (N, 1) from `key`.
inline h5::Dataset open_step_vector(const h5::Group& root, const std::string& key) {
  auto ds = root.dataset(key);
  const auto s = ds.shape();
  if (!(s.size() == 1 || (s.size() == 2 && s[1] == 1)))
    fail<DataError>("read_d4rl", key + " shape",
                    s.size() == 2 ? "(" + std::to_string(s[0]) + ", " + std::to_string(s[1]) + ")"
                                  : "rank " + std::to_string(s.size()),
                    "(N) or (N, 1) ('" + ds.file() + "')");
  return ds;
}

/// Flags: bool enums, or numbers that are exactly 0 or 1 (anything else is an error, not
/// truncated).
inline std::vector<std::uint8_t> read_d4rl_flags(const h5::Group& root, const std::string& key) {
  const auto ds = open_step_vector(root, key);
  if (ds.dtype() == DType::Bool) return ds.read_bool();
  const auto v = ds.read<double>();
  std::vector<std::uint8_t> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] != 0.0 && v[i] != 1.0)
      fail<DataError>("read_d4rl", key + "[" + std::to_string(i) + "]", v[i],
                      "0 or 1 ('" + ds.file() + "')");
    out[i] = v[i] != 0.0;
  }
  return out;
}

}  // namespace detail

/// True if `root` looks like a D4RL file (has an `observations` dataset).
inline bool is_d4rl_layout(const h5::Group& root) {
  return root.exists("observations") && root.kind("observations") == h5::Kind::Dataset;
}

/// Reads a D4RL-layout HDF5 file into one float32 Dataset (see file header).
inline Dataset read_d4rl(const std::string& path, const D4rlReadOptions& opt = {}) {
  const auto file = h5::File::open(path);
  const auto& root = file.root();
  const auto members = root.visit();
  if (members.empty()) fail<DataError>("read_d4rl", "empty file (no datasets) '" + path + "'");
  for (const char* key : {"observations", "actions", "rewards", "terminals"})
    if (!root.exists(key))
      fail<DataError>("read_d4rl", std::string("missing key '") + key + "' in '" + path + "'");
  std::vector<std::string> notes;
  DatasetArrays a;
  a.observations = detail::read_d4rl_matrix(root, "observations", false, notes);
  a.actions = detail::read_d4rl_matrix(root, "actions", true, notes);
  {
    const auto ds = detail::open_step_vector(root, "rewards");
    if (ds.shape().size() == 2) notes.push_back("rewards: (N, 1) squeezed to (N)");
    if (ds.dtype() != DType::Float32)
      notes.push_back(std::string("rewards: ") + dtype_name(ds.dtype()) + " converted to float32");
    a.rewards.resize(static_cast<Index>(ds.size()));
    ds.read_into(a.rewards.data(), static_cast<std::size_t>(a.rewards.size()));
  }
  a.terminals = detail::read_d4rl_flags(root, "terminals");
  if (root.exists("timeouts")) a.timeouts = detail::read_d4rl_flags(root, "timeouts");
  if (root.exists("next_observations"))
    a.next_observations = detail::read_d4rl_matrix(root, "next_observations", false, notes);
  a.max_episode_steps = opt.max_episode_steps;
  for (const auto& m : members) {
    if (m.kind != h5::Kind::Dataset || detail::is_d4rl_core(m.path)) continue;
    const auto ds = root.dataset(m.path);
    if (!ds.type().supported()) {
      notes.push_back(m.path + ": skipped (unsupported dtype " + ds.type().name() + ")");
      continue;
    }
    if (ds.dtype() == DType::String && ds.size() != 1) {
      notes.push_back(m.path + ": skipped (array of strings)");
      continue;
    }
    a.extras.emplace(m.path, ds.read_array());
  }
  Dataset d(std::move(a));
  if (!root.exists("timeouts")) d.add_problem("no timeouts key");
  for (auto& n : notes) d.add_problem(std::move(n));
  return d;
}

/// Writes `d` in the D4RL layout, atomically (temp file + rename).
inline void write_d4rl(const std::string& path, const Dataset& d,
                       const D4rlWriteOptions& opt = {}) {
  auto file = h5::File::create(path);
  const auto& root = file.root();
  const h5::WriteOptions z{opt.gzip, 0};
  const auto n = static_cast<std::size_t>(d.size());
  root.write("observations", d.observations(), z);
  root.write("actions", d.actions(), z);
  root.write("rewards", d.rewards().data(), h5::Shape{n}, z);
  root.write_bool("terminals", d.terminals().data(), h5::Shape{n}, z);
  if (d.has_timeouts()) root.write_bool("timeouts", d.timeouts().data(), h5::Shape{n}, z);
  if (d.has_next_observations()) root.write("next_observations", d.next_observations(), z);
  if (opt.write_extras)
    for (const auto& [key, arr] : d.extras())
      root.write_array(key, arr, arr.shape.empty() ? h5::WriteOptions{} : z);
  file.commit();
}

}  // namespace synthrl
