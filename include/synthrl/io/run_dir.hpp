#pragma once
/// @file io/run_dir.hpp
/// The run-directory contract shared by every trainer (docs/cli.md):
///   config.json    every hyper-parameter, seed, version      (written once, atomically)
///   progress.csv   one row per evaluation: update, seconds, <metrics...>, return, normalized_score
///   checkpoint.h5  parameters, optimiser state, RNG state, update counter (written by the trainer)
///   summary.json   final (mean normalized score of the last four evaluations), best, updates, seconds
/// Every file is written to a temporary file in the same directory and renamed, so a reader never
/// sees a half-written file. progress.csv is rewritten whole at each evaluation (it is small).

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/io/atomic_file.hpp"
#include "synthrl/io/json_writer.hpp"

namespace synthrl {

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
  RunDir(std::filesystem::path dir, bool resume) : dir_(std::move(dir)) {
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    if (ec || !std::filesystem::is_directory(dir_))
      fail<IoError>("RunDir::RunDir", "cannot create run directory " + dir_.string());
    if (!resume && (std::filesystem::exists(checkpoint_path()) ||
                    std::filesystem::exists(summary_path())))
      fail<InvalidArgument>("RunDir::RunDir",
                            dir_.string() + " already holds a run (use --resume or a new --out)");
    if (resume) rows_ = read_progress();
  }

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path config_path() const { return dir_ / "config.json"; }
  std::filesystem::path progress_path() const { return dir_ / "progress.csv"; }
  std::filesystem::path checkpoint_path() const { return dir_ / "checkpoint.h5"; }
  std::filesystem::path summary_path() const { return dir_ / "summary.json"; }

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
  void append(ProgressRow row) {
    if (!rows_.empty() && !same_columns(rows_.front(), row))
      fail<InvalidArgument>("RunDir::append", "progress row columns differ from the first row");
    rows_.push_back(std::move(row));
    write_progress();
  }

  /// Mean of `column` over the last four rows (the paper's "final" metric).
  double final_of(std::string_view column) const {
    const std::size_t n = std::min<std::size_t>(4, rows_.size());
    if (n == 0) return std::nan("");
    double s = 0;
    for (std::size_t i = rows_.size() - n; i < rows_.size(); ++i) s += value(rows_[i], column);
    return s / static_cast<double>(n);
  }
  /// Maximum of `column` over all rows (the paper's "best" metric).
  double best_of(std::string_view column) const {
    double b = -std::numeric_limits<double>::infinity();
    for (const auto& r : rows_) b = std::max(b, value(r, column));
    return rows_.empty() ? std::nan("") : b;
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
        if (col == 0) r.update = std::stoll(cell);
        else if (col == 1) r.seconds = std::stod(cell);
        else if (col < header.size()) r.values.emplace_back(header[col], std::stod(cell));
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
