#pragma once
// Sweep planning for `synthrl sweep SWEEP.json`: expands the grid
//   datasets x variants x data fractions x seeds
// into cells, each one run directory with a stable name <out>/<dataset>/<variant>/seed<seed>
// (<out>/<dataset>/<variant>/frac<x>/seed<seed> for a data fraction x < 1),
// and the program invocations that produce it:
//   1. (pre-trained variants) `synthrl generate ...` + `synthrl pretrain ...`, shared by every cell
//      that needs the same pre-training: the directory is <out>/_pretrain/<hash> where <hash> is a
//      content hash of the whole pre-training config (algorithm, generator, pre-training flags,
//      downstream env for CQL, seed) — never a name that hides the seed or the dataset;
//   2. `synthrl train <algorithm> ...` with the dataset, the seed, `--data-fraction x` (x < 1) and
//      every flag of "train". The fraction never enters the pre-training hash: pre-training does
//      not see the offline data, so every fraction shares it.
//
// SWEEP.json:
// {
//   "name": "cql-pendulum",                 // job name (Slurm)
//   "out": "runs",                          // relative to the sweep file unless absolute
//   "algorithm": "cql",                     // cql | dt
//   "datasets": [{"name": "pendulum-medium", "file": "pendulum_medium.h5", "env": "pendulum"}],
//   "variants": [
//     {"name": "CQL"},
//     {"name": "CQL+MDP", "generate": {"scheme": "mdp", "states": 100, "actions": 100,
//                                      "trajectories": 100, "length": 100},
//      "pretrain": {"updates": 1000}, "train": {...overrides...}}
//   ],
//   "seeds": [0, 1, 2],
//   "data_fraction": [0.1, 0.5, 1],          // optional (default 1): the paper's data-ratio study;
//                                           // episodes picked by "train": {"fraction-mode": ...}
//   "train": {"updates": 20000, "eval-every": 1000, "eval-episodes": 10},   // flags of `train`
//   "pretrain_seed": 0,        // optional: one pre-training for all seeds (else per seed)
//   "slurm": {"time": "48:00:00", "mem": "8G", "cpus": 2, "partition": "cpu"}  // optional
// }
// Every key of "generate", "pretrain" and "train" becomes a `--key value` flag (true -> `--key`).
//
// Relative paths (dataset files, "out") are relative to the sweep file's folder, and every step
// runs there (SweepPlan::base), so run directories record them as written in the sweep file and
// a finished sweep can be moved or shared as a whole. Absolute paths stay absolute.

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "runs.hpp"
#include "synthrl/core/check.hpp"

namespace synthrl::app {

struct SweepStep {
  std::vector<std::string> args;  // program arguments after `synthrl`
};

struct PretrainPlan {
  std::string hash;
  std::filesystem::path dir;     // <out>/_pretrain/<hash>
  std::vector<SweepStep> steps;  // generate, pretrain
  std::filesystem::path checkpoint() const { return dir / "run" / "checkpoint.h5"; }
  std::filesystem::path done_marker() const { return dir / "DONE"; }
};

struct SweepCell {
  std::size_t index = 0;
  std::string dataset, variant;
  std::int64_t seed = 0;
  double data_fraction = 1.0;
  std::filesystem::path dir;
  bool has_pretrain = false;
  PretrainPlan pretrain;
  SweepStep train;  // without --resume / --threads (added at run time)
};

struct SweepPlan {
  std::string name, algorithm;
  std::filesystem::path base;  // the sweep file's folder (absolute): steps run here
  std::filesystem::path out;   // relative to base unless absolute
  nlohmann::json slurm;
  std::vector<SweepCell> cells;
};

/// 64-bit FNV-1a of a string, as 16 hex digits.
inline std::string fnv1a_hex(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

/// Appends `--key value` for every member of a flags object.
inline void append_flags(std::vector<std::string>& args, const nlohmann::json& flags,
                         const std::string& where) {
  if (flags.is_null()) return;
  if (!flags.is_object())
    fail<InvalidArgument>("synthrl sweep", where, flags.dump(), "a JSON object of flags");
  for (const auto& [k, v] : flags.items()) {
    if (v.is_boolean()) {
      if (v.get<bool>()) args.push_back("--" + k);
    } else if (v.is_string()) {
      args.push_back("--" + k);
      args.push_back(v.get<std::string>());
    } else if (v.is_number()) {
      args.push_back("--" + k);
      args.push_back(v.dump());
    } else {
      fail<InvalidArgument>("synthrl sweep", where + "." + k, v.dump(),
                            "a string, number or boolean");
    }
  }
}

/// Path-safe label: letters, digits, '-', '_', '+', '.'; anything else becomes '_'. For job
/// names only: cell directories use names checked by check_cell_name instead, which cannot
/// collide.
inline std::string safe_label(const std::string& s) {
  std::string o = s;
  for (char& c : o)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '+' ||
          c == '.'))
      c = '_';
  return o;
}

/// A dataset or variant name is one directory level of the cells: 1 to 100 of letters, digits,
/// '-', '_', '+', '.', not starting with '.' (so never "." or ".."), and not "_pretrain" (the
/// shared pre-training folder). InvalidArgument otherwise.
inline void check_cell_name(const std::string& what, const std::string& name) {
  const bool alphabet = std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '+' ||
           c == '.';
  });
  if (name.empty() || name.size() > 100 || !alphabet || name.front() == '.' || name == "_pretrain")
    fail<InvalidArgument>("synthrl sweep", what, "'" + name + "'",
                          "1 to 100 of letters, digits, '-', '_', '+', '.', not starting with '.' "
                          "and not '_pretrain'");
}

namespace detail {
inline SweepPlan plan_sweep_json(const std::filesystem::path& sweep_file,
                                 const std::string& out_override) {
  const nlohmann::json j = read_json_file(sweep_file);
  const char* where = "synthrl sweep";
  auto need = [&](const char* key) -> const nlohmann::json& {
    if (!j.contains(key))
      fail<InvalidArgument>(where,
                            std::string("missing key \"") + key + "\" in " + sweep_file.string());
    return j[key];
  };
  SweepPlan p;
  p.algorithm = need("algorithm").get<std::string>();
  if (p.algorithm != "cql" && p.algorithm != "dt")
    fail<InvalidArgument>(where, "algorithm", p.algorithm, "cql or dt");
  p.name = j.value("name", sweep_file.stem().string());
  p.base = std::filesystem::absolute(sweep_file).parent_path();
  auto resolve = [](const std::string& s) { return std::filesystem::path(s).lexically_normal(); };
  p.out = out_override.empty() ? resolve(j.value("out", std::string("runs")))
                               : std::filesystem::absolute(out_override);
  p.slurm = j.value("slurm", nlohmann::json::object());
  const auto& datasets = need("datasets");
  const auto& variants = need("variants");
  const auto& seeds = need("seeds");
  if (!datasets.is_array() || datasets.empty())
    fail<InvalidArgument>(where, "datasets", datasets.dump(), "a non-empty array");
  if (!variants.is_array() || variants.empty())
    fail<InvalidArgument>(where, "variants", variants.dump(), "a non-empty array");
  if (!seeds.is_array() || seeds.empty())
    fail<InvalidArgument>(where, "seeds", seeds.dump(), "a non-empty array of integers");
  const nlohmann::json train = j.value("train", nlohmann::json::object());
  // The data-ratio axis: a number or a non-empty array of numbers in (0, 1], distinct.
  std::vector<double> fractions;
  if (j.contains("data_fraction")) {
    const auto& f = j["data_fraction"];
    const nlohmann::json list = f.is_array() ? f : nlohmann::json::array({f});
    if (list.empty())
      fail<InvalidArgument>(where, "data_fraction", f.dump(),
                            "a number or a non-empty array of numbers in (0, 1]");
    for (const auto& x : list) {
      if (!x.is_number() || !(x.get<double>() > 0.0 && x.get<double>() <= 1.0))
        fail<InvalidArgument>(where, "data_fraction", x.dump(), "a number in (0, 1]");
      if (std::find(fractions.begin(), fractions.end(), x.get<double>()) != fractions.end())
        fail<InvalidArgument>(where, "data_fraction", f.dump(), "distinct fractions");
      fractions.push_back(x.get<double>());
    }
  } else {
    fractions.push_back(1.0);
  }
  auto no_fraction_flag = [&](const nlohmann::json& flags, const std::string& at) {
    if (flags.is_object() && flags.contains("data-fraction"))
      fail<InvalidArgument>(where, at + ".data-fraction", flags["data-fraction"].dump(),
                            "the top-level \"data_fraction\" axis (it names the run directories)");
  };
  no_fraction_flag(train, "train");
  // Per (dataset, variant): every fraction, and every seed inside it.
  std::vector<std::pair<double, std::int64_t>> grid;
  for (const double f : fractions)
    for (const auto& s : seeds) {
      if (!s.is_number_integer()) fail<InvalidArgument>(where, "seed", s.dump(), "an integer");
      grid.emplace_back(f, s.get<std::int64_t>());
    }
  for (std::size_t a = 0; a < grid.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (grid[a] == grid[b])
        fail<InvalidArgument>(where, "seeds", seeds.dump(), "distinct seeds (each is a directory)");
  const std::string kind = p.algorithm == "cql" ? "transitions" : "tokens";
  std::vector<std::string> dataset_names, variant_names;
  const std::string pre_cmd = p.algorithm == "cql" ? "cql" : "gpt";

  for (const auto& d : datasets) {
    if (!d.contains("file") || !d.contains("env"))
      fail<InvalidArgument>(where, "dataset entry", d.dump(),
                            "an object with \"file\" and \"env\"");
    const std::string env = d["env"].get<std::string>();
    const std::string dname =
        d.value("name", std::filesystem::path(d["file"].get<std::string>()).stem().string());
    const auto file = resolve(d["file"].get<std::string>());
    check_cell_name("dataset name", dname);
    if (std::find(dataset_names.begin(), dataset_names.end(), dname) != dataset_names.end())
      fail<InvalidArgument>(where, "dataset name", "'" + dname + "' twice",
                            "distinct dataset names");
    dataset_names.push_back(dname);
    for (const auto& v : variants) {
      if (!v.contains("name"))
        fail<InvalidArgument>(where, "variant entry", v.dump(), "an object with \"name\"");
      const std::string vname = v["name"].get<std::string>();
      check_cell_name("variant name", vname);
      if (dataset_names.size() == 1) {
        if (std::find(variant_names.begin(), variant_names.end(), vname) != variant_names.end())
          fail<InvalidArgument>(where, "variant name", "'" + vname + "' twice",
                                "distinct variant names");
        variant_names.push_back(vname);
      }
      const bool pre = v.contains("generate") || v.contains("pretrain");
      if (pre && !(v.contains("generate") && v.contains("pretrain")))
        fail<InvalidArgument>(where, "variant " + vname, "only one of generate/pretrain",
                              "both \"generate\" and \"pretrain\"");
      if (v.contains("train")) no_fraction_flag(v["train"], "variant " + vname + " train");
      for (const auto& [frac, seed] : grid) {
        SweepCell c;
        c.index = p.cells.size();
        c.dataset = dname;
        c.variant = vname;
        c.seed = seed;
        c.data_fraction = frac;
        c.dir = p.out / dname / vname;
        if (frac != 1.0) c.dir /= "frac" + format_fraction(frac);
        c.dir /= "seed" + std::to_string(c.seed);
        c.train.args = {"--quiet", "train", p.algorithm, "--dataset", file.string(), "--env", env};
        if (pre) {
          c.has_pretrain = true;
          const std::int64_t pseed =
              j.contains("pretrain_seed") ? j["pretrain_seed"].get<std::int64_t>() : c.seed;
          nlohmann::json key = {{"algorithm", p.algorithm},
                                {"generate", v["generate"]},
                                {"pretrain", v["pretrain"]},
                                {"seed", pseed}};
          if (p.algorithm == "cql") key["env"] = env;  // critics are sized to the task
          c.pretrain.hash = fnv1a_hex(key.dump());
          c.pretrain.dir = p.out / "_pretrain" / c.pretrain.hash;
          const auto data = c.pretrain.dir / "data.h5";
          SweepStep gen{{"--quiet", "generate", kind}};
          append_flags(gen.args, v["generate"], "generate");
          gen.args.insert(gen.args.end(), {"--out", data.string()});
          SweepStep ptr{{"--quiet", "pretrain", pre_cmd, "--data", data.string()}};
          if (p.algorithm == "cql") ptr.args.insert(ptr.args.end(), {"--env", env});
          append_flags(ptr.args, v["pretrain"], "pretrain");
          ptr.args.insert(ptr.args.end(), {"--seed", std::to_string(pseed), "--out",
                                           (c.pretrain.dir / "run").string()});
          c.pretrain.steps = {gen, ptr};
          c.train.args.insert(c.train.args.end(), {"--init", c.pretrain.checkpoint().string()});
        }
        nlohmann::json merged = train;
        if (v.contains("train")) merged.merge_patch(v["train"]);
        append_flags(c.train.args, merged, "train");
        if (frac != 1.0)
          c.train.args.insert(c.train.args.end(), {"--data-fraction", format_fraction(frac)});
        c.train.args.insert(c.train.args.end(),
                            {"--seed", std::to_string(c.seed), "--out", c.dir.string()});
        p.cells.push_back(std::move(c));
      }
    }
  }
  return p;
}
}  // namespace detail

/// The plan of a sweep file; InvalidArgument for a bad file (a wrong type, a bad or repeated
/// name, a repeated seed), with the cells' directories distinct and inside `out`.
inline SweepPlan plan_sweep(const std::filesystem::path& sweep_file,
                            const std::string& out_override = {}) {
  SweepPlan p;
  try {
    p = detail::plan_sweep_json(sweep_file, out_override);
  } catch (const nlohmann::json::exception& e) {
    fail<InvalidArgument>("synthrl sweep", sweep_file.string() + ": " + json_error_text(e));
  }
  std::vector<std::filesystem::path> dirs;
  for (const auto& c : p.cells) {
    const auto rel = c.dir.lexically_relative(p.out);
    if (rel.empty() || *rel.begin() == "..")
      fail<LogicError>("synthrl sweep", "cell directory", c.dir.string(),
                       "inside " + p.out.string());
    dirs.push_back(c.dir.lexically_normal());
  }
  std::sort(dirs.begin(), dirs.end());
  if (std::adjacent_find(dirs.begin(), dirs.end()) != dirs.end())
    fail<LogicError>("synthrl sweep", "cell directory",
                     std::adjacent_find(dirs.begin(), dirs.end())->string(),
                     "one cell per directory");
  return p;
}

}  // namespace synthrl::app
