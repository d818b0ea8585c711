#pragma once
/// @file eval/stats_table.hpp
/// The `report --stats` table: for every dataset, and aggregated over all datasets, for every
/// variant, the IQM of its runs' scores and the probability of improvement over a baseline
/// variant, each with a stratified-bootstrap percentile CI:
///
///   dataset d, variant v:  x = the scores of v's runs on d (one task)
///       IQM(x) [CI]                     eval/trimmed_mean.hpp, eval/bootstrap.hpp
///       P(v > baseline) [CI]            eval/probability_of_improvement.hpp (one task)
///   all datasets, variant v: tasks = the datasets (sorted), runs = v's runs on each
///       IQM of the pooled scores [CI]   eval/aggregate_metrics.hpp, resampled within datasets
///       P(v > baseline) = mean over datasets of P_d [CI]
///
/// A variant without runs on some dataset has no aggregate (shown "-"), as the Average row of
/// ResultTable (eval/report.hpp). Within a cell the scores are sorted ascending before
/// resampling and every estimate draws from its own Rng(seed), so each number depends only on
/// its runs' scores, B and the seed: the table is the same whatever the order of the runs.

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/eval/aggregate_metrics.hpp"
#include "synthrl/eval/bootstrap.hpp"
#include "synthrl/eval/escape.hpp"
#include "synthrl/eval/probability_of_improvement.hpp"
#include "synthrl/eval/report.hpp"

namespace synthrl {

/// One line of the table.
struct StatsRow {
  std::string dataset;  ///< dataset name; StatsTable::kAllDatasets for the aggregate
  std::string variant;
  bool all_datasets = false;            ///< the aggregate over all datasets
  std::size_t runs = 0;                 ///< runs on the dataset (on all datasets: their sum)
  std::optional<Estimate> iqm;          ///< empty without runs (aggregate: on some dataset)
  std::optional<Estimate> improvement;  ///< P(variant > baseline); empty for the baseline
};

class StatsTable {
 public:
  static constexpr const char* kAllDatasets = "All datasets";

  /// `baseline` must be one of the runs' variants; `variant_order` fixes the variant order
  /// (others follow alphabetically).
  StatsTable(const std::vector<RunRecord>& runs, std::string baseline, BootstrapOptions options,
             std::vector<std::string> variant_order = {})
      : baseline_(std::move(baseline)), options_(options) {
    constexpr const char* where = "StatsTable::StatsTable";
    check_bootstrap_options(where, options_);
    require(!runs.empty(), where, "runs", 0, ">= 1 run");
    std::map<std::pair<std::string, std::string>, std::vector<double>> scores;
    std::vector<std::string> variants;
    for (const auto& r : runs) {
      require(std::isfinite(r.value), where, "score of " + r.dataset + "/" + r.variant, r.value,
              "a finite score");
      scores[{r.dataset, r.variant}].push_back(r.value);
      datasets_.push_back(r.dataset);
      variants.push_back(r.variant);
    }
    datasets_ = report_detail::ordered_names(datasets_, {});
    variants_ = report_detail::ordered_names(variants, variant_order);
    if (std::find(variants_.begin(), variants_.end(), baseline_) == variants_.end()) {
      fail<InvalidArgument>(where, "baseline variant", baseline_,
                            "one of " + report_detail::joined(variants_));
    }
    for (auto& [key, values] : scores) std::sort(values.begin(), values.end());

    auto runs_of = [&](const std::string& d, const std::string& v) {
      auto it = scores.find({d, v});
      return it == scores.end() ? std::vector<double>{} : it->second;
    };
    for (const auto& d : datasets_)
      for (const auto& v : variants_)
        rows_.push_back(row_of({runs_of(d, v)}, {runs_of(d, baseline_)}, d, v, false));
    for (const auto& v : variants_) {
      TaskScores x, y;
      for (const auto& d : datasets_) {
        x.push_back(runs_of(d, v));
        y.push_back(runs_of(d, baseline_));
      }
      rows_.push_back(row_of(x, y, kAllDatasets, v, true));
    }
  }

  const std::vector<std::string>& datasets() const { return datasets_; }
  const std::vector<std::string>& variants() const { return variants_; }
  const std::string& baseline() const { return baseline_; }
  const BootstrapOptions& options() const { return options_; }
  /// Every dataset (sorted) x variant, then the aggregate row of every variant.
  const std::vector<StatsRow>& rows() const { return rows_; }
  /// The row of (dataset, variant).
  const StatsRow& row(const std::string& dataset, const std::string& variant) const {
    for (const auto& r : rows_)
      if (!r.all_datasets && r.dataset == dataset && r.variant == variant) return r;
    fail<InvalidArgument>("StatsTable::row", "dataset/variant", dataset + "/" + variant,
                          "a row of the table");
  }
  /// The aggregate row of a variant over all datasets.
  const StatsRow& all_datasets(const std::string& variant) const {
    for (const auto& r : rows_)
      if (r.all_datasets && r.variant == variant) return r;
    fail<InvalidArgument>("StatsTable::all_datasets", "variant", variant, "a variant of the table");
  }

  /// "markdown" (a table and a legend line), "csv" (dataset,variant,runs,iqm,iqm_low,iqm_high,
  /// p_improvement,p_low,p_high with empty fields where there is no estimate) or "latex"
  /// (a tabular, labels escaped by latex_escape, the legend as % comment lines).
  std::string render(const std::string& format, const std::string& metric_name) const {
    if (format == "markdown") return render_markdown(metric_name);
    if (format == "csv") return render_csv();
    if (format == "latex") return render_latex(metric_name);
    fail<InvalidArgument>("StatsTable::render", "format", format, "markdown, csv or latex");
  }

 private:
  // The row of one variant: x its runs per task, y the baseline's (an empty task: no runs).
  StatsRow row_of(const TaskScores& x, const TaskScores& y, const std::string& dataset,
                  const std::string& variant, bool all_datasets) const {
    StatsRow r{dataset, variant, all_datasets, total_runs(x), std::nullopt, std::nullopt};
    auto complete = [](const TaskScores& s) {
      return std::none_of(s.begin(), s.end(), [](const auto& task) { return task.empty(); });
    };
    if (!complete(x)) return r;
    r.iqm = bootstrap_estimate(x, aggregate_iqm, options_);
    if (variant != baseline_ && complete(y))
      r.improvement = probability_of_improvement_estimate(x, y, options_);
    return r;
  }

  static std::string fixed(double v, int digits) {
    char b[48];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
  }
  static std::string general(double v) {
    char b[48];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
  }
  // "61.2 [55.0, 66.3]" or "-".
  static std::string with_ci(const std::optional<Estimate>& e, int digits) {
    if (!e) return "-";
    return fixed(e->point, digits) + " [" + fixed(e->lower, digits) + ", " +
           fixed(e->upper, digits) + "]";
  }
  std::string percent_level() const {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g%%", 100.0 * options_.level);
    return b;
  }
  std::string legend() const {
    return "IQM: mean of the middle 50% of the runs' scores (floor(n/4) runs dropped at each end; "
           "over all datasets the runs are pooled). P(X > " +
           baseline_ + "): probability that a run of X beats a run of " + baseline_ +
           " (ties count 1/2), averaged over datasets. " + percent_level() +
           " percentile CIs from " + std::to_string(options_.resamples) +
           " stratified-bootstrap resamples (runs drawn with replacement within each dataset), "
           "seed " +
           std::to_string(options_.seed) + ".";
  }

  std::string render_markdown(const std::string& metric) const {
    const std::string ci = " [" + percent_level() + " CI]";
    std::string s = "| " + markdown_cell(metric) + " | variant | runs | IQM" + ci + " | P(X > " +
                    markdown_cell(baseline_) + ")" + ci + " |\n";
    s += "|---|---|---|---|---|\n";
    for (const auto& r : rows_)
      s += "| " + markdown_cell(r.dataset) + " | " + markdown_cell(r.variant) + " | " +
           std::to_string(r.runs) + " | " + with_ci(r.iqm, 1) + " | " + with_ci(r.improvement, 2) +
           " |\n";
    return s + "\n" + legend() + "\n";
  }

  std::string render_csv() const {
    std::string s = "dataset,variant,runs,iqm,iqm_low,iqm_high,p_improvement,p_low,p_high\n";
    auto fields = [](const std::optional<Estimate>& e) {
      return e ? general(e->point) + "," + general(e->lower) + "," + general(e->upper)
               : std::string(",,");
    };
    for (const auto& r : rows_)
      s += csv_field(r.dataset) + "," + csv_field(r.variant) + "," + std::to_string(r.runs) + "," +
           fields(r.iqm) + "," + fields(r.improvement) + "\n";
    return s;
  }

  std::string render_latex(const std::string& metric) const {
    const std::string ci = " [" + latex_escape(percent_level()) + " CI]";
    std::string s = "% " + latex_escape(legend()) + "\n\\begin{tabular}{llrcc}\n";
    s += latex_escape(metric) + " & variant & runs & IQM" + ci + " & $P$(X $>$ " +
         latex_escape(baseline_) + ")" + ci + " \\\\\n\\hline\n";
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const auto& r = rows_[i];
      if (r.all_datasets && (i == 0 || !rows_[i - 1].all_datasets)) s += "\\hline\n";
      s += latex_escape(r.dataset) + " & " + latex_escape(r.variant) + " & " +
           std::to_string(r.runs) + " & " + with_ci(r.iqm, 1) + " & " + with_ci(r.improvement, 2) +
           " \\\\\n";
    }
    return s + "\\end{tabular}\n";
  }

  std::string baseline_;
  BootstrapOptions options_;
  std::vector<std::string> datasets_, variants_;
  std::vector<StatsRow> rows_;
};

}  // namespace synthrl
