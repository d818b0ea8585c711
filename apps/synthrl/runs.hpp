#pragma once
// Finding finished runs under directories and reading their labels, for `report` and `plot`.
// A run directory holds config.json, progress.csv and summary.json (docs/cli.md). Its table
// labels come from cell.json (written by `synthrl sweep`: {"dataset","variant","seed"}) or,
// for hand-made runs, from config.json: dataset = "dataset_name" | stem of "dataset" | "env",
// variant = "variant" | "<algorithm>" + "+pretrained" when "init" is set, seed = "seed".
// The fine-tuning data fraction (the paper's data-ratio study) is config.json's "data_fraction"
// (what the run trained on), else cell.json's, else 1.

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/eval/report.hpp"

namespace synthrl::app {

struct RunInfo {
  std::filesystem::path dir;
  std::string dataset, variant;
  std::int64_t seed = 0;
  double data_fraction = 1.0;  // fraction of the offline data fine-tuned on
  nlohmann::json summary;      // empty when the run has no summary.json yet

  /// The variant, tagged " frac<x>" when the run used a fraction x < 1 of the data, so that tables
  /// and plots over mixed fractions never pool them into one entry.
  std::string variant_label() const {
    return data_fraction == 1.0 ? variant : variant + " frac" + format_fraction(data_fraction);
  }
};

/// The message of a JSON library exception without its "[json.exception...] " prefix.
inline std::string json_error_text(const std::exception& e) {
  std::string m = e.what();
  if (m.rfind("[json.exception.", 0) == 0 && m.find("] ") != std::string::npos)
    m = m.substr(m.find("] ") + 2);
  return m;
}

inline nlohmann::json read_json_file(const std::filesystem::path& p) {
  // A FIFO would block and /dev/zero would never end: only regular files of sane size.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec))
    fail<InvalidArgument>("read_json_file", "file", p.string(), "an existing regular file");
  if (std::filesystem::file_size(p, ec) > (std::uintmax_t{64} << 20))
    fail<DataError>("read_json_file", "size of " + p.string(), std::filesystem::file_size(p, ec),
                    "<= 64 MiB of JSON");
  std::ifstream in(p);
  if (!in) fail<IoError>("read_json_file", "cannot open " + p.string());
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    fail<DataError>("read_json_file", p.string() + " is not valid JSON: " + json_error_text(e));
  }
}

inline RunInfo describe_run(const std::filesystem::path& dir) {
  RunInfo r;
  r.dir = dir;
  nlohmann::json cfg = std::filesystem::exists(dir / "config.json")
                           ? read_json_file(dir / "config.json")
                           : nlohmann::json::object();
  auto str = [](const nlohmann::json& j, const char* k) {
    return j.contains(k) && j[k].is_string() ? j[k].get<std::string>() : std::string();
  };
  if (std::filesystem::exists(dir / "cell.json")) {
    const auto cell = read_json_file(dir / "cell.json");
    r.dataset = str(cell, "dataset");
    r.variant = str(cell, "variant");
    r.seed = cell.value("seed", std::int64_t{0});
    if (cell.contains("data_fraction") && cell["data_fraction"].is_number())
      r.data_fraction = cell["data_fraction"].get<double>();
  } else {
    r.dataset = str(cfg, "dataset_name");
    if (r.dataset.empty() && !str(cfg, "dataset").empty())
      r.dataset = std::filesystem::path(str(cfg, "dataset")).stem().string();
    if (r.dataset.empty()) r.dataset = str(cfg, "env");
    r.variant = str(cfg, "variant");
    if (r.variant.empty()) {
      r.variant = str(cfg, "algorithm");
      if (!str(cfg, "init").empty()) r.variant += "+pretrained";
    }
    r.seed = cfg.contains("seed") && cfg["seed"].is_number_integer()
                 ? cfg["seed"].get<std::int64_t>()
                 : 0;
  }
  if (cfg.contains("data_fraction") && cfg["data_fraction"].is_number())
    r.data_fraction = cfg["data_fraction"].get<double>();
  if (!(r.data_fraction > 0.0 && r.data_fraction <= 1.0))
    fail<DataError>("describe_run", "data_fraction " + std::to_string(r.data_fraction) + " of " +
                                        dir.string() + " is not in (0, 1]");
  if (r.dataset.empty()) r.dataset = dir.parent_path().filename().string();
  if (r.variant.empty()) r.variant = "run";
  if (std::filesystem::exists(dir / "summary.json"))
    r.summary = read_json_file(dir / "summary.json");
  return r;
}

/// Every directory under `roots` (recursively, roots included, `_pretrain` trees skipped) that
/// holds `marker`.
inline std::vector<RunInfo> find_runs(const std::vector<std::string>& roots, const char* marker) {
  std::vector<RunInfo> out;
  for (const auto& root : roots) {
    if (!std::filesystem::is_directory(root))
      fail<InvalidArgument>("find_runs", "runs directory", root, "an existing directory");
    std::vector<std::filesystem::path> dirs{root};
    // Shared pre-training runs of a sweep (<out>/_pretrain/) are inputs, not results.
    for (auto it = std::filesystem::recursive_directory_iterator(root);
         it != std::filesystem::recursive_directory_iterator(); ++it) {
      if (!it->is_directory()) continue;
      if (it->path().filename() == "_pretrain") {
        it.disable_recursion_pending();
        continue;
      }
      dirs.push_back(it->path());
    }
    std::sort(dirs.begin(), dirs.end());
    for (const auto& d : dirs)
      if (std::filesystem::exists(d / marker)) out.push_back(describe_run(d));
  }
  return out;
}

}  // namespace synthrl::app
