// `synthrl report RUNS_DIR... [--metric final|best] [--format markdown|csv|latex] [--table main|ratio]`
//   main:  rows dataset, columns variant (runs on a data fraction x < 1 are the column
//          "<variant> frac<x>", never pooled with full-data runs);
//   ratio: the paper's data-ratio study: rows dataset, one column group per variant with a column
//          per fine-tuning data fraction (config.json's "data_fraction").
// `synthrl plot RUNS_DIR... --out curves.png|svg [--column normalized_score]`
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "command.hpp"
#include "synthrl/core/check.hpp"  // before gnuplot.hpp, which uses fail<>
#include "gnuplot.hpp"
#include "runs.hpp"
#include "synthrl/eval/report.hpp"
#include "synthrl/io/run_dir.hpp"

namespace {
using synthrl::app::find_runs;

// The paper's speed table: the first update at which the mean-over-seeds learning curve of each
// variant reaches `fraction` x the baseline's final score (mean of its last four evaluations).
std::string speed_table(const std::vector<std::string>& dirs, const std::string& baseline, double fraction) {
  std::map<std::string, std::map<std::string, std::map<std::int64_t, std::vector<double>>>> curves;
  std::map<std::string, std::vector<double>> base_final;
  for (const auto& r : find_runs(dirs, "progress.csv")) {
    synthrl::RunDir run(r.dir, true);
    const auto& rows = run.rows();
    if (rows.empty() || !std::any_of(rows.front().values.begin(), rows.front().values.end(),
                                     [](const auto& kv) { return kv.first == "normalized_score"; }))
      continue;
    for (const auto& row : rows) curves[r.dataset][r.variant_label()][row.update].push_back(synthrl::RunDir::value(row, "normalized_score"));
    if (r.variant_label() == baseline) base_final[r.dataset].push_back(run.final_of("normalized_score"));
  }
  if (base_final.empty())
    synthrl::fail<synthrl::InvalidArgument>("synthrl report", "--speed-baseline", baseline, "a variant present in the runs");
  std::set<std::string> variants;
  for (const auto& [d, vs] : curves)
    for (const auto& [v, c] : vs) variants.insert(v);
  std::ostringstream os;
  os << "| updates to " << static_cast<int>(fraction * 100 + 0.5) << "% of " << baseline << " final";
  for (const auto& v : variants) os << " | " << v;
  os << " |\n|---";
  for (std::size_t i = 0; i < variants.size(); ++i) os << "|---";
  os << "|\n";
  for (const auto& [d, vs] : curves) {
    if (!base_final.count(d)) continue;
    const double target = fraction * synthrl::aggregate(base_final[d]).mean;
    os << "| " << d;
    for (const auto& v : variants) {
      auto it = vs.find(v);
      std::int64_t u = -1;
      if (it != vs.end()) {
        std::vector<std::pair<std::int64_t, double>> mean;
        for (const auto& [upd, vals] : it->second) mean.emplace_back(upd, synthrl::aggregate(vals).mean);
        u = synthrl::updates_to_reach(mean, target);
      }
      os << " | " << (u < 0 ? std::string("-") : std::to_string(u));
    }
    os << " |\n";
  }
  return os.str();
}

void setup_report(CLI::App& parent, synthrl::app::Context& ctx) {
  struct Opts {
    std::vector<std::string> dirs;
    std::string metric = "final", format = "markdown", table = "main", speed_baseline;
    double speed_fraction = 0.9;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = parent.add_subcommand("report", "Paper-style table over seeds from finished runs");
  cmd->add_option("runs", o->dirs, "Directories holding run directories")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--metric", o->metric, "final (mean of the last four evaluations) or best")
      ->check(CLI::IsMember({"final", "best"}));
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"markdown", "csv", "latex"}));
  cmd->add_option("--table", o->table,
                  "main: rows dataset, columns variant; ratio: the paper's data-ratio study, rows dataset, "
                  "a column group per variant with a column per fine-tuning data fraction (--data-fraction)")
      ->check(CLI::IsMember({"main", "ratio"}));
  cmd->add_option("--speed-baseline", o->speed_baseline,
                  "Instead: updates each variant needs to reach 90% of this variant's final score");
  cmd->add_option("--speed-fraction", o->speed_fraction, "Fraction of the baseline's final score")
      ->check(CLI::Range(0.0, 10.0));
  cmd->callback([o, &ctx] {
    if (!o->speed_baseline.empty()) {
      if (o->table != "main")
        synthrl::fail<synthrl::InvalidArgument>("synthrl report", "--table with --speed-baseline", o->table,
                                                "main (the speed table is its own table)");
      std::cout << speed_table(o->dirs, o->speed_baseline, o->speed_fraction);
      return;
    }
    std::vector<synthrl::RunRecord> recs;
    for (const auto& r : find_runs(o->dirs, "summary.json")) {
      const auto& v = r.summary[o->metric];
      if (!v.is_number()) continue;
      if (o->table == "ratio") recs.push_back({r.dataset, r.variant, r.seed, v.get<double>(), r.data_fraction});
      else recs.push_back({r.dataset, r.variant_label(), r.seed, v.get<double>()});
    }
    if (recs.empty())
      synthrl::fail<synthrl::DataError>("synthrl report", "no finished runs (summary.json) under the given directories");
    const std::string metric = o->metric == "final" ? "Average Last Four" : "Best Score";
    if (o->table == "ratio") std::cout << synthrl::RatioTable(recs).render(o->format, metric);
    else std::cout << synthrl::ResultTable(recs).render(o->format, metric);
    (void)ctx;
  });
}

void setup_plot(CLI::App& parent, synthrl::app::Context& ctx) {
  struct Opts {
    std::vector<std::string> dirs;
    std::string out, column = "normalized_score", title;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = parent.add_subcommand("plot", "Learning curves (mean ± std over seeds) with gnuplot");
  cmd->add_option("runs", o->dirs, "Directories holding run directories")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", o->out, "Output image (.png or .svg)")->required();
  cmd->add_option("--column", o->column, "progress.csv column to plot");
  cmd->add_option("--title", o->title, "Figure title");
  cmd->callback([o, &ctx] {
    namespace fs = std::filesystem;
    const fs::path out(o->out);
    (void)synthrl::app::gnuplot_terminal(out, 1, 1, "synthrl plot");  // reject bad extensions first
    // curves[dataset][variant][update] -> values over seeds
    std::map<std::string, std::map<std::string, std::map<std::int64_t, std::vector<double>>>> curves;
    for (const auto& r : find_runs(o->dirs, "progress.csv")) {
      synthrl::RunDir run(r.dir, true);
      // Runs without the column (e.g. pre-training runs, which log losses only) are not curves.
      const auto& rows = run.rows();
      const bool has = !rows.empty() && std::any_of(rows.front().values.begin(), rows.front().values.end(),
                                                    [&](const auto& kv) { return kv.first == o->column; });
      if (!has) continue;
      for (const auto& row : rows)
        curves[r.dataset][r.variant_label()][row.update].push_back(synthrl::RunDir::value(row, o->column));
    }
    if (curves.empty())
      synthrl::fail<synthrl::DataError>("synthrl plot", "no progress.csv with column \"" + o->column + "\" under the given directories");
    const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
    const fs::path data_dir = dir / (out.stem().string() + "_data");
    fs::create_directories(data_dir);
    std::ostringstream gp;
    const std::size_t panels = curves.size();
    const std::size_t cols = panels < 3 ? panels : 3, rows = (panels + cols - 1) / cols;
    gp << synthrl::app::gnuplot_terminal(out, 480 * static_cast<int>(cols), 360 * static_cast<int>(rows),
                                         "synthrl plot");
    gp << "set output '" << synthrl::app::gnuplot_temp_output(out).string() << "'\n";
    gp << "set multiplot layout " << rows << "," << cols
       << (o->title.empty() ? "" : " title '" + o->title + "'") << "\n";
    gp << "set xlabel 'updates'\nset ylabel '" << o->column << "' noenhanced\nset key top left\nset grid\n"
       << "set style fill transparent solid 0.2 noborder\n";
    int file_id = 0;
    for (const auto& [dataset, variants] : curves) {
      gp << "set title '" << dataset << "' noenhanced\nplot ";
      int k = 0;
      for (const auto& [variant, points] : variants) {
        const fs::path f = data_dir / ("curve" + std::to_string(file_id++) + ".dat");
        std::ofstream df(f);
        df << "# update mean std seeds (" << dataset << ", " << variant << ")\n";
        for (const auto& [u, vals] : points) {
          const auto c = synthrl::aggregate(vals);
          df << u << " " << c.mean << " " << c.std << " " << c.n << "\n";
        }
        gp << (k ? ", " : "") << "'" << f.string() << "' u 1:($2-$3):($2+$3) w filledcurves lc " << k + 1
           << " notitle, '' u 1:2 w linespoints lw 2 pt 7 ps 0.5 lc " << k + 1 << " title '" << variant
           << "' noenhanced";
        ++k;
      }
      gp << "\n";
    }
    gp << "unset multiplot\nset output\n";
    const fs::path script = data_dir / "plot.gp";
    synthrl::app::run_gnuplot(gp.str(), script, out, "synthrl plot");
    ctx.emit({{"plot", out.string()}, {"panels", panels}, {"script", script.string()}});
  });
}

void setup(CLI::App& parent, synthrl::app::Context& ctx) {
  setup_report(parent, ctx);
  setup_plot(parent, ctx);
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(report, setup)
