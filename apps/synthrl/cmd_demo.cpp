// `synthrl demo [--out DIR]`: the main job. A small end-to-end study of the paper's question on a
// built-in task (Pendulum, D4RL-like data collected here): does synthetic pre-training help?
//   1. collect a "medium" Pendulum dataset (scripted policy with noise);
//   2. CQL vs CQL+MDP (critics pre-trained on synthetic MDP transitions) over 3 seeds;
//   3. DT vs DT+MC (GPT pre-trained on Markov-chain tokens) over 3 seeds;
//   4. the paper's tables (final = mean of the last four evaluations, best), learning curves,
//      and DIR/index.md linking everything.
// Every step is an ordinary sub-command (`collect`, `sweep`, `report`, `plot`), so the demo is
// also a worked example of the program; the sweep files it writes can be edited and re-run.
#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>

#include "command.hpp"
#include "process.hpp"
#include "runs.hpp"
#include "synthrl/eval/report.hpp"
#include "synthrl/io/run_dir.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct DemoOpts {
  std::string out = "synthrl-demo";
  int seeds = 3, jobs = 2;
  std::int64_t transitions = 20000;
  std::int64_t cql_updates = 3000, cql_pretrain = 1000, dt_updates = 1500, dt_pretrain = 300;
  std::int64_t evals = 6;
};

json cql_sweep(const DemoOpts& o, const fs::path& data) {
  const json train = {{"updates", o.cql_updates}, {"eval-every", o.cql_updates / o.evals},
                      {"eval-episodes", 5}, {"hidden", "64,64"}};
  return {{"name", "demo-cql"},
          {"out", "runs/cql"},
          {"algorithm", "cql"},
          {"datasets", json::array({{{"name", "pendulum-medium"}, {"file", data.string()}, {"env", "pendulum"}}})},
          {"variants", json::array({{{"name", "CQL"}},
                                    {{"name", "CQL+MDP"},
                                     {"generate", {{"scheme", "mdp"}, {"states", 100}, {"actions", 100},
                                                   {"temperature", 1}, {"trajectories", 100}, {"length", 100}}},
                                     {"pretrain", {{"updates", o.cql_pretrain}, {"hidden", "64,64"}}}}})},
          {"seeds", json::array()},
          {"train", train}};
}

json dt_sweep(const DemoOpts& o, const fs::path& data) {
  const json train = {{"updates", o.dt_updates}, {"eval-every", o.dt_updates / o.evals},
                      {"eval-episodes", 5}, {"embed", 64}, {"layers", 2}, {"heads", 1}, {"batch", 16}};
  return {{"name", "demo-dt"},
          {"out", "runs/dt"},
          {"algorithm", "dt"},
          {"datasets", json::array({{{"name", "pendulum-medium"}, {"file", data.string()}, {"env", "pendulum"}}})},
          {"variants", json::array({{{"name", "DT"}},
                                    {{"name", "DT+MC"},
                                     {"generate", {{"scheme", "mc"}, {"states", 100}, {"order", 1}, {"temperature", 1},
                                                   {"length", 256}, {"sequences", 512}}},
                                     {"pretrain", {{"updates", o.dt_pretrain}, {"batch", 16}, {"layers", 2},
                                                   {"embed", 64}, {"heads", 1}}}}})},
          {"seeds", json::array()},
          {"train", train}};
}

std::string table_for(const fs::path& runs, const std::string& metric, const std::string& format) {
  std::vector<synthrl::RunRecord> recs;
  for (const auto& r : synthrl::app::find_runs({runs.string()}, "summary.json"))
    if (r.summary[metric].is_number()) recs.push_back({r.dataset, r.variant, r.seed, r.summary[metric].get<double>()});
  if (recs.empty()) synthrl::fail<synthrl::DataError>("synthrl demo", "no finished runs under " + runs.string());
  return synthrl::ResultTable(recs).render(format, metric == "final" ? "Average Last Four" : "Best Score");
}

void setup(CLI::App& parent, synthrl::app::Context& ctx) {
  auto o = std::make_shared<DemoOpts>();
  auto* cmd = parent.add_subcommand("demo", "Small end-to-end study: no pre-training vs synthetic pre-training, CQL and DT");
  cmd->add_option("--out", o->out, "Output directory")->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Seeds per variant")->capture_default_str()->check(CLI::Range(1, 20));
  cmd->add_option("--jobs", o->jobs, "Runs at once")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--transitions", o->transitions, "Size of the collected dataset")->capture_default_str()->check(CLI::Range(std::int64_t{1000}, std::int64_t{10000000}));
  cmd->add_option("--cql-updates", o->cql_updates, "CQL fine-tuning updates")->capture_default_str()->check(CLI::Range(std::int64_t{6}, std::int64_t{100000000}));
  cmd->add_option("--cql-pretrain", o->cql_pretrain, "CQL pre-training updates")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--dt-updates", o->dt_updates, "DT fine-tuning updates")->capture_default_str()->check(CLI::Range(std::int64_t{6}, std::int64_t{100000000}));
  cmd->add_option("--dt-pretrain", o->dt_pretrain, "GPT pre-training updates")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->callback([o, &ctx] {
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path dir = fs::absolute(o->out);
    fs::create_directories(dir / "data");
    const fs::path log = dir / "log.txt";
    auto say = [&](const std::string& s) {
      if (!ctx.quiet) std::cerr << "[demo] " << s << std::endl;
    };
    say("results go to " + dir.string() + " (log: " + log.string() + ")");

    const fs::path data = dir / "data" / "pendulum-medium.h5";
    if (!fs::exists(data)) {
      say("1/4 collecting a D4RL-like Pendulum 'medium' dataset (" + std::to_string(o->transitions) + " transitions)");
      synthrl::app::run_step({"--quiet", "collect", "--env", "pendulum", "--kind", "medium", "--transitions",
                              std::to_string(o->transitions), "--seed", "0", "--out", data.string()},
                             log);
    }
    json seeds = json::array();
    for (int s = 0; s < o->seeds; ++s) seeds.push_back(s);
    const fs::path data_in_sweep = data.lexically_relative(dir);  // sweep paths: relative to the file
    json cql = cql_sweep(*o, data_in_sweep), dt = dt_sweep(*o, data_in_sweep);
    cql["seeds"] = seeds;
    dt["seeds"] = seeds;
    const fs::path cql_file = dir / "cql.sweep.json", dt_file = dir / "dt.sweep.json";
    synthrl::write_file_atomic(cql_file.string(), cql.dump(2) + "\n");
    synthrl::write_file_atomic(dt_file.string(), dt.dump(2) + "\n");
    auto sweep = [&](const fs::path& f) {
      std::vector<std::string> args;
      if (ctx.quiet) args.push_back("--quiet");
      args.insert(args.end(), {"sweep", f.string(), "--jobs", std::to_string(o->jobs)});
      synthrl::app::run_step(args, log, /*keep_stderr=*/true);
    };
    say("2/4 CQL vs CQL+MDP, " + std::to_string(o->seeds) + " seeds (" + cql_file.filename().string() + ")");
    sweep(cql_file);
    say("3/4 DT vs DT+MC, " + std::to_string(o->seeds) + " seeds (" + dt_file.filename().string() + ")");
    sweep(dt_file);

    say("4/4 tables and learning curves");
    std::ostringstream report;
    report << "# synthrl demo: does synthetic pre-training help?\n\n"
           << "Task: Pendulum, D4RL-like 'medium' dataset collected here (" << o->transitions
           << " transitions; self-collected, not a D4RL file). Scores are normalised 100·(R − R_random)/(R_expert − R_random).\n"
           << "Seeds: " << o->seeds << ". Short schedules: CQL " << o->cql_updates << " updates (pre-training "
           << o->cql_pretrain << "), DT " << o->dt_updates << " updates (pre-training " << o->dt_pretrain << ").\n\n";
    json tables = json::object();
    for (const auto& [name, sub] : {std::pair<std::string, std::string>{"CQL", "cql"}, {"DT", "dt"}}) {
      const fs::path runs = dir / "runs" / sub;
      for (const std::string metric : {"final", "best"}) {
        const std::string t = table_for(runs, metric, "markdown");
        report << "## " << name << ": " << (metric == "final" ? "final (mean of the last four evaluations)" : "best evaluation")
               << "\n\n" << t << "\n";
        tables[sub][metric] = t;
      }
      synthrl::app::run_step({"--quiet", "plot", runs.string(), "--out", (dir / (sub + "_curves.png")).string(),
                              "--title", name + " on Pendulum (mean ± std over seeds)"},
                             log);
      report << "![" << name << " learning curves](" << sub << "_curves.png)\n\n";
    }
    synthrl::write_file_atomic((dir / "report.md").string(), report.str());
    std::ostringstream index;
    index << "# synthrl demo\n\n"
          << "- [report.md](report.md): tables (final and best normalised score, mean ± std over seeds)\n"
          << "- [cql_curves.png](cql_curves.png), [dt_curves.png](dt_curves.png): learning curves\n"
          << "- [data/pendulum-medium.h5](data/pendulum-medium.h5): the offline dataset (D4RL layout)\n"
          << "- [cql.sweep.json](cql.sweep.json), [dt.sweep.json](dt.sweep.json): the experiment grids "
             "(re-run with `synthrl sweep FILE`, or `synthrl sweep FILE --slurm job.sbatch` on a cluster)\n"
          << "- `runs/<algo>/<dataset>/<variant>/seed<k>/`: one run directory per cell (config.json, progress.csv, "
             "checkpoint.h5, summary.json, log.txt); `runs/<algo>/_pretrain/<hash>/`: shared pre-training runs\n"
          << "- [log.txt](log.txt): every command the demo ran\n";
    synthrl::write_file_atomic((dir / "index.md").string(), index.str());
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!ctx.quiet) std::cerr << "\n" << report.str() << "[demo] done in " << static_cast<int>(secs) << " s; open "
                              << (dir / "index.md").string() << "\n";
    ctx.emit({{"out", dir.string()}, {"index", (dir / "index.md").string()}, {"report", (dir / "report.md").string()},
              {"seconds", secs}, {"tables", tables}});
  });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(demo, setup)
