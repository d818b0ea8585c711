// `synthrl sweep SWEEP.json [--jobs N] [--slurm OUT.sbatch] [--cell I] [--dry-run] [--out DIR]`
// Runs a grid of experiments (see sweep.hpp for the file format) on a local pool of processes,
// or writes a Slurm job-array script with one array task per cell. Finished cells (summary.json)
// are skipped; interrupted ones resume from their checkpoint.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <regex>
#include <thread>

#include "command.hpp"
#include "process.hpp"
#include "sweep.hpp"
#include "synthrl/io/paths.hpp"
#include "synthrl/io/progress.hpp"
#include "synthrl/io/run_dir.hpp"

namespace {
namespace fs = std::filesystem;
using namespace synthrl::app;

/// Exclusive advisory lock held for the lifetime of the object (shared pre-training).
class FileLock {
 public:
  explicit FileLock(const fs::path& p) : fd_(::open(p.c_str(), O_CREAT | O_RDWR, 0644)) {
    if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0)
      synthrl::fail<synthrl::IoError>("synthrl sweep", "cannot lock " + p.string());
  }
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

/// Runs one cell to completion in this process (its steps as child processes). Returns false
/// when it was already finished.
bool run_cell(const SweepCell& c, int threads) {
  if (fs::exists(c.dir / "summary.json")) return false;
  fs::create_directories(c.dir);
  const fs::path log = c.dir / "log.txt";
  synthrl::JsonObject cell;
  cell.set("dataset", c.dataset)
      .set("variant", c.variant)
      .set("seed", c.seed)
      .set("index", static_cast<std::int64_t>(c.index))
      .raw("data_fraction", synthrl::format_fraction(c.data_fraction));
  if (c.has_pretrain) cell.set("pretrain", c.pretrain.dir.string());
  synthrl::write_file_atomic((c.dir / "cell.json").string(), cell.dump(2) + "\n");
  if (c.has_pretrain) {
    fs::create_directories(c.pretrain.dir);
    FileLock lock(c.pretrain.dir.string() + ".lock");
    if (!fs::exists(c.pretrain.done_marker())) {
      const fs::path plog = c.pretrain.dir / "log.txt";
      const auto& gen = c.pretrain.steps[0];
      if (!fs::exists(c.pretrain.dir / "data.h5")) run_step(gen.args, plog);
      auto pre = c.pretrain.steps[1].args;
      if (fs::exists(c.pretrain.checkpoint())) pre.push_back("--resume");
      run_step(pre, plog);
      std::ofstream(c.pretrain.done_marker()) << "ok\n";
    }
  }
  auto args = c.train.args;
  args.insert(args.end(), {"--threads", std::to_string(threads)});
  if (fs::exists(c.dir / "checkpoint.h5")) args.push_back("--resume");
  run_step(args, log);
  return true;
}

/// `s` as one word of a POSIX shell command: single-quoted, each ' written as '\''.
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// True when every character of `s` is a letter, a digit or one of `extra`, and s is non-empty.
bool only(const std::string& s, const std::string& extra) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [&](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || extra.find(c) != std::string::npos;
  });
}

/// The "slurm" object of a sweep file, checked field by field: what goes into an #SBATCH line
/// is never more than a word of a safe alphabet (an #SBATCH line is read by sbatch, and a
/// newline would start a shell command).
struct SlurmFields {
  std::string mem = "8G", time = "72:00:00", partition, account, max_parallel;
  int cpus = 0;
};

SlurmFields slurm_fields(const nlohmann::json& s, int threads) {
  const char* where = "synthrl sweep";
  if (!s.is_object())
    synthrl::fail<synthrl::InvalidArgument>(where, "slurm", s.dump(), "a JSON object");
  SlurmFields f;
  f.cpus = threads > 0 ? threads : 1;
  auto text = [&](const char* key, const std::string& extra, const char* expected,
                  std::string& out) {
    if (!s.contains(key)) return;
    const auto& v = s[key];
    if (!v.is_string() || !only(v.get<std::string>(), extra) || v.get<std::string>().size() > 64)
      synthrl::fail<synthrl::InvalidArgument>(where, std::string("slurm.") + key, v.dump(),
                                              expected);
    out = v.get<std::string>();
  };
  auto count = [&](const char* key, std::int64_t hi) -> std::int64_t {
    const auto& v = s[key];
    if (!v.is_number_integer() || v.get<std::int64_t>() < 1 || v.get<std::int64_t>() > hi)
      synthrl::fail<synthrl::InvalidArgument>(where, std::string("slurm.") + key, v.dump(),
                                              "an integer in [1, " + std::to_string(hi) + "]");
    return v.get<std::int64_t>();
  };
  for (const auto& [k, v] : s.items())
    if (k != "mem" && k != "time" && k != "partition" && k != "account" && k != "cpus" &&
        k != "max_parallel")
      synthrl::fail<synthrl::InvalidArgument>(
          where, "slurm key", "'" + k + "'", "mem, time, partition, account, cpus or max_parallel");
  text("mem", "", "a size like 8G or 500M", f.mem);
  if (!std::regex_match(f.mem, std::regex("[0-9]+[KMGT]?")))
    synthrl::fail<synthrl::InvalidArgument>(where, "slurm.mem", "'" + f.mem + "'",
                                            "a size like 8G or 500M");
  text("time", ":-", "a time like 72:00:00 or 2-00:00:00", f.time);
  if (!std::regex_match(f.time, std::regex("([0-9]+-)?[0-9]+(:[0-9]+){0,2}")))
    synthrl::fail<synthrl::InvalidArgument>(where, "slurm.time", "'" + f.time + "'",
                                            "a time like 72:00:00 or 2-00:00:00");
  text("partition", "_.-,", "partition names (letters, digits, '_', '.', '-', ',')", f.partition);
  text("account", "_.-", "an account name (letters, digits, '_', '.', '-')", f.account);
  if (s.contains("cpus")) f.cpus = static_cast<int>(count("cpus", 4096));
  if (s.contains("max_parallel")) f.max_parallel = std::to_string(count("max_parallel", 1000000));
  return f;
}

std::string slurm_script(const SweepPlan& p, const fs::path& sweep_file, int threads) {
  const SlurmFields s = slurm_fields(p.slurm, threads);
  std::string t = "#!/bin/bash\n";
  t += "# Slurm job array for the synthrl sweep '" + safe_label(p.name) +
       "': one array task per cell (" + std::to_string(p.cells.size()) +
       " cells).\n# Submit with: sbatch " + "<this file>\n";
  t += "#SBATCH --job-name=" + safe_label(p.name) + "\n";
  std::string array = "0-" + std::to_string(p.cells.size() - 1);
  if (!s.max_parallel.empty()) array += "%" + s.max_parallel;
  t += "#SBATCH --array=" + array + "\n";
  t += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=" + std::to_string(s.cpus) + "\n";
  t += "#SBATCH --mem=" + s.mem + "\n";
  t += "#SBATCH --time=" + s.time + "\n";
  if (!s.partition.empty()) t += "#SBATCH --partition=" + s.partition + "\n";
  if (!s.account.empty()) t += "#SBATCH --account=" + s.account + "\n";
  // The task logs: an #SBATCH line for a path of plain characters; any other path (spaces,
  // quotes, '$') is opened by the script itself, shell-quoted.
  const fs::path logs = (p.base / p.out / "slurm").lexically_normal();
  const bool plain = only(logs.string(), "/_.+,-");
  t += "#SBATCH --output=" + (plain ? (logs / "%A_%a.log").string() : std::string("/dev/null")) +
       "\n";
  t += "set -euo pipefail\n";
  if (!plain)
    t += "exec >>" + shell_quote((logs / "").string()) +
         "\"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}.log\" 2>&1\n";
  t += "cd -- " + shell_quote(p.base.string()) + "\n";
  t += "exec " + shell_quote(self_exe()) + " --quiet sweep " + shell_quote(sweep_file.string()) +
       (p.out.is_absolute() ? " --out " + shell_quote(p.out.string()) : std::string()) +
       " --cell \"$SLURM_ARRAY_TASK_ID\" --threads \"${SLURM_CPUS_PER_TASK:-1}\"\n";
  return t;
}

void setup(CLI::App& parent, Context& ctx) {
  struct Opts {
    std::string file, slurm, out;
    int jobs = 1, threads = 0;
    long cell = -1;
    bool dry = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = parent.add_subcommand("sweep",
                                    "Grid of runs (datasets x variants x data fractions x seeds) "
                                    "on a local pool of processes or a Slurm job array");
  cmd->add_option("sweep", o->file, "SWEEP.json")->required()->check(CLI::ExistingFile);
  cmd->add_option("--jobs", o->jobs, "Runs at once on this machine")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", o->threads, "Threads per run (default: cores / jobs)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--slurm", o->slurm, "Write a Slurm job-array script here instead of running");
  cmd->add_option("--cell", o->cell, "Run only this cell (used by the Slurm array)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", o->out, "Override the sweep's output directory");
  cmd->add_flag("--dry-run", o->dry, "Print the plan (cells and commands) as JSON");
  cmd->callback([o, &ctx] {
    const auto t0 = std::chrono::steady_clock::now();
    const SweepPlan plan = plan_sweep(o->file, o->out);
    const fs::path sweep_file = fs::absolute(o->file);
    const std::string slurm_out =
        o->slurm.empty() ? std::string() : fs::absolute(o->slurm).string();
    fs::current_path(plan.base);  // the plan's relative paths are relative to the sweep file
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const int threads = o->threads > 0 ? o->threads : std::max(1, cores / o->jobs);
    if (o->dry) {
      nlohmann::json cells = nlohmann::json::array();
      for (const auto& c : plan.cells) {
        nlohmann::json jc = {{"index", c.index},
                             {"dataset", c.dataset},
                             {"variant", c.variant},
                             {"seed", c.seed},
                             {"data_fraction", c.data_fraction},
                             {"dir", c.dir.string()},
                             {"train", c.train.args}};
        if (c.has_pretrain)
          jc["pretrain"] = {{"hash", c.pretrain.hash},
                            {"dir", c.pretrain.dir.string()},
                            {"generate", c.pretrain.steps[0].args},
                            {"pretrain", c.pretrain.steps[1].args}};
        cells.push_back(jc);
      }
      ctx.emit({{"cells", cells}, {"threads_per_run", threads}});
      return;
    }
    if (!o->slurm.empty()) {
      // The script must not replace what the sweep reads: its file and the datasets.
      std::vector<synthrl::NamedPath> inputs = {{"SWEEP.json", sweep_file}};
      for (const auto& c : plan.cells)
        for (std::size_t k = 0; k + 1 < c.train.args.size(); ++k)
          if (c.train.args[k] == "--dataset")
            inputs.push_back({"dataset file", c.train.args[k + 1]});
      synthrl::check_outputs_not_inputs("synthrl sweep", {{"--slurm", slurm_out}}, inputs);
      const std::string script = slurm_script(plan, sweep_file, o->threads);  // fields checked
      fs::create_directories(plan.out / "slurm");  // Slurm does not create --output directories
      synthrl::write_file_atomic(slurm_out, script);
      fs::permissions(slurm_out, fs::perms::owner_exec | fs::perms::group_exec,
                      fs::perm_options::add);
      ctx.emit(
          {{"slurm", slurm_out}, {"array_tasks", plan.cells.size()}, {"out", plan.out.string()}});
      return;
    }
    if (o->cell >= 0) {
      if (static_cast<std::size_t>(o->cell) >= plan.cells.size())
        synthrl::fail<synthrl::InvalidArgument>("synthrl sweep", "--cell", o->cell,
                                                "< " + std::to_string(plan.cells.size()));
      const bool ran = run_cell(plan.cells[static_cast<std::size_t>(o->cell)], threads);
      ctx.emit({{"cell", o->cell}, {"status", ran ? "done" : "skipped"}});
      return;
    }
    // Local pool: each cell is a child `synthrl sweep FILE --cell i`, at most --jobs at once.
    fs::create_directories(plan.out);
    synthrl::ProgressBar bar("sweep", static_cast<std::int64_t>(plan.cells.size()), !ctx.quiet);
    std::map<pid_t, std::size_t> running;
    std::vector<std::size_t> failed;
    std::size_t next = 0, finished = 0, skipped = 0;
    auto reap = [&] {
      int status = 0;
      const pid_t pid = ::wait(&status);
      if (pid < 0) return;
      const std::size_t i = running.at(pid);
      running.erase(pid);
      if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) failed.push_back(i);
      bar.update(static_cast<std::int64_t>(++finished), std::to_string(failed.size()) + " failed");
    };
    while (next < plan.cells.size() || !running.empty()) {
      if (next < plan.cells.size() && static_cast<int>(running.size()) < o->jobs) {
        const auto& c = plan.cells[next];
        if (fs::exists(c.dir / "summary.json")) {
          ++skipped;
          bar.update(static_cast<std::int64_t>(++finished), "skipped finished cell");
        } else {
          fs::create_directories(c.dir);
          std::vector<std::string> args = {"--quiet",
                                           "sweep",
                                           sweep_file.string(),
                                           "--cell",
                                           std::to_string(c.index),
                                           "--threads",
                                           std::to_string(threads)};
          if (!o->out.empty()) args.insert(args.end(), {"--out", plan.out.string()});  // absolute
          running[spawn(args, c.dir / "log.txt")] = c.index;
        }
        ++next;
        continue;
      }
      reap();
    }
    bar.finish();
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ctx.emit({{"cells", plan.cells.size()},
              {"skipped", skipped},
              {"failed", failed},
              {"seconds", secs},
              {"out", plan.out.string()}});
    if (!failed.empty())
      synthrl::fail<synthrl::IoError>(
          "synthrl sweep",
          std::to_string(failed.size()) + " cell(s) failed; see log.txt in their run directories");
  });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(sweep, setup)
