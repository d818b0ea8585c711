#pragma once
/// @file data/minari.hpp
/// The Minari HDF5 layout (needs `synthrl::hdf5`): `<dir>/data/main_data.hdf5` holding one group
/// `episode_{i}` per episode (ids 0, 1, ...) plus `<dir>/data/metadata.json`.
///
///   episode_{i}/observations  (T+1, obs_dim)   includes the reset observation
///   episode_{i}/actions       (T, act_dim)     (T) for one-dimensional actions
///   episode_{i}/rewards       (T) or (T, 1)
///   episode_{i}/terminations  (T) bool
///   episode_{i}/truncations   (T) bool
///   attributes: id, total_steps (+ seed, rewards_sum/mean/std/max/min written here)
///
/// Flattening to the D4RL layout (read_minari): step t of episode i gives
///   observations = obs[t], next_observations = obs[t+1], terminals = terminations[t],
///   timeouts = truncations[t].
/// An episode other than the last whose final step has neither flag set is marked as a timeout
/// (otherwise it would merge with the next episode), and this is reported in problems().
/// `infos/<key>` datasets with T or T+1 rows become extras `infos/<key>` (rows 0..T-1, aligned
/// with observations[t]); others are reported and skipped. metadata.json is kept verbatim as the
/// string extra `metadata/minari_json`. Dict/Tuple observation spaces are not supported.
///
/// D4RL -> Minari (write_minari): each episode's final observation is next_observations of its
/// last step when the dataset has next_observations. Without them it is unknown: the last
/// observation is repeated, and that is reported (the value only matters for bootstrapping on
/// timeouts; d4rl.qlearning_dataset drops those steps anyway). Extras other than per-step
/// `infos/*` (e.g. D4RL's metadata/*) have no place in the layout: they are dropped and reported.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/io/atomic_file.hpp"
#include "synthrl/io/hdf5.hpp"

namespace synthrl {

struct MinariWriteOptions {
  int gzip = 0;                          ///< Minari writes uncompressed by default
  std::string dataset_id;                ///< default: name of the output directory
  std::string minari_version = "0.5.1";  ///< layout version recorded in metadata.json
  std::string algorithm_name;            ///< optional
};

/// Where a Minari dataset lives: accepts `<dir>`, `<dir>/data` or `<dir>/data/main_data.hdf5`.
struct MinariPaths {
  std::string hdf5, metadata_json;
  static MinariPaths resolve(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::path p(path);
    if (fs::is_directory(p, ec)) {
      if (fs::is_regular_file(p / "data" / "main_data.hdf5", ec))
        p = p / "data" / "main_data.hdf5";
      else if (fs::is_regular_file(p / "main_data.hdf5", ec))
        p = p / "main_data.hdf5";
      else
        throw IoError("MinariPaths::resolve: no data/main_data.hdf5 in '" + path + "'");
    }
    return {p.string(), (p.parent_path() / "metadata.json").string()};
  }
};

namespace detail {

inline std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
    } else
      o += c;
  }
  return o;
}

inline std::string json_box(Index dim) {
  std::string lo, hi;
  for (Index i = 0; i < dim; ++i) {
    lo += (i ? ", " : "") + std::string("-Infinity");
    hi += (i ? ", " : "") + std::string("Infinity");
  }
  return R"({"type": "Box", "dtype": "float32", "shape": [)" + std::to_string(dim) +
         R"(], "low": [)" + lo + R"(], "high": [)" + hi + "]}";
}

/// Episode group names "episode_<id>" sorted by id; DataError unless ids are 0..E-1.
inline std::vector<std::string> minari_episodes(const h5::Group& root) {
  std::vector<std::pair<long long, std::string>> eps;
  for (const auto& name : root.members()) {
    if (name.rfind("episode_", 0) != 0) continue;
    const std::string num = name.substr(8);
    if (num.empty() || num.size() > 12 ||
        !std::all_of(num.begin(), num.end(), [](char c) { return c >= '0' && c <= '9'; }))
      fail<DataError>("read_minari", "episode group name '" + name + "' in '" + root.file() + "'");
    eps.emplace_back(std::stoll(num), name);
  }
  std::sort(eps.begin(), eps.end());
  std::vector<std::string> out;
  for (std::size_t i = 0; i < eps.size(); ++i) {
    if (eps[i].first != static_cast<long long>(i))
      fail<DataError>("read_minari", "episode ids", eps[i].second,
                      "episode_" + std::to_string(i) + " ('" + root.file() + "')");
    out.push_back(eps[i].second);
  }
  return out;
}

}  // namespace detail

/// True if `root` looks like Minari's main_data.hdf5 (has an `episode_0` group).
inline bool is_minari_layout(const h5::Group& root) {
  return root.exists("episode_0") && root.kind("episode_0") == h5::Kind::Group;
}

/// Reads a Minari dataset (directory or main_data.hdf5) flattened into the D4RL layout.
inline Dataset read_minari(const std::string& path) {
  const auto paths = MinariPaths::resolve(path);
  const auto file = h5::File::open(paths.hdf5);
  const auto& root = file.root();
  const auto names = detail::minari_episodes(root);
  if (names.empty())
    fail<DataError>("read_minari", "no episode_{i} groups in '" + paths.hdf5 + "'");
  std::vector<std::string> notes;
  struct Ep {
    Mat<float> obs, act;
    std::vector<float> rew;
    std::vector<std::uint8_t> term, trunc;
    std::map<std::string, NdArray> infos;
  };
  std::vector<Ep> eps;
  Index total = 0, obs_dim = -1, act_dim = -1;
  for (const auto& name : names) {
    const auto g = root.group(name);
    for (const char* key : {"observations", "actions", "rewards", "terminations", "truncations"}) {
      if (!g.exists(key))
        fail<DataError>("read_minari", std::string("missing key '") + name + "/" + key + "' in '" +
                                           paths.hdf5 + "'");
      if (g.kind(key) != h5::Kind::Dataset)
        fail<DataError>("read_minari",
                        name + "/" + key +
                            " is a group (Dict/Tuple spaces are not supported) in '" + paths.hdf5 +
                            "'");
    }
    Ep e;
    auto mat = [&](const char* key, bool allow_vector) {
      const auto ds = g.dataset(key);
      const auto s = ds.shape();
      if (!(s.size() == 2 || (allow_vector && s.size() == 1)))
        fail<DataError>("read_minari", name + "/" + key + " rank", s.size(),
                        allow_vector ? "1 or 2" : "2");
      if (ds.dtype() != DType::Float32 && notes.size() < 16)
        notes.push_back(name + "/" + key + ": " + dtype_name(ds.dtype()) + " converted to float32");
      Mat<float> m = ds.read_matrix<float>();  // refuses sizes the file cannot hold
      return m;
    };
    auto vec = [&](const char* key) {
      auto ds = g.dataset(key);
      const auto s = ds.shape();
      if (!(s.size() == 1 || (s.size() == 2 && s[1] == 1)))
        fail<DataError>("read_minari", name + "/" + key + " rank", s.size(), "(T) or (T, 1)");
      return ds;
    };
    e.obs = mat("observations", false);
    e.act = mat("actions", true);
    const Index T = e.act.rows();
    if (e.obs.rows() != T + 1)
      fail<DataError>("read_minari", name + "/observations rows", e.obs.rows(),
                      std::to_string(T + 1) + " (actions rows + 1)");
    if (obs_dim >= 0 && (e.obs.cols() != obs_dim || e.act.cols() != act_dim))
      fail<DataError>("read_minari", name + " observation/action dims",
                      shape_str(e.obs.cols(), e.act.cols()), shape_str(obs_dim, act_dim));
    obs_dim = e.obs.cols();
    act_dim = e.act.cols();
    e.rew = vec("rewards").read<float>();
    e.term = vec("terminations").read_bool();
    e.trunc = vec("truncations").read_bool();
    for (auto [key, got] : {std::pair{"rewards", e.rew.size()},
                            {"terminations", e.term.size()},
                            {"truncations", e.trunc.size()}})
      if (static_cast<Index>(got) != T)
        fail<DataError>("read_minari", name + "/" + key + " length", got,
                        std::to_string(T) + " (actions rows)");
    if (T == 0) fail<DataError>("read_minari", name + " steps", 0, ">= 1");
    if (g.has_attr("total_steps") && g.attribute("total_steps").type().supported() &&
        g.attribute("total_steps").shape().empty()) {
      const auto steps = g.read_attr<std::int64_t>("total_steps");
      if (steps != T && notes.size() < 16)
        notes.push_back(name + ": attribute total_steps = " + std::to_string(steps) + " but " +
                        std::to_string(T) + " steps stored");
    }
    if (g.exists("infos") && g.kind("infos") == h5::Kind::Group) {
      const auto ig = g.group("infos");
      for (const auto& m : ig.visit()) {
        if (m.kind != h5::Kind::Dataset) continue;
        const auto ds = ig.dataset(m.path);
        const auto s = ds.shape();
        if (!ds.type().supported() || ds.dtype() == DType::String || s.empty() ||
            (s[0] != static_cast<std::size_t>(T) && s[0] != static_cast<std::size_t>(T) + 1)) {
          if (notes.size() < 16)
            notes.push_back(name + "/infos/" + m.path + ": skipped (not per-step numeric)");
          continue;
        }
        NdArray a = ds.read_array();
        a.bytes.resize(a.bytes.size() / a.shape[0] * static_cast<std::size_t>(T));
        a.shape[0] = static_cast<std::size_t>(T);
        e.infos.emplace("infos/" + m.path, std::move(a));
      }
    }
    total += T;
    eps.push_back(std::move(e));
  }
  DatasetArrays a;
  a.observations.resize(total, obs_dim);
  a.next_observations = Mat<float>(total, obs_dim);
  a.actions.resize(total, act_dim);
  a.rewards.resize(total);
  a.terminals.reserve(static_cast<std::size_t>(total));
  a.timeouts.reserve(static_cast<std::size_t>(total));
  Index row = 0, forced = 0;
  for (std::size_t k = 0; k < eps.size(); ++k) {
    const auto& e = eps[k];
    const Index T = e.act.rows();
    a.observations.middleRows(row, T) = e.obs.topRows(T);
    a.next_observations->middleRows(row, T) = e.obs.bottomRows(T);
    a.actions.middleRows(row, T) = e.act;
    for (Index t = 0; t < T; ++t) a.rewards[row + t] = e.rew[static_cast<std::size_t>(t)];
    a.terminals.insert(a.terminals.end(), e.term.begin(), e.term.end());
    a.timeouts.insert(a.timeouts.end(), e.trunc.begin(), e.trunc.end());
    if (k + 1 < eps.size() && !e.term.back() && !e.trunc.back()) {
      a.timeouts.back() = 1;
      ++forced;
    }
    row += T;
  }
  // infos present in every episode with the same dtype and trailing shape become extras.
  for (const auto& [key, first] : eps[0].infos) {
    bool ok = true;
    for (const auto& e : eps) {
      auto it = e.infos.find(key);
      ok = ok && it != e.infos.end() && it->second.dtype == first.dtype &&
           std::equal(it->second.shape.begin() + 1, it->second.shape.end(), first.shape.begin() + 1,
                      first.shape.end());
    }
    if (!ok) {
      notes.push_back(key + ": skipped (not in every episode with one dtype/shape)");
      continue;
    }
    NdArray all = first;
    all.shape[0] = static_cast<std::size_t>(total);
    all.bytes.clear();
    for (const auto& e : eps) {
      const auto& b = e.infos.at(key).bytes;
      all.bytes.insert(all.bytes.end(), b.begin(), b.end());
    }
    a.extras.emplace(key, std::move(all));
  }
  std::error_code ec;
  if (std::filesystem::is_regular_file(paths.metadata_json, ec)) {
    std::ifstream is(paths.metadata_json, std::ios::binary);
    std::stringstream ss;
    ss << is.rdbuf();
    // Kept verbatim, but never silently when it cannot be a JSON object.
    const std::string text = ss.str();
    const auto first = text.find_first_not_of(" \t\r\n");
    const auto last = text.find_last_not_of(" \t\r\n");
    if (first == std::string::npos || text[first] != '{' || text[last] != '}')
      notes.push_back("metadata.json beside " + paths.hdf5 + " is not a JSON object");
    a.extras.emplace("metadata/minari_json", NdArray::string(text));
  } else {
    notes.push_back("no metadata.json beside " + paths.hdf5);
  }
  Dataset d(std::move(a));
  if (forced > 0)
    d.add_problem(std::to_string(forced) +
                  " episodes end with neither termination nor truncation: marked as timeouts");
  for (auto& n : notes) d.add_problem(std::move(n));
  return d;
}

/// Writes `d` as a Minari dataset: `<dir>/data/main_data.hdf5` and `<dir>/data/metadata.json`
/// (if `out` ends in `.hdf5` it names main_data.hdf5 itself and metadata.json goes beside it).
/// Each file is written atomically. Returns the problems found (final observations repeated).
inline std::vector<std::string> write_minari(const std::string& out, const Dataset& d,
                                             const MinariWriteOptions& opt = {}) {
  namespace fs = std::filesystem;
  fs::path h5path(out);
  std::string id = opt.dataset_id;
  if (h5path.extension() == ".hdf5" || h5path.extension() == ".h5") {
    if (id.empty()) id = h5path.parent_path().parent_path().filename().string();
  } else {
    if (id.empty()) id = fs::path(out).lexically_normal().filename().string();
    if (id.empty()) id = fs::path(out).lexically_normal().parent_path().filename().string();
    std::error_code ec;
    fs::create_directories(h5path / "data", ec);
    if (ec)
      throw IoError("write_minari: cannot create directory '" + (h5path / "data").string() + "' (" +
                    ec.message() + ")");
    h5path = h5path / "data" / "main_data.hdf5";
  }
  std::vector<std::string> problems;
  Index repeated = 0;
  {
    auto file = h5::File::create(h5path.string());
    const auto& root = file.root();
    const h5::WriteOptions z{opt.gzip, 0};
    const auto& eps = d.episodes();
    for (std::size_t k = 0; k < eps.size(); ++k) {
      const auto& e = eps[k];
      const auto T = static_cast<std::size_t>(e.length);
      const auto g = root.create_group("episode_" + std::to_string(k), true);
      Mat<float> obs(e.length + 1, d.obs_dim());
      obs.topRows(e.length) = d.observations().middleRows(e.start, e.length);
      if (d.has_next_observations())
        obs.row(e.length) = d.next_observations().row(e.end() - 1);
      else {
        obs.row(e.length) = d.observations().row(e.end() - 1);
        ++repeated;
      }
      g.write("observations", obs, z);
      const Mat<float> act = d.actions().middleRows(e.start, e.length);
      g.write("actions", act, z);
      g.write("rewards", d.rewards().data() + e.start, h5::Shape{T}, z);
      g.write_bool("terminations", d.terminals().data() + e.start, h5::Shape{T}, z);
      g.write_bool("truncations", d.timeouts().data() + e.start, h5::Shape{T}, z);
      // Per-step extras of D4RL (infos/*) go to the episode's infos group with T rows.
      for (const auto& [key, arr] : d.extras()) {
        if (key.rfind("infos/", 0) != 0 || !d.is_per_step(key, arr)) continue;
        NdArray part = arr;
        const std::size_t row_bytes = arr.bytes.size() / arr.shape[0];
        part.shape[0] = T;
        part.bytes.assign(arr.bytes.begin() + static_cast<std::ptrdiff_t>(
                                                  static_cast<std::size_t>(e.start) * row_bytes),
                          arr.bytes.begin() + static_cast<std::ptrdiff_t>(
                                                  static_cast<std::size_t>(e.end()) * row_bytes));
        g.write_array(key, part, z);
      }
      const auto r = d.rewards().segment(e.start, e.length).cast<double>();
      const double mean = r.mean();
      g.write_attr("id", static_cast<std::int64_t>(k));
      g.write_attr("total_steps", static_cast<std::int64_t>(e.length));
      g.write_attr("rewards_sum", r.sum());
      g.write_attr("rewards_mean", mean);
      g.write_attr("rewards_std", std::sqrt((r.array() - mean).square().mean()));
      g.write_attr("rewards_max", r.maxCoeff());
      g.write_attr("rewards_min", r.minCoeff());
    }
    file.commit();
  }
  std::size_t dropped = 0;
  for (const auto& [key, arr] : d.extras())
    dropped += key.rfind("infos/", 0) != 0 || !d.is_per_step(key, arr);
  if (dropped > 0)
    problems.push_back(std::to_string(dropped) +
                       " keys other than per-step infos/* (metadata/*, ...) have no place in the "
                       "Minari layout and were not written");
  if (repeated > 0)
    problems.push_back("no next_observations: the final observation of " +
                       std::to_string(repeated) + " episodes repeats the last one");
  std::ostringstream js;
  js << std::setprecision(17);
  js << "{\"dataset_id\": \"" << detail::json_escape(id)
     << "\", \"total_episodes\": " << d.episodes().size() << ", \"total_steps\": " << d.size()
     << ", \"data_format\": \"hdf5\", \"observation_space\": " << detail::json_box(d.obs_dim())
     << ", \"action_space\": " << detail::json_box(d.act_dim())
     << ", \"env_spec\": null, \"eval_env_spec\": null, \"algorithm_name\": \""
     << detail::json_escape(opt.algorithm_name)
     << "\", \"author\": [], \"author_email\": [], \"code_permalink\": \"\", \"minari_version\": \""
     << detail::json_escape(opt.minari_version)
     << "\", \"requirements\": [], \"jpeg_encoding\": false}\n";
  write_file_atomic((h5path.parent_path() / "metadata.json").string(), js.str());
  return problems;
}

}  // namespace synthrl
