#pragma once
/// @file eval/speed_table.hpp
/// The paper's speed table: per dataset, the updates each variant needs to reach a fraction f
/// (0.9) of the baseline's final score. On dataset d, with K baseline runs of final scores
/// F_1..F_K (final = mean of a run's last four evaluations) and variant v's runs:
///
///   target_d   = f · 1/K · sum_k F_k
///   curve_v(u) = mean score at update u over v's runs that evaluated at u (the mean learning
///   curve) updates_v  = min { u : curve_v(u) >= target_d }  (updates_to_reach, eval/report.hpp),
///                "not reached" when no evaluation gets there
///
/// Cells are "-" where the variant has no runs on d or the baseline has none (no target).

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/eval/escape.hpp"
#include "synthrl/eval/report.hpp"

namespace synthrl {

/// One run's learning curve.
struct CurveRecord {
  std::string dataset, variant;
  std::vector<std::pair<std::int64_t, double>> curve;  ///< (update, score), one per evaluation
  double final = 0.0;  ///< the run's final score (mean of its last four evaluations)
};

class SpeedTable {
 public:
  /// What a cell holds: an update count, "not reached", or nothing ("-").
  struct Entry {
    bool has_runs = false, has_target = false;
    std::optional<std::int64_t> updates;  ///< set when reached
  };

  /// `baseline` must be one of the runs' variants; 0 < fraction; `variant_order` fixes the
  /// column order (others follow alphabetically).
  SpeedTable(const std::vector<CurveRecord>& runs, std::string baseline, double fraction = 0.9,
             std::vector<std::string> variant_order = {})
      : baseline_(std::move(baseline)), fraction_(fraction) {
    constexpr const char* where = "SpeedTable::SpeedTable";
    require(fraction > 0.0 && std::isfinite(fraction), where, "fraction", fraction, "> 0");
    std::map<std::string, std::vector<double>> finals;
    std::vector<std::string> variants;
    for (const auto& r : runs) {
      auto& points = curves_[{r.dataset, r.variant}];
      for (const auto& [u, score] : r.curve) points[u].push_back(score);
      if (r.variant == baseline_) finals[r.dataset].push_back(r.final);
      datasets_.push_back(r.dataset);
      variants.push_back(r.variant);
    }
    datasets_ = report_detail::ordered_names(datasets_, {});
    variants_ = report_detail::ordered_names(variants, variant_order);
    if (finals.empty()) {
      const std::string known = report_detail::joined(variants_);
      fail<InvalidArgument>(where, "baseline variant", baseline_,
                            known.empty() ? std::string("a variant with runs") : "one of " + known);
    }
    for (const auto& [d, f] : finals) targets_[d] = fraction_ * aggregate(f).mean;
  }

  const std::vector<std::string>& datasets() const { return datasets_; }
  const std::vector<std::string>& variants() const { return variants_; }
  /// f times the baseline's mean final score on `dataset` (none without baseline runs).
  std::optional<double> target(const std::string& dataset) const {
    auto it = targets_.find(dataset);
    return it == targets_.end() ? std::nullopt : std::optional<double>(it->second);
  }
  /// The mean learning curve over the variant's runs: (update, mean score), ascending updates.
  std::vector<std::pair<std::int64_t, double>> mean_curve(const std::string& dataset,
                                                          const std::string& variant) const {
    std::vector<std::pair<std::int64_t, double>> out;
    auto it = curves_.find({dataset, variant});
    if (it == curves_.end()) return out;
    for (const auto& [u, scores] : it->second) out.emplace_back(u, aggregate(scores).mean);
    return out;
  }
  Entry entry(const std::string& dataset, const std::string& variant) const {
    Entry e;
    e.has_runs = curves_.count({dataset, variant}) > 0;
    const auto t = target(dataset);
    e.has_target = t.has_value();
    if (e.has_runs && t) {
      const std::int64_t u = updates_to_reach(mean_curve(dataset, variant), *t);
      if (u >= 0) e.updates = u;
    }
    return e;
  }

  /// "markdown" (a table and a legend line), "csv" (dataset,variant,target,updates,reached with
  /// empty fields where there is nothing) or "latex" (labels escaped, legend as a % comment).
  std::string render(const std::string& format) const {
    if (format == "markdown") return render_text(false);
    if (format == "latex") return render_text(true);
    if (format == "csv") return render_csv();
    fail<InvalidArgument>("SpeedTable::render", "format", format, "markdown, csv or latex");
  }

 private:
  static std::string cell_text(const Entry& e) {
    if (!e.has_runs || !e.has_target) return "-";
    return e.updates ? std::to_string(*e.updates) : std::string("not reached");
  }
  std::string legend() const {
    return "Updates until the mean learning curve over seeds first reaches " +
           format_percent(fraction_) + " of " + baseline_ +
           "'s final score (mean over its seeds of the mean of their last four evaluations).";
  }
  std::string render_text(bool latex) const {
    auto label = [latex](const std::string& s) {
      return latex ? latex_escape(s) : markdown_cell(s);
    };
    const std::string sep = latex ? " & " : " | ", open = latex ? "" : "| ";
    const std::string close = latex ? " \\\\\n" : " |\n";
    std::string s = latex ? "% " + latex_escape(legend()) + "\n\\begin{tabular}{l" +
                                std::string(variants_.size(), 'r') + "}\n"
                          : "";
    s += open + label("updates to " + format_percent(fraction_) + " of " + baseline_ + " final");
    for (const auto& v : variants_) s += sep + label(v);
    s += close;
    if (latex)
      s += "\\hline\n";
    else {
      s += "|---";
      for (std::size_t i = 0; i < variants_.size(); ++i) s += "|---";
      s += "|\n";
    }
    for (const auto& d : datasets_) {
      s += open + label(d);
      for (const auto& v : variants_) s += sep + cell_text(entry(d, v));
      s += close;
    }
    return s + (latex ? "\\end{tabular}\n" : "\n" + legend() + "\n");
  }
  std::string render_csv() const {
    std::string s = "dataset,variant,target,updates,reached\n";
    for (const auto& d : datasets_)
      for (const auto& v : variants_) {
        const Entry e = entry(d, v);
        if (!e.has_runs) continue;
        char t[48] = "";
        if (const auto x = target(d)) std::snprintf(t, sizeof t, "%.6g", *x);
        s += csv_field(d) + "," + csv_field(v) + "," + t + "," +
             (e.updates ? std::to_string(*e.updates) : std::string()) + "," +
             (e.has_target ? (e.updates ? "1" : "0") : "") + "\n";
      }
    return s;
  }

  std::string baseline_;
  double fraction_;
  std::vector<std::string> datasets_, variants_;
  std::map<std::pair<std::string, std::string>, std::map<std::int64_t, std::vector<double>>>
      curves_;
  std::map<std::string, double> targets_;
};

}  // namespace synthrl
