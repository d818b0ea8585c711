#pragma once
/// @file io/run_dir.hpp
/// The run-directory contract shared by every trainer (docs/cli.md):
///   config.json    every hyper-parameter, seed, version      (written once, atomically)
///   progress.csv   one row per evaluation: update, seconds, <metrics...>, return, normalized_score
///   checkpoint.h5  parameters, optimiser state, RNG state, update counter (written by the trainer)
///   summary.json   final (mean normalized score of the last four evaluations), best, updates,
///   seconds
/// Every file is written to a temporary file in the same directory and renamed, so a reader never
/// sees a half-written file. progress.csv is rewritten whole at each evaluation (it is small).
/// A trainer writes its first checkpoint before its first progress row (append refuses a row
/// otherwise), so every row on disk is covered by a checkpoint: resume drops the rows after the
/// checkpoint's update counter and recomputes them.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/run_metrics.hpp"
#include "synthrl/io/atomic_file.hpp"
#include "synthrl/io/json_writer.hpp"
#include "synthrl/io/paths.hpp"

namespace synthrl {

/// The file names of a run directory (the table in the file header).
inline constexpr const char* kConfigFile = "config.json";
inline constexpr const char* kProgressFile = "progress.csv";
inline constexpr const char* kCheckpointFile = "checkpoint.h5";
inline constexpr const char* kSummaryFile = "summary.json";

/// One evaluation row of progress.csv.
struct ProgressRow {
  std::int64_t update = 0;
  double seconds = 0.0;
  std::vector<std::pair<std::string, double>> values;  ///< named metrics, in column order
};

class RunDir {
 public:
  /// Opens (creating if needed) the run directory `dir`. Without `resume`, an existing
  /// checkpoint or summary there is an error (refusing to overwrite a finished run).
  /// With `resume` and no checkpoint, a directory that holds no progress.csv and no
  /// summary.json (new, empty, or killed before its first checkpoint) starts the run afresh;
  /// one that does is an error, since its rows could not be continued. Temporary files of an
  /// interrupted write (`<file>.tmp-*`) are removed.
  RunDir(std::filesystem::path dir, bool resume) : dir_(std::move(dir)) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec || !fs::is_directory(dir_))
      fail<IoError>("RunDir::RunDir", "cannot create run directory " + dir_.string());
    if (!resume && (fs::exists(checkpoint_path()) || fs::exists(summary_path())))
      fail<InvalidArgument>("RunDir::RunDir",
                            dir_.string() + " already holds a run (use --resume or a new --out)");
    if (resume && !fs::exists(checkpoint_path()) &&
        (fs::exists(progress_path()) || fs::exists(summary_path())))
      fail<InvalidArgument>("RunDir::RunDir", "--resume of " + dir_.string(),
                            "progress.csv or summary.json without checkpoint.h5",
                            "a checkpoint to continue from (or a new --out)");
    remove_stale_temporaries();
    if (resume && fs::exists(checkpoint_path())) rows_ = read_progress();
  }

  /// A finished or running run opened for reading (report, plot): nothing is created, removed
  /// or checked; rows() holds its progress.csv (none if absent).
  static RunDir read_only(std::filesystem::path dir) { return RunDir(std::move(dir)); }

  /// InvalidArgument when one of `inputs` is a file this run writes (also through links).
  /// Call before anything is written.
  void check_not_inputs(std::string_view where, const std::vector<NamedPath>& inputs) const {
    check_outputs_not_inputs(where,
                             {{"--out", config_path()},
                              {"--out", progress_path()},
                              {"--out", checkpoint_path()},
                              {"--out", summary_path()},
                              {"--out", dir_}},
                             inputs);
  }

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path config_path() const { return dir_ / kConfigFile; }
  std::filesystem::path progress_path() const { return dir_ / kProgressFile; }
  std::filesystem::path checkpoint_path() const { return dir_ / kCheckpointFile; }
  std::filesystem::path summary_path() const { return dir_ / kSummaryFile; }

  void write_config(const JsonObject& config) const {
    write_file_atomic(config_path().string(), config.dump(2) + "\n");
  }

  /// Rows so far (read back on resume).
  const std::vector<ProgressRow>& rows() const { return rows_; }

  /// On resume: drops rows recorded after the checkpoint's update counter.
  void truncate_after(std::int64_t update) {
    std::erase_if(rows_, [&](const ProgressRow& r) { return r.update > update; });
    write_progress();
  }

  /// Appends an evaluation row and rewrites progress.csv. All rows must have the same columns.
  /// The first checkpoint comes first: a row without one could not be continued on resume.
  void append(ProgressRow row) {
    if (!std::filesystem::exists(checkpoint_path()))
      fail<LogicError>("RunDir::append",
                       "a progress row before the first checkpoint in " + dir_.string());
    if (!rows_.empty() && !same_columns(rows_.front(), row))
      fail<InvalidArgument>("RunDir::append", "progress row columns differ from the first row");
    rows_.push_back(std::move(row));
    write_progress();
  }

  /// Mean of `column` over the last four rows (the paper's "final" metric).
  /// NaN without rows.
  double final_of(std::string_view column) const {
    return rows_.empty() ? std::nan("") : final_score(column_values(column));
  }
  /// Maximum of `column` over all rows (the paper's "best" metric); NaN without rows.
  double best_of(std::string_view column) const {
    return rows_.empty() ? std::nan("") : best_score(column_values(column));
  }
  /// `column` of every row, in order.
  std::vector<double> column_values(std::string_view column) const {
    std::vector<double> v;
    v.reserve(rows_.size());
    for (const auto& r : rows_) v.push_back(value(r, column));
    return v;
  }

  /// Writes summary.json with final/best of `score_column` plus `extra` fields.
  void write_summary(std::int64_t updates, double seconds, JsonObject extra = {},
                     std::string_view score_column = "normalized_score") const {
    extra.set("final", final_of(score_column))
        .set("best", best_of(score_column))
        .set("evaluations", static_cast<std::int64_t>(rows_.size()))
        .set("updates", updates)
        .set("seconds", seconds);
    write_file_atomic(summary_path().string(), extra.dump(2) + "\n");
  }

  static double value(const ProgressRow& r, std::string_view column) {
    for (const auto& [k, v] : r.values)
      if (k == column) return v;
    fail<InvalidArgument>("RunDir::value", "progress column", column, "an existing column");
  }

 private:
  explicit RunDir(std::filesystem::path dir) : dir_(std::move(dir)) { rows_ = read_progress(); }

  void remove_stale_temporaries() const {
    std::vector<std::filesystem::path> stale;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) {
      const std::string name = e.path().filename().string();
      for (const char* base : {kConfigFile, kProgressFile, kCheckpointFile, kSummaryFile})
        if (name.rfind(std::string(base) + ".tmp-", 0) == 0) stale.push_back(e.path());
    }
    for (const auto& f : stale) std::filesystem::remove(f, ec);
  }

  static bool same_columns(const ProgressRow& a, const ProgressRow& b) {
    if (a.values.size() != b.values.size()) return false;
    for (std::size_t i = 0; i < a.values.size(); ++i)
      if (a.values[i].first != b.values[i].first) return false;
    return true;
  }

  void write_progress() const {
    std::ostringstream os;
    os.precision(17);
    if (!rows_.empty()) {
      os << "update,seconds";
      for (const auto& [k, v] : rows_.front().values) os << ',' << k;
      os << '\n';
      for (const auto& r : rows_) {
        os << r.update << ',' << r.seconds;
        for (const auto& [k, v] : r.values) os << ',' << v;
        os << '\n';
      }
    }
    write_file_atomic(progress_path().string(), os.str());
  }

  // One cell of progress.csv: a number ("nan" allowed for metrics), or an integer update in
  // [0, 2^53]. DataError naming the file and row otherwise.
  double number(const std::string& cell, std::size_t row, bool update) const {
    char* end = nullptr;
    const double v = cell.empty() ? std::nan("") : std::strtod(cell.c_str(), &end);
    const bool whole = !cell.empty() && end == cell.c_str() + cell.size();
    if (!whole || (update && !(v >= 0 && v <= 9007199254740992.0 && v == std::floor(v))))
      fail<DataError>("RunDir::read_progress",
                      progress_path().string() + " row " + std::to_string(row + 1) + " value",
                      "'" + cell + "'", update ? "an update count >= 0" : "a number");
    return v;
  }

  std::vector<ProgressRow> read_progress() const {
    std::vector<ProgressRow> rows;
    std::ifstream in(progress_path());
    if (!in) return rows;
    std::string line;
    if (!std::getline(in, line)) return rows;
    std::vector<std::string> header;
    {
      std::stringstream ss(line);
      std::string cell;
      while (std::getline(ss, cell, ',')) header.push_back(cell);
    }
    if (header.size() < 2 || header[0] != "update" || header[1] != "seconds")
      fail<DataError>("RunDir::read_progress", "bad header in " + progress_path().string());
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      std::stringstream ss(line);
      std::string cell;
      ProgressRow r;
      std::size_t col = 0;
      while (std::getline(ss, cell, ',')) {
        if (col == 0)
          r.update = static_cast<std::int64_t>(number(cell, rows.size(), true));
        else if (col == 1)
          r.seconds = number(cell, rows.size(), false);
        else if (col < header.size())
          r.values.emplace_back(header[col], number(cell, rows.size(), false));
        ++col;
      }
      if (col != header.size())
        fail<DataError>("RunDir::read_progress", "row with wrong column count", col, header.size());
      rows.push_back(std::move(r));
    }
    return rows;
  }

  std::filesystem::path dir_;
  std::vector<ProgressRow> rows_;
};

}  // namespace synthrl
