#pragma once
/// @file eval/report.hpp
/// Paper-style result tables: rows per dataset, columns per variant, "mean ± std over seeds" of a
/// per-run metric (final or best normalised score), an Average row (mean over datasets of the
/// per-dataset means; its ± is the mean of the per-dataset stds, as the paper's tables), and the
/// best entry of each row marked. Output as markdown, csv or LaTeX.
/// Also: updates needed to reach 90% of the baseline's final score (the paper's speed table).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"

namespace synthrl {

/// One finished run: where it belongs in the table and its metric value.
struct RunRecord {
  std::string dataset;  ///< row label, e.g. "hopper-medium"
  std::string variant;  ///< column label, e.g. "CQL+MDP"
  std::int64_t seed = 0;
  double value = 0.0;   ///< the chosen metric (final or best)
};

struct Cell {
  double mean = std::nan(""), std = std::nan("");
  std::size_t n = 0;
};

/// Mean and population std (numpy's default ddof=0, as the paper's scripts) over seeds.
inline Cell aggregate(const std::vector<double>& v) {
  Cell c;
  c.n = v.size();
  if (v.empty()) return c;
  double s = 0;
  for (double x : v) s += x;
  c.mean = s / static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - c.mean) * (x - c.mean);
  c.std = std::sqrt(ss / static_cast<double>(v.size()));
  return c;
}

class ResultTable {
 public:
  /// Builds the table; `variant_order` fixes the column order (others follow alphabetically).
  ResultTable(const std::vector<RunRecord>& runs, std::vector<std::string> variant_order = {}) {
    std::map<std::pair<std::string, std::string>, std::vector<double>> groups;
    std::set<std::string> vs;
    for (const auto& r : runs) {
      groups[{r.dataset, r.variant}].push_back(r.value);
      if (std::find(datasets_.begin(), datasets_.end(), r.dataset) == datasets_.end())
        datasets_.push_back(r.dataset);
      vs.insert(r.variant);
    }
    std::sort(datasets_.begin(), datasets_.end());
    for (const auto& v : variant_order)
      if (vs.count(v)) variants_.push_back(v);
    for (const auto& v : vs)
      if (std::find(variants_.begin(), variants_.end(), v) == variants_.end()) variants_.push_back(v);
    for (const auto& [key, values] : groups) cells_[key] = aggregate(values);
  }

  const std::vector<std::string>& datasets() const { return datasets_; }
  const std::vector<std::string>& variants() const { return variants_; }
  Cell cell(const std::string& dataset, const std::string& variant) const {
    auto it = cells_.find({dataset, variant});
    return it == cells_.end() ? Cell{} : it->second;
  }
  /// Average row: mean over datasets of the per-dataset means (NaN if a dataset is missing).
  Cell average(const std::string& variant) const {
    Cell c;
    double sm = 0, ss = 0;
    for (const auto& d : datasets_) {
      const Cell x = cell(d, variant);
      if (x.n == 0) return Cell{};
      sm += x.mean;
      ss += x.std;
      c.n += x.n;
    }
    const double k = static_cast<double>(datasets_.size());
    c.mean = sm / k;
    c.std = ss / k;
    return c;
  }

  /// Format: "markdown", "csv" or "latex". Best mean of each row is bold (markdown/LaTeX) or
  /// flagged with a `best` column entry (csv: one row per cell).
  std::string render(const std::string& format, const std::string& metric_name) const {
    if (format == "markdown") return render_text(metric_name, "| ", " | ", " |", "**", "**", " ± ", true);
    if (format == "latex") return render_latex(metric_name);
    if (format == "csv") return render_csv();
    fail<InvalidArgument>("ResultTable::render", "format", format, "markdown, csv or latex");
  }

 private:
  static std::string fmt(double v) {
    if (!std::isfinite(v)) return "-";
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", v);
    return b;
  }
  // Index of the best column of a row (rounded to the printed precision; ties all marked).
  std::vector<bool> best_mask(const std::vector<Cell>& row) const {
    double best = -INFINITY;
    for (const auto& c : row)
      if (c.n) best = std::max(best, std::round(c.mean * 10) / 10);
    std::vector<bool> m;
    for (const auto& c : row) m.push_back(c.n && std::round(c.mean * 10) / 10 == best);
    return m;
  }
  std::vector<std::pair<std::string, std::vector<Cell>>> rows() const {
    std::vector<std::pair<std::string, std::vector<Cell>>> out;
    for (const auto& d : datasets_) {
      std::vector<Cell> r;
      for (const auto& v : variants_) r.push_back(cell(d, v));
      out.emplace_back(d, r);
    }
    std::vector<Cell> avg;
    for (const auto& v : variants_) avg.push_back(average(v));
    out.emplace_back("Average", avg);
    return out;
  }
  std::string render_text(const std::string& metric, const std::string& open, const std::string& sep,
                          const std::string& close, const std::string& b0, const std::string& b1,
                          const std::string& pm, bool rule) const {
    std::string s = open + metric;
    for (const auto& v : variants_) s += sep + v;
    s += close + "\n";
    if (rule) {
      s += "|---";
      for (std::size_t i = 0; i < variants_.size(); ++i) s += "|---";
      s += "|\n";
    }
    for (const auto& [name, cells] : rows()) {
      const auto best = best_mask(cells);
      s += open + name;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const auto& c = cells[i];
        const std::string m = best[i] ? b0 + fmt(c.mean) + b1 : fmt(c.mean);
        s += sep + (c.n ? m + pm + fmt(c.std) : std::string("-"));
      }
      s += close + "\n";
    }
    return s;
  }
  std::string render_latex(const std::string& metric) const {
    std::string s = "\\begin{tabular}{l" + std::string(variants_.size(), 'c') + "}\n" + metric;
    for (const auto& v : variants_) s += " & " + v;
    s += " \\\\\n\\hline\n";
    const auto all = rows();
    for (std::size_t r = 0; r < all.size(); ++r) {
      if (r + 1 == all.size()) s += "\\hline\n";
      const auto& [name, cells] = all[r];
      const auto best = best_mask(cells);
      s += name;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const auto& c = cells[i];
        if (!c.n) {
          s += " & -";
          continue;
        }
        s += " & " + (best[i] ? "\\textbf{" + fmt(c.mean) + "}" : fmt(c.mean)) + " $\\pm$ " + fmt(c.std);
      }
      s += " \\\\\n";
    }
    return s + "\\end{tabular}\n";
  }
  std::string render_csv() const {
    std::string s = "dataset,variant,mean,std,seeds,best\n";
    for (const auto& [name, cells] : rows()) {
      const auto best = best_mask(cells);
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const auto& c = cells[i];
        char b[96];
        std::snprintf(b, sizeof b, "%.6g,%.6g,%zu,%d", c.mean, c.std, c.n, best[i] ? 1 : 0);
        s += name + "," + variants_[i] + "," + b + "\n";
      }
    }
    return s;
  }

  std::vector<std::string> datasets_, variants_;
  std::map<std::pair<std::string, std::string>, Cell> cells_;
};

/// First update at which a learning curve (update, score) reaches `target` (the paper's
/// "updates to 90% of the baseline's final score"); -1 if never.
inline std::int64_t updates_to_reach(const std::vector<std::pair<std::int64_t, double>>& curve,
                                     double target) {
  for (const auto& [u, s] : curve)
    if (s >= target) return u;
  return -1;
}

}  // namespace synthrl
