#pragma once
/// @file eval/report.hpp
/// Paper-style result tables: rows per dataset, columns per variant, "mean ± std over seeds" of a
/// per-run metric (final or best normalised score), an Average row (mean over datasets of the
/// per-dataset means; its ± is the mean of the per-dataset stds, as the paper's tables), and the
/// best entry of each row marked. Output as markdown, csv or LaTeX (labels through latex_escape,
/// eval/escape.hpp).
/// Also: updates needed to reach 90% of the baseline's final score (the paper's speed table), and
/// the paper's data-ratio study as a table (RatioTable): rows per dataset, one column group per
/// variant with a column per fine-tuning data fraction, the best variant of each (row, fraction)
/// marked.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/format.hpp"
#include "synthrl/eval/escape.hpp"

namespace synthrl {

/// One finished run: where it belongs in the table and its metric value.
struct RunRecord {
  std::string dataset;  ///< row label, e.g. "hopper-medium"
  std::string variant;  ///< column label, e.g. "CQL+MDP"
  std::int64_t seed = 0;
  double value = 0.0;     ///< the chosen metric (final or best)
  double fraction = 1.0;  ///< fraction of the offline data fine-tuned on (RatioTable columns)
};

/// The baseline of a comparison among `variants` (in table order): the first whose name has no
/// '+' (CQL among CQL+MDP, CQL), else the first; "" when there are none.
inline std::string default_baseline(const std::vector<std::string>& variants) {
  for (const auto& v : variants)
    if (v.find('+') == std::string::npos) return v;
  return variants.empty() ? std::string() : variants.front();
}

/// Fractions in run-directory names and table headers: the shortest exact decimal ("0.25").
inline std::string format_fraction(double x) { return shortest_decimal(x); }

/// A fraction as a percentage for table headers: 0.1 -> "10%", 0.125 -> "12.5%".
inline std::string format_percent(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g%%", 100.0 * x);
  return b;
}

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

namespace report_detail {
inline std::string fmt1(double v) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}
inline double round1(double v) { return std::round(v * 10) / 10; }

// Average row: means and stds averaged over `datasets` (cell_of(d)); empty if one is missing.
template <class CellOf>
Cell average_over(const std::vector<std::string>& datasets, CellOf cell_of) {
  Cell c;
  double sm = 0, ss = 0;
  for (const auto& d : datasets) {
    const Cell x = cell_of(d);
    if (x.n == 0) return Cell{};
    sm += x.mean;
    ss += x.std;
    c.n += x.n;
  }
  const double k = static_cast<double>(datasets.size());
  c.mean = sm / k;
  c.std = ss / k;
  return c;
}

// LaTeX body: one line per (name, cells) row, \hline before the last (Average) row, the
// best cells of a row (`best(cells)`) in bold, empty cells "-".
template <class Rows, class Best>
std::string latex_rows(const Rows& all, Best best_of) {
  std::string s;
  for (std::size_t r = 0; r < all.size(); ++r) {
    if (r + 1 == all.size()) s += "\\hline\n";
    const auto& [name, cells] = all[r];
    const auto best = best_of(cells);
    s += latex_escape(name);
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const auto& c = cells[i];
      if (!c.n) {
        s += " & -";
        continue;
      }
      s += " & " + (best[i] ? "\\textbf{" + fmt1(c.mean) + "}" : fmt1(c.mean)) + " $\\pm$ " +
           fmt1(c.std);
    }
    s += " \\\\\n";
  }
  return s;
}
// CSV fields "mean,std,seeds,best" of one cell.
template <class Cell>
std::string csv_cell(const Cell& c, bool best) {
  char b[96];
  std::snprintf(b, sizeof b, "%.6g,%.6g,%zu,%d", c.mean, c.std, c.n, best ? 1 : 0);
  return b;
}
// Appends `name` to `names` unless it is there already (first-seen order).
inline void add_once(std::vector<std::string>& names, const std::string& name) {
  if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
}
// The distinct names of `present`: those in `preferred` first, in its order, then the others
// alphabetically.
inline std::vector<std::string> ordered_names(std::vector<std::string> present,
                                              const std::vector<std::string>& preferred) {
  std::sort(present.begin(), present.end());
  present.erase(std::unique(present.begin(), present.end()), present.end());
  std::vector<std::string> out;
  for (const auto& v : preferred)
    if (std::binary_search(present.begin(), present.end(), v)) add_once(out, v);
  for (const auto& v : present) add_once(out, v);
  return out;
}
// "a, b, c".
inline std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& v : names) s += (s.empty() ? "" : ", ") + v;
  return s;
}
}  // namespace report_detail

class ResultTable {
 public:
  /// Builds the table; `variant_order` fixes the column order (others follow alphabetically).
  ResultTable(const std::vector<RunRecord>& runs, std::vector<std::string> variant_order = {}) {
    std::map<std::pair<std::string, std::string>, std::vector<double>> groups;
    std::vector<std::string> vs;
    for (const auto& r : runs) {
      groups[{r.dataset, r.variant}].push_back(r.value);
      datasets_.push_back(r.dataset);
      vs.push_back(r.variant);
    }
    datasets_ = report_detail::ordered_names(datasets_, {});
    variants_ = report_detail::ordered_names(vs, variant_order);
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
    return report_detail::average_over(datasets_,
                                       [&](const std::string& d) { return cell(d, variant); });
  }

  /// Format: "markdown", "csv" or "latex". Best mean of each row is bold (markdown/LaTeX) or
  /// flagged with a `best` column entry (csv: one row per cell).
  std::string render(const std::string& format, const std::string& metric_name) const {
    if (format == "markdown")
      return render_text(metric_name, "| ", " | ", " |", "**", "**", " ± ", true);
    if (format == "latex") return render_latex(metric_name);
    if (format == "csv") return render_csv();
    fail<InvalidArgument>("ResultTable::render", "format", format, "markdown, csv or latex");
  }

 private:
  static std::string fmt(double v) { return report_detail::fmt1(v); }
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
  std::string render_text(const std::string& metric, const std::string& open,
                          const std::string& sep, const std::string& close, const std::string& b0,
                          const std::string& b1, const std::string& pm, bool rule) const {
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
    std::string s =
        "\\begin{tabular}{l" + std::string(variants_.size(), 'c') + "}\n" + latex_escape(metric);
    for (const auto& v : variants_) s += " & " + latex_escape(v);
    s += " \\\\\n\\hline\n";
    s += report_detail::latex_rows(rows(), [this](const auto& cells) { return best_mask(cells); });
    return s + "\\end{tabular}\n";
  }
  std::string render_csv() const {
    std::string s = "dataset,variant,mean,std,seeds,best\n";
    for (const auto& [name, cells] : rows()) {
      const auto best = best_mask(cells);
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const auto& c = cells[i];
        s += name + "," + variants_[i] + "," + report_detail::csv_cell(c, best[i]) + "\n";
      }
    }
    return s;
  }

  std::vector<std::string> datasets_, variants_;
  std::map<std::pair<std::string, std::string>, Cell> cells_;
};

/// The paper's data-ratio study: rows per dataset (sorted) and an Average row (as ResultTable:
/// mean of the per-dataset means, ± the mean of the per-dataset stds), one column group per
/// variant with a column per fine-tuning data fraction (ascending), cells "mean ± std over
/// seeds". In each row the best variant at each fraction is marked (rounded to the printed
/// precision; ties all marked): the question is whether pre-training helps at that data ratio.
class RatioTable {
 public:
  struct Column {
    std::string variant;
    double fraction = 1.0;
  };

  /// `variant_order` fixes the group order (others follow alphabetically). Every record's
  /// fraction must be in (0, 1].
  explicit RatioTable(const std::vector<RunRecord>& runs,
                      std::vector<std::string> variant_order = {}) {
    std::map<Key, std::vector<double>> groups;
    std::vector<std::string> vs;
    std::set<std::pair<std::string, double>> cols;
    std::set<double> fr;
    for (const auto& r : runs) {
      if (!(r.fraction > 0.0 && r.fraction <= 1.0))
        fail<InvalidArgument>("RatioTable::RatioTable",
                              "fraction of " + r.dataset + "/" + r.variant, r.fraction,
                              "in (0, 1]");
      groups[{r.dataset, r.variant, r.fraction}].push_back(r.value);
      datasets_.push_back(r.dataset);
      vs.push_back(r.variant);
      cols.insert({r.variant, r.fraction});
      fr.insert(r.fraction);
    }
    datasets_ = report_detail::ordered_names(datasets_, {});
    const std::vector<std::string> variants = report_detail::ordered_names(vs, variant_order);
    fractions_.assign(fr.begin(), fr.end());
    for (const auto& v : variants)
      for (double f : fractions_)
        if (cols.count({v, f})) columns_.push_back({v, f});
    for (const auto& [key, values] : groups) cells_[key] = aggregate(values);
  }

  const std::vector<std::string>& datasets() const { return datasets_; }
  const std::vector<Column>& columns() const { return columns_; }
  const std::vector<double>& fractions() const { return fractions_; }  ///< distinct, ascending
  Cell cell(const std::string& dataset, const std::string& variant, double fraction) const {
    auto it = cells_.find({dataset, variant, fraction});
    return it == cells_.end() ? Cell{} : it->second;
  }
  /// Average row entry (NaN when a dataset lacks this variant and fraction).
  Cell average(const std::string& variant, double fraction) const {
    return report_detail::average_over(
        datasets_, [&](const std::string& d) { return cell(d, variant, fraction); });
  }

  /// Format: "markdown" (headers "<variant> <percent>"), "latex" (a \multicolumn row of variants
  /// over a row of percentages) or "csv" (one line per cell: dataset,variant,fraction,mean,std,
  /// seeds,best).
  std::string render(const std::string& format, const std::string& metric_name) const {
    if (format == "markdown") return render_markdown(metric_name);
    if (format == "latex") return render_latex(metric_name);
    if (format == "csv") return render_csv();
    fail<InvalidArgument>("RatioTable::render", "format", format, "markdown, csv or latex");
  }

 private:
  using Key = std::tuple<std::string, std::string, double>;

  std::vector<std::pair<std::string, std::vector<Cell>>> rows() const {
    std::vector<std::pair<std::string, std::vector<Cell>>> out;
    for (const auto& d : datasets_) {
      std::vector<Cell> r;
      for (const auto& c : columns_) r.push_back(cell(d, c.variant, c.fraction));
      out.emplace_back(d, r);
    }
    std::vector<Cell> avg;
    for (const auto& c : columns_) avg.push_back(average(c.variant, c.fraction));
    out.emplace_back("Average", avg);
    return out;
  }
  // Best variant of a row at each fraction.
  std::vector<bool> best_mask(const std::vector<Cell>& row) const {
    std::map<double, double> best;
    for (std::size_t i = 0; i < row.size(); ++i)
      if (row[i].n) {
        auto [it, fresh] = best.emplace(columns_[i].fraction, report_detail::round1(row[i].mean));
        if (!fresh) it->second = std::max(it->second, report_detail::round1(row[i].mean));
      }
    std::vector<bool> m;
    for (std::size_t i = 0; i < row.size(); ++i)
      m.push_back(row[i].n && report_detail::round1(row[i].mean) == best.at(columns_[i].fraction));
    return m;
  }
  std::string render_markdown(const std::string& metric) const {
    using report_detail::fmt1;
    std::string s = "| " + metric;
    for (const auto& c : columns_) s += " | " + c.variant + " " + format_percent(c.fraction);
    s += " |\n|---";
    for (std::size_t i = 0; i < columns_.size(); ++i) s += "|---";
    s += "|\n";
    for (const auto& [name, cells] : rows()) {
      const auto best = best_mask(cells);
      s += "| " + name;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const auto& c = cells[i];
        const std::string m = best[i] ? "**" + fmt1(c.mean) + "**" : fmt1(c.mean);
        s += " | " + (c.n ? m + " ± " + fmt1(c.std) : std::string("-"));
      }
      s += " |\n";
    }
    return s;
  }
  std::string render_latex(const std::string& metric) const {
    using report_detail::fmt1;
    // Column groups: consecutive columns of one variant.
    std::vector<std::pair<std::string, std::size_t>> groups;
    for (const auto& c : columns_) {
      if (groups.empty() || groups.back().first != c.variant) groups.emplace_back(c.variant, 0);
      ++groups.back().second;
    }
    std::string spec = "l";
    for (const auto& g : groups) spec += "|" + std::string(g.second, 'c');
    std::string s = "\\begin{tabular}{" + spec + "}\n";
    for (const auto& g : groups)
      s += " & \\multicolumn{" + std::to_string(g.second) + "}{c}{" + latex_escape(g.first) + "}";
    s += " \\\\\n" + latex_escape(metric);
    for (const auto& c : columns_) {
      std::string p = format_percent(c.fraction);
      p.insert(p.size() - 1, "\\");
      s += " & " + p;
    }
    s += " \\\\\n\\hline\n";
    s += report_detail::latex_rows(rows(), [this](const auto& cells) { return best_mask(cells); });
    return s + "\\end{tabular}\n";
  }
  std::string render_csv() const {
    std::string s = "dataset,variant,fraction,mean,std,seeds,best\n";
    for (const auto& [name, cells] : rows()) {
      const auto best = best_mask(cells);
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const auto& c = cells[i];
        s += name + "," + columns_[i].variant + "," + format_fraction(columns_[i].fraction) + "," +
             report_detail::csv_cell(c, best[i]) + "\n";
      }
    }
    return s;
  }

  std::vector<std::string> datasets_;
  std::vector<Column> columns_;
  std::vector<double> fractions_;
  std::map<Key, Cell> cells_;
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
