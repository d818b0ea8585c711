// `synthrl demo [--quick] [--out DIR]`: the main job. A small end-to-end study of the paper's
// question, on data collected here: does synthetic pre-training help?
//   default  MuJoCo Hopper: a D4RL-like medium-expert dataset (ARS behaviour policies), CQL vs
//            CQL+MDP (critics pre-trained on the paper's synthetic MDP), 3 seeds;
//   --quick  Pendulum: a "medium" dataset (scripted policy with noise), CQL vs CQL+MDP and DT vs
//            DT+MC (GPT pre-trained on Markov-chain tokens), 3 seeds, tiny networks.
// Then the paper's tables (final = mean of the last four evaluations, best), the IQM and the
// probability of improvement with 95% bootstrap CIs, a plain verdict (significant only when the
// CI of P(pre-trained > baseline) excludes 1/2), learning curves, and DIR/index.md.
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
#include "synthrl/eval/stats_table.hpp"
#include "synthrl/io/run_dir.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct DemoOpts {
  std::string out = "synthrl-demo";
  bool quick = false;
  int seeds = 3, jobs = 2;
  std::int64_t transitions = 0;                    ///< 0: per mode (MuJoCo 200,000; --quick 20,000)
  std::int64_t cql_updates = 0, cql_pretrain = 0;  ///< 0: per mode
  std::int64_t dt_updates = 1500, dt_pretrain = 300;  ///< --quick only
  std::int64_t evals = 4;
};

/// What one run of the demo studies: a task, its data and the comparisons.
struct DemoTask {
  std::string env, kind, dataset, title;
  std::int64_t transitions = 0, cql_updates = 0, cql_pretrain = 0;
  json cql_net, collect_flags;  // extra train/pretrain flags (small networks for --quick)
  bool with_dt = false;
};

DemoTask task_of(const DemoOpts& o) {
  DemoTask t;
  if (o.quick) {
    t = {"pendulum", "medium", "pendulum-medium",     "Pendulum",     20000,
         3000,       1000,     {{"hidden", "64,64"}}, json::object(), true};
  } else {
    // ARS with an iteration budget (no wall-clock budget): the data depend only on the seed.
    t = {"hopper", "medium-expert", "hopper-medium-expert",
         "Hopper", 200000,          6000,
         20000,    json::object(),  {{"max-seconds", 0}, {"max-iterations", 300}},
         false};
  }
  if (o.transitions) t.transitions = o.transitions;
  if (o.cql_updates) t.cql_updates = o.cql_updates;
  if (o.cql_pretrain) t.cql_pretrain = o.cql_pretrain;
  return t;
}

json cql_sweep(const DemoOpts& o, const DemoTask& t, const fs::path& data) {
  json train = {{"updates", t.cql_updates},
                {"eval-every", std::max<std::int64_t>(1, t.cql_updates / o.evals)},
                {"eval-episodes", 5}};
  json pretrain = {{"updates", t.cql_pretrain}};
  train.update(t.cql_net);
  pretrain.update(t.cql_net);
  // The paper's synthetic MDP (S = A = 100, tau = 1; 1000 x 1000 transitions from a fixed start).
  return {
      {"name", "demo-cql"},
      {"out", "runs/cql"},
      {"algorithm", "cql"},
      {"datasets", json::array({{{"name", t.dataset}, {"file", data.string()}, {"env", t.env}}})},
      {"variants", json::array({{{"name", "CQL"}},
                                {{"name", "CQL+MDP"},
                                 {"generate",
                                  {{"scheme", "mdp"},
                                   {"states", 100},
                                   {"actions", 100},
                                   {"temperature", 1},
                                   {"trajectories", 1000},
                                   {"length", 1000},
                                   {"start", "fixed"}}},
                                 {"pretrain", pretrain}}})},
      {"pretrain_seed", 42},
      {"seeds", json::array()},
      {"train", train}};
}

json dt_sweep(const DemoOpts& o, const DemoTask& t, const fs::path& data) {
  const json train = {{"updates", o.dt_updates},
                      {"eval-every", std::max<std::int64_t>(1, o.dt_updates / o.evals)},
                      {"eval-episodes", 5},
                      {"embed", 64},
                      {"layers", 2},
                      {"heads", 1},
                      {"batch", 16}};
  return {
      {"name", "demo-dt"},
      {"out", "runs/dt"},
      {"algorithm", "dt"},
      {"datasets", json::array({{{"name", t.dataset}, {"file", data.string()}, {"env", t.env}}})},
      {"variants", json::array({{{"name", "DT"}},
                                {{"name", "DT+MC"},
                                 {"generate",
                                  {{"scheme", "mc"},
                                   {"states", 100},
                                   {"order", 1},
                                   {"temperature", 1},
                                   {"length", 256},
                                   {"sequences", 512}}},
                                 {"pretrain",
                                  {{"updates", o.dt_pretrain},
                                   {"batch", 16},
                                   {"layers", 2},
                                   {"embed", 64},
                                   {"heads", 1}}}}})},
      {"pretrain_seed", 0},
      {"seeds", json::array()},
      {"train", train}};
}

std::vector<synthrl::RunRecord> records_of(const fs::path& runs, const std::string& metric) {
  std::vector<synthrl::RunRecord> recs;
  for (const auto& r : synthrl::app::find_runs({runs.string()}, "summary.json"))
    if (r.summary[metric].is_number())
      recs.push_back({r.dataset, r.variant, r.seed, r.summary[metric].get<double>()});
  if (recs.empty())
    synthrl::fail<synthrl::DataError>("synthrl demo", "no finished runs under " + runs.string());
  return recs;
}

std::string fixed(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

/// The plain sentence under a comparison: P(variant > baseline) with its CI, and whether the CI
/// excludes 1/2 (the only case called significant).
std::string verdict(const synthrl::StatsTable& st, const std::string& variant, int seeds) {
  const auto& p = st.all_datasets(variant).improvement;
  if (!p) return "No estimate of P(" + variant + " > " + st.baseline() + ") (missing runs).\n";
  const std::string pi = "P(" + variant + " > " + st.baseline() + ") = " + fixed(p->point, 2) +
                         " [" + fixed(p->lower, 2) + ", " + fixed(p->upper, 2) + "]";
  if (p->lower > 0.5)
    return "**Significant at this scale:** " + pi + ": the 95% CI lies above 1/2, so " + variant +
           " beats " + st.baseline() + " in more than half of the run pairs.\n";
  if (p->upper < 0.5)
    return "**Significant at this scale, the other way:** " + pi +
           ": the 95% CI lies below 1/2, so " + st.baseline() + " beats " + variant + ".\n";
  return "**Not significant at this scale:** " + pi + ": the 95% CI includes 1/2, so " +
         std::to_string(seeds) +
         " seeds and this budget cannot tell the two apart (the paper used 20 seeds "
         "and 10x to 100x the updates; results/cpu-study/ has a larger study).\n";
}

void setup(CLI::App& parent, synthrl::app::Context& ctx) {
  auto o = std::make_shared<DemoOpts>();
  auto* cmd =
      parent.add_subcommand("demo",
                            "Small end-to-end study: no pre-training vs synthetic pre-training "
                            "(MuJoCo Hopper, CQL; --quick: Pendulum, CQL and DT)");
  cmd->add_option("--out", o->out, "Output directory")->capture_default_str();
  cmd->add_flag("--quick", o->quick,
                "Pendulum instead of MuJoCo Hopper (about 2 minutes; also DT vs DT+MC)");
  cmd->add_option("--seeds", o->seeds, "Seeds per variant")
      ->capture_default_str()
      ->check(CLI::Range(1, 20));
  cmd->add_option("--jobs", o->jobs, "Runs at once")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--transitions", o->transitions,
                  "Size of the collected dataset (default: 200000; --quick 20000)")
      ->check(CLI::Range(std::int64_t{1000}, std::int64_t{10000000}));
  cmd->add_option("--cql-updates", o->cql_updates,
                  "CQL fine-tuning updates (default: 6000; --quick 3000)")
      ->check(CLI::Range(std::int64_t{4}, std::int64_t{100000000}));
  cmd->add_option("--cql-pretrain", o->cql_pretrain,
                  "CQL pre-training updates (default: 20000; --quick 1000)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--dt-updates", o->dt_updates, "--quick: DT fine-tuning updates")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{4}, std::int64_t{100000000}));
  cmd->add_option("--dt-pretrain", o->dt_pretrain, "--quick: GPT pre-training updates")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([o, &ctx] {
    const auto t0 = std::chrono::steady_clock::now();
    const DemoTask task = task_of(*o);
    const fs::path dir = fs::absolute(o->out);
    fs::create_directories(dir / "data");
    const fs::path log = dir / "log.txt";
    auto say = [&](const std::string& s) {
      if (!ctx.quiet) std::cerr << "[demo] " << s << std::endl;
    };
    say("results go to " + dir.string() + " (log: " + log.string() + ")");
    const int steps = task.with_dt ? 4 : 3;

    const fs::path data = dir / "data" / (task.dataset + ".h5");
    if (!fs::exists(data)) {
      say("1/" + std::to_string(steps) + " collecting a D4RL-like " + task.title + " '" +
          task.kind + "' dataset (" + std::to_string(task.transitions) + " transitions)");
      std::vector<std::string> args = {
          "--quiet", "collect", "--env",         task.env,
          "--kind",  task.kind, "--transitions", std::to_string(task.transitions),
          "--seed",  "0",       "--out",         data.string()};
      for (const auto& [k, v] : task.collect_flags.items())
        args.insert(args.end(), {"--" + k, v.dump()});
      synthrl::app::run_step(args, log);
    }
    json seeds = json::array();
    for (int s = 0; s < o->seeds; ++s) seeds.push_back(s);
    const fs::path data_in_sweep =
        data.lexically_relative(dir);  // sweep paths: relative to the file
    std::vector<std::pair<std::string, json>> studies = {
        {"cql", cql_sweep(*o, task, data_in_sweep)}};
    if (task.with_dt) studies.emplace_back("dt", dt_sweep(*o, task, data_in_sweep));
    int step = 2;
    for (auto& [sub, sweep] : studies) {
      sweep["seeds"] = seeds;
      const fs::path file = dir / (sub + ".sweep.json");
      synthrl::write_file_atomic(file.string(), sweep.dump(2) + "\n");
      say(std::to_string(step++) + "/" + std::to_string(steps) + " " +
          (sub == "cql" ? "CQL vs CQL+MDP, " : "DT vs DT+MC, ") + std::to_string(o->seeds) +
          " seeds (" + file.filename().string() + ")");
      std::vector<std::string> args;
      if (ctx.quiet) args.push_back("--quiet");
      args.insert(args.end(), {"sweep", file.string(), "--jobs", std::to_string(o->jobs)});
      synthrl::app::run_step(args, log, /*keep_stderr=*/true);
    }

    say(std::to_string(steps) + "/" + std::to_string(steps) + " tables and learning curves");
    std::ostringstream report;
    report << "# synthrl demo: does synthetic pre-training help?\n\n"
           << "Task: " << task.title << ", a D4RL-like '" << task.kind
           << "' dataset collected here (" << task.transitions
           << " transitions; self-collected, not a D4RL file). Scores are normalised "
           << "100·(R − R_random)/(R_expert − R_random).\n"
           << "Seeds: " << o->seeds << ". Short schedules: CQL " << task.cql_updates
           << " updates (pre-training " << task.cql_pretrain << ")";
    if (task.with_dt)
      report << ", DT " << o->dt_updates << " updates (pre-training " << o->dt_pretrain << ")";
    report << ".\n\n";
    json tables = json::object();
    for (const auto& [sub, sweep] : studies) {
      const std::string name = sub == "cql" ? "CQL" : "DT";
      const std::string variant = sub == "cql" ? "CQL+MDP" : "DT+MC";
      const fs::path runs = dir / "runs" / sub;
      for (const std::string metric : {"final", "best"}) {
        const std::string label = metric == "final" ? "Average Last Four" : "Best Score";
        const auto recs = records_of(runs, metric);
        const std::string t = synthrl::ResultTable(recs).render("markdown", label);
        const synthrl::StatsTable st(recs, name, synthrl::BootstrapOptions{});
        report << "## " << name << ": "
               << (metric == "final" ? "final (mean of the last four evaluations)"
                                     : "best evaluation")
               << "\n\n"
               << t << "\n"
               << st.render("markdown", label) << "\n"
               << verdict(st, variant, o->seeds) << "\n";
        tables[sub][metric] = t;
        tables[sub][metric + "_stats"] = st.render("markdown", label);
      }
      synthrl::app::run_step(
          {"--quiet", "plot", runs.string(), "--out", (dir / (sub + "_curves.png")).string(),
           "--title", name + " on " + task.title + " (mean ± std over seeds)"},
          log);
      report << "![" << name << " learning curves](" << sub << "_curves.png)\n\n";
    }
    synthrl::write_file_atomic((dir / "report.md").string(), report.str());
    std::ostringstream index;
    index << "# synthrl demo\n\n"
          << "- [report.md](report.md): tables (final and best normalised score, mean ± std over "
             "seeds; IQM and "
             "probability of improvement with 95% CIs)\n";
    for (const auto& [sub, sweep] : studies)
      index << "- [" << sub << "_curves.png](" << sub << "_curves.png): learning curves; [" << sub
            << ".sweep.json](" << sub
            << ".sweep.json): the grid (re-run with `synthrl sweep FILE`, or `synthrl sweep FILE "
               "--slurm "
               "job.sbatch` on a cluster)\n";
    index << "- [data/" << data.filename().string() << "](data/" << data.filename().string()
          << "): the offline dataset (D4RL layout)\n"
          << "- `runs/<algo>/<dataset>/<variant>/seed<k>/`: one run directory per cell "
             "(config.json, progress.csv, "
             "checkpoint.h5, summary.json, log.txt); `runs/<algo>/_pretrain/<hash>/`: shared "
             "pre-training runs\n"
          << "- [log.txt](log.txt): every command the demo ran\n";
    synthrl::write_file_atomic((dir / "index.md").string(), index.str());
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!ctx.quiet)
      std::cerr << "\n"
                << report.str() << "[demo] done in " << static_cast<int>(secs) << " s; open "
                << (dir / "index.md").string() << "\n";
    ctx.emit({{"out", dir.string()},
              {"index", (dir / "index.md").string()},
              {"report", (dir / "report.md").string()},
              {"seconds", secs},
              {"tables", tables}});
  });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(demo, setup)
