// `synthrl report RUNS_DIR... [--metric final|best] [--format markdown|csv|latex]
//      [--table main|ratio|speed] [--stats] [--baseline NAME] [--bootstrap N] [--seed S]`
//   main:  rows dataset, columns variant (runs on a data fraction x < 1 are the column
//          "<variant> frac<x>", never pooled with full-data runs);
//   ratio: the paper's data-ratio study: rows dataset, one column group per variant with a column
//          per fine-tuning data fraction (config.json's "data_fraction");
//   speed: updates each variant needs to reach 90% of the baseline's final score
//          (eval/speed_table.hpp);
//   --stats: IQM and probability of improvement over the baseline with stratified-bootstrap CIs,
//          per dataset and over all datasets (eval/stats_table.hpp).
// `synthrl plot RUNS_DIR... --out curves.png|svg [--column normalized_score] [--iqm]`
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "command.hpp"
#include "gnuplot.hpp"
#include "runs.hpp"
#include "synthrl/core/check.hpp"  // before gnuplot.hpp, which uses fail<>
#include "synthrl/eval/aggregate_metrics.hpp"
#include "synthrl/eval/bootstrap.hpp"
#include "synthrl/eval/report.hpp"
#include "synthrl/eval/speed_table.hpp"
#include "synthrl/eval/stats_table.hpp"
#include "synthrl/io/run_dir.hpp"

namespace {
using synthrl::app::find_runs;

// Every run's normalised-score learning curve and final score (runs without the column, such as
// pre-training runs, are skipped).
std::vector<synthrl::CurveRecord> learning_curves(const std::vector<std::string>& dirs) {
  std::vector<synthrl::CurveRecord> out;
  for (const auto& r : find_runs(dirs, "progress.csv")) {
    const auto run = synthrl::RunDir::read_only(r.dir);
    const auto& rows = run.rows();
    if (rows.empty() || !std::any_of(rows.front().values.begin(), rows.front().values.end(),
                                     [](const auto& kv) { return kv.first == "normalized_score"; }))
      continue;
    synthrl::CurveRecord c{r.dataset, r.variant_label(), {}, run.final_of("normalized_score")};
    for (const auto& row : rows)
      c.curve.emplace_back(row.update, synthrl::RunDir::value(row, "normalized_score"));
    out.push_back(std::move(c));
  }
  return out;
}

// The variant labels of `names` in table order (sorted), and the baseline among them: `chosen`
// if given (it must be one of them), else default_baseline.
std::string pick_baseline(std::vector<std::string> names, const std::string& chosen) {
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  if (chosen.empty()) return synthrl::default_baseline(names);
  if (std::find(names.begin(), names.end(), chosen) == names.end()) {
    std::string known;
    for (const auto& v : names) known += (known.empty() ? "" : ", ") + v;
    synthrl::fail<synthrl::InvalidArgument>("synthrl report", "--baseline", chosen,
                                            "a variant of the runs: " + known);
  }
  return chosen;
}

void setup_report(CLI::App& parent, synthrl::app::Context& /*ctx: the table goes to stdout*/) {
  struct Opts {
    std::vector<std::string> dirs;
    std::string metric = "final", format = "markdown", table = "main", baseline, speed_baseline;
    double speed_fraction = 0.9;
    bool stats = false;
    std::size_t resamples = 2000;
    std::uint64_t seed = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = parent.add_subcommand("report", "Paper-style table over seeds from finished runs");
  cmd->footer(
      "--stats: per dataset and over all datasets, for each variant, the IQM (mean of the middle "
      "50% of runs; floor(n/4) runs dropped at each end) and the probability of improvement "
      "P(X > baseline) (a run of X beats a run of the baseline, ties 1/2, averaged over "
      "datasets), each with a 95% percentile CI from --bootstrap stratified resamples (runs "
      "drawn with replacement within each dataset) seeded by --seed: the same runs and seed "
      "give the same table.\n--table speed: per dataset, the first update at which each "
      "variant's mean learning curve over seeds reaches --speed-fraction (90%) of the "
      "baseline's final score (mean over its seeds of the mean of their last four "
      "evaluations); \"not reached\" otherwise.\nThe baseline is --baseline, else the first "
      "variant (sorted) whose name has no '+', else the first variant.");
  cmd->add_option("runs", o->dirs, "Directories holding run directories")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--metric", o->metric, "final (mean of the last four evaluations) or best")
      ->check(CLI::IsMember({"final", "best"}));
  cmd->add_option("--format", o->format, "Output format")
      ->check(CLI::IsMember({"markdown", "csv", "latex"}));
  cmd->add_option("--table", o->table,
                  "main: rows dataset, columns variant; ratio: the paper's data-ratio study, rows "
                  "dataset, a column group per variant with a column per fine-tuning data fraction "
                  "(--data-fraction); speed: updates each variant needs to reach 90% of the "
                  "baseline's final score")
      ->check(CLI::IsMember({"main", "ratio", "speed"}));
  cmd->add_flag("--stats", o->stats,
                "Instead of mean ± std: IQM and probability of improvement over the baseline, "
                "with 95% stratified-bootstrap CIs, per dataset and over all datasets");
  cmd->add_option("--baseline", o->baseline,
                  "Baseline variant of --stats and --table speed (default: the first without '+')");
  cmd->add_option("--bootstrap", o->resamples, "Bootstrap resamples of --stats (default 2000)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{10000000}));
  cmd->add_option("--seed", o->seed, "Seed of the --stats bootstrap (default 0)");
  cmd->add_option("--speed-baseline", o->speed_baseline, "Same as --table speed --baseline NAME");
  cmd->add_option("--speed-fraction", o->speed_fraction, "Fraction of the baseline's final score")
      ->check(CLI::Range(0.0, 10.0));
  cmd->callback([o] {
    using synthrl::InvalidArgument;
    if (!o->speed_baseline.empty()) {
      if (o->table != "main" && o->table != "speed")
        synthrl::fail<InvalidArgument>("synthrl report", "--table with --speed-baseline", o->table,
                                       "speed (the speed table is its own table)");
      if (!o->baseline.empty() && o->baseline != o->speed_baseline)
        synthrl::fail<InvalidArgument>("synthrl report", "--baseline", o->baseline,
                                       "the --speed-baseline " + o->speed_baseline);
      o->table = "speed";
      o->baseline = o->speed_baseline;
    }
    if (o->stats && o->table != "main")
      synthrl::fail<InvalidArgument>("synthrl report", "--table with --stats", o->table,
                                     "main (--stats is its own table)");
    if (o->table == "speed") {
      const auto curves = learning_curves(o->dirs);
      if (curves.empty())
        synthrl::fail<synthrl::DataError>(
            "synthrl report", "no progress.csv with normalized_score under the given directories");
      std::vector<std::string> names;
      for (const auto& c : curves) names.push_back(c.variant);
      const std::string baseline = pick_baseline(names, o->baseline);
      std::cout << synthrl::SpeedTable(curves, baseline, o->speed_fraction).render(o->format);
      return;
    }
    std::vector<synthrl::RunRecord> recs;
    std::vector<std::string> skipped;
    for (const auto& r : find_runs(o->dirs, "summary.json")) {
      if (!r.summary.contains(o->metric) || !r.summary[o->metric].is_number()) {
        skipped.push_back(r.dir.string());
        continue;
      }
      const auto& v = r.summary[o->metric];
      if (o->table == "ratio")
        recs.push_back({r.dataset, r.variant, r.seed, v.get<double>(), r.data_fraction});
      else
        recs.push_back({r.dataset, r.variant_label(), r.seed, v.get<double>()});
    }
    if (!skipped.empty())  // never silently (a warning, also with --quiet): it changes the table
      std::cerr << "synthrl report: left out " << skipped.size() << " run(s) whose summary.json "
                << "has no numeric \"" << o->metric << "\" (first: " << skipped.front() << ")\n";
    if (recs.empty())
      synthrl::fail<synthrl::DataError>(
          "synthrl report", "no finished runs (summary.json) under the given directories");
    const std::string metric = o->metric == "final" ? "Average Last Four" : "Best Score";
    if (o->stats) {
      std::vector<std::string> names;
      for (const auto& r : recs) names.push_back(r.variant);
      synthrl::BootstrapOptions boot;
      boot.resamples = o->resamples;
      boot.seed = o->seed;
      std::cout << synthrl::StatsTable(recs, pick_baseline(names, o->baseline), boot)
                       .render(o->format, metric);
    } else if (o->table == "ratio") {
      std::cout << synthrl::RatioTable(recs).render(o->format, metric);
    } else {
      std::cout << synthrl::ResultTable(recs).render(o->format, metric);
    }
  });
}

// curves[dataset][variant][update] -> the values of the variant's runs (seeds) at that update.
using Curves =
    std::map<std::string, std::map<std::string, std::map<std::int64_t, std::vector<double>>>>;

using synthrl::app::gnuplot_quote;

// `s` on one line (a label in a data file's comment): control characters become spaces.
std::string one_line(std::string s) {
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  return s;
}

// `plot --iqm`: one panel, per variant the IQM over datasets x runs of the column at each update
// with its stratified-bootstrap CI band (eval/bootstrap.hpp: runs resampled within each dataset,
// every point from its own Rng(seed)). A point needs runs of the variant on every dataset at that
// update; a variant with none is left out. Returns the curves drawn.
std::size_t plot_iqm(const Curves& curves, const std::filesystem::path& out,
                     const std::filesystem::path& data_dir, const std::string& column,
                     const std::string& title, const synthrl::BootstrapOptions& boot,
                     std::ostringstream& gp) {
  std::set<std::string> variants;
  for (const auto& [d, vs] : curves)
    for (const auto& [v, points] : vs) variants.insert(v);
  gp << synthrl::app::gnuplot_terminal(out, 720, 480, "synthrl plot");
  gp << "set output " << gnuplot_quote(synthrl::app::gnuplot_temp_output(out).string()) << "\n";
  const std::string what = "IQM over " + std::to_string(curves.size()) + " datasets, " +
                           synthrl::format_percent(boot.level) + " stratified-bootstrap CI";
  gp << "set title " << gnuplot_quote(title.empty() ? what : title) << " noenhanced\n"
     << "set xlabel 'updates'\nset ylabel " << gnuplot_quote("IQM of " + column)
     << " noenhanced\nset key top left\nset grid\nset style fill transparent solid 0.2 noborder\n";
  std::size_t drawn = 0;
  std::string plot;
  for (const auto& v : variants) {
    std::set<std::int64_t> updates;
    for (const auto& [d, vs] : curves)
      if (auto it = vs.find(v); it != vs.end())
        for (const auto& [u, vals] : it->second) updates.insert(u);
    std::ostringstream rows;
    rows.precision(17);
    for (std::int64_t u : updates) {
      synthrl::TaskScores scores;  // [dataset][run], scores sorted
      for (const auto& [d, vs] : curves) {
        auto it = vs.find(v);
        if (it == vs.end() || !it->second.count(u)) break;
        scores.push_back(it->second.at(u));
        std::sort(scores.back().begin(), scores.back().end());
      }
      if (scores.size() != curves.size()) continue;
      const auto e = synthrl::bootstrap_estimate(scores, synthrl::aggregate_iqm, boot);
      rows << u << " " << e.point << " " << e.lower << " " << e.upper << " "
           << synthrl::total_runs(scores) << "\n";
    }
    if (rows.str().empty()) continue;
    const auto f = data_dir / ("iqm" + std::to_string(drawn) + ".dat");
    synthrl::write_file_atomic(
        f.string(), "# update iqm ci_lower ci_upper runs (" + one_line(v) + ")\n" + rows.str());
    const auto lc = std::to_string(drawn + 1);
    plot += (drawn ? ", " : "") + gnuplot_quote(f.string()) + " u 1:3:4 w filledcurves lc " + lc +
            " notitle, '' u 1:2 w linespoints lw 2 pt 7 ps 0.5 lc " + lc + " title " +
            gnuplot_quote(v) + " noenhanced";
    ++drawn;
  }
  if (!drawn)
    synthrl::fail<synthrl::DataError>("synthrl plot --iqm",
                                      "no variant has runs on every dataset at a common update");
  gp << "plot " << plot << "\nset output\n";
  return drawn;
}

// Writes the data files and the script of `plot` into `data_dir` and runs gnuplot; returns the
// JSON result.
template <class Opts>
nlohmann::json draw_plot(const Opts& o, const Curves& curves, const std::filesystem::path& out,
                         const std::filesystem::path& data_dir) {
  namespace fs = std::filesystem;
  std::ostringstream gp;
  if (o.iqm) {
    synthrl::BootstrapOptions boot;
    boot.resamples = o.resamples;
    boot.seed = o.seed;
    const std::size_t drawn = plot_iqm(curves, out, data_dir, o.column, o.title, boot, gp);
    const fs::path script = data_dir / "plot.gp";
    synthrl::app::run_gnuplot(gp.str(), script, out, "synthrl plot");
    return {{"plot", out.string()},
            {"panels", 1},
            {"curves", drawn},
            {"datasets", curves.size()},
            {"script", script.string()}};
  }
  const std::size_t panels = curves.size();
  const std::size_t cols = panels < 3 ? panels : 3, rows = (panels + cols - 1) / cols;
  gp << synthrl::app::gnuplot_terminal(out, 480 * static_cast<int>(cols),
                                       360 * static_cast<int>(rows), "synthrl plot");
  gp << "set output " << gnuplot_quote(synthrl::app::gnuplot_temp_output(out).string()) << "\n";
  gp << "set multiplot layout " << rows << "," << cols
     << (o.title.empty() ? "" : " title " + gnuplot_quote(o.title) + " noenhanced") << "\n";
  gp << "set xlabel 'updates'\nset ylabel " << gnuplot_quote(o.column)
     << " noenhanced\nset key top left\nset grid\n"
     << "set style fill transparent solid 0.2 noborder\n";
  int file_id = 0;
  for (const auto& [dataset, variants] : curves) {
    gp << "set title " << gnuplot_quote(dataset) << " noenhanced\nplot ";
    int k = 0;
    for (const auto& [variant, points] : variants) {
      const fs::path f = data_dir / ("curve" + std::to_string(file_id++) + ".dat");
      std::ostringstream df;
      df.precision(6);
      df << "# update mean std seeds (" << one_line(dataset) << ", " << one_line(variant) << ")\n";
      for (const auto& [u, vals] : points) {
        const auto c = synthrl::aggregate(vals);
        df << u << " " << c.mean << " " << c.std << " " << c.n << "\n";
      }
      synthrl::write_file_atomic(f.string(), df.str());
      gp << (k ? ", " : "") << gnuplot_quote(f.string())
         << " u 1:($2-$3):($2+$3) w filledcurves lc " << k + 1
         << " notitle, '' u 1:2 w linespoints lw 2 pt 7 ps 0.5 lc " << k + 1 << " title "
         << gnuplot_quote(variant) << " noenhanced";
      ++k;
    }
    gp << "\n";
  }
  gp << "unset multiplot\nset output\n";
  const fs::path script = data_dir / "plot.gp";
  synthrl::app::run_gnuplot(gp.str(), script, out, "synthrl plot");
  return {{"plot", out.string()}, {"panels", panels}, {"script", script.string()}};
}

void setup_plot(CLI::App& parent, synthrl::app::Context& ctx) {
  struct Opts {
    std::vector<std::string> dirs;
    std::string out, column = "normalized_score", title;
    bool iqm = false;
    std::size_t resamples = 2000;
    std::uint64_t seed = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = parent.add_subcommand(
      "plot", "Learning curves (mean ± std over seeds; --iqm: IQM over datasets) with gnuplot");
  cmd->add_option("runs", o->dirs, "Directories holding run directories")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", o->out, "Output image (.png or .svg)")->required();
  cmd->add_option("--column", o->column, "progress.csv column to plot");
  cmd->add_option("--title", o->title, "Figure title");
  cmd->add_flag("--iqm", o->iqm,
                "Instead: one panel, per variant the IQM over all datasets and runs at each update "
                "with a 95% stratified-bootstrap CI band");
  cmd->add_option("--bootstrap", o->resamples, "Bootstrap resamples per --iqm point (default 2000)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{10000000}));
  cmd->add_option("--seed", o->seed, "Seed of the --iqm bootstrap (default 0)");
  cmd->callback([o, &ctx] {
    namespace fs = std::filesystem;
    const fs::path out(o->out);
    (void)synthrl::app::gnuplot_terminal(out, 1, 1, "synthrl plot");  // reject bad extensions first
    // curves[dataset][variant][update] -> values over seeds
    Curves curves;
    std::size_t without = 0, with_nan = 0;
    std::string first_nan;
    for (const auto& r : find_runs(o->dirs, "progress.csv")) {
      const auto run = synthrl::RunDir::read_only(r.dir);
      // Runs without the column (e.g. pre-training runs, which log losses only) are not curves.
      const auto& rows = run.rows();
      const bool has =
          !rows.empty() && std::any_of(rows.front().values.begin(), rows.front().values.end(),
                                       [&](const auto& kv) { return kv.first == o->column; });
      if (!has) {
        ++without;
        continue;
      }
      bool nan = false;
      for (const auto& row : rows) {
        const double v = synthrl::RunDir::value(row, o->column);
        nan = nan || std::isnan(v);
        curves[r.dataset][r.variant_label()][row.update].push_back(v);
      }
      if (nan && with_nan++ == 0) first_nan = r.dir.string();
    }
    if (without || with_nan)  // never silently (a warning, also with --quiet): what it lacks
      std::cerr << "synthrl plot: " << without << " run(s) without rows or column \"" << o->column
                << "\" left out; " << with_nan << " run(s) with NaN values"
                << (with_nan ? " (first: " + first_nan + ")" : std::string()) << "\n";
    if (curves.empty())
      synthrl::fail<synthrl::DataError>(
          "synthrl plot",
          "no progress.csv with column \"" + o->column + "\" under the given directories");
    const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
    const fs::path data_dir = dir / (out.stem().string() + "_data");
    // A failed plot leaves nothing behind: no image, and no data folder it created.
    const bool new_data_dir = !fs::exists(data_dir);
    try {
      fs::create_directories(data_dir);
      ctx.emit(draw_plot(*o, curves, out, data_dir));
    } catch (...) {
      std::error_code ec;
      if (new_data_dir) fs::remove_all(data_dir, ec);
      throw;
    }
  });
}

void setup(CLI::App& parent, synthrl::app::Context& ctx) {
  setup_report(parent, ctx);
  setup_plot(parent, ctx);
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(report, setup)
