#pragma once
/// @file run/loop.hpp
/// The loop every run shares (docs/cli.md, "Run directories"): resume, timing, checkpoints,
/// progress rows and the progress bar, written once for `train cql`, `train dt`, `pretrain gpt`
/// and `pretrain cql`. What an update, a row and a checkpoint hold is the algorithm's (a
/// `RunAlgorithm`); when they happen is the loop's:
///
///   fresh:    config.json, then checkpoint.h5 at update 0 (before the first progress row, as
///             RunDir::append requires)
///   resume:   a.load(checkpoint.h5) restores the state and returns its update counter u0; the
///             rows after u0 are dropped; the clock continues from the checkpoint's
///             milliseconds (or, where the run records none, from the last kept row)
///   u = u0 + 1 .. updates:
///             a.step()
///             u % log_every == 0 or u == updates: row {u, a.log(row), seconds} appended
///             u % checkpoint_every == 0 or u == updates (checkpoint_every = 0: at every row):
///             checkpoint.h5 = a.save(w), counter update = u [, counter milliseconds],
///             a.save_attrs(w), renamed into place atomically
///             progress bar: u of updates, "<status> <value of status_column in the last row>"
///             (nothing when the rows have no such column)
///
/// Every checkpoint covers the rows before it, so a resumed run recomputes exactly the rows it
/// dropped; with the algorithm's state restored bit for bit, its numbers equal an uninterrupted
/// run (wall seconds aside).

#include <chrono>
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>

#include "synthrl/core/check.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/json_writer.hpp"
#include "synthrl/io/progress.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/run/checkpoint_names.hpp"

namespace synthrl {

/// What the run loop asks of an algorithm.
///   step()           one update (the loop counts them)
///   log(row)         appends the row's values for update row.update: means over the updates since
///                    the last row, evaluations; starts the next window
///   save(w)          the state a bit-identical resume needs: modules, optimisers, RNGs
///   save_attrs(w)    what describes the run (config, kind, data attributes), after the counters
///   load(r)          restores what save() wrote and returns the checkpoint's update counter
template <class A>
concept RunAlgorithm = requires(A& a, ProgressRow& row, CheckpointWriter& w,
                                const CheckpointReader& r) {
  a.step();
  a.log(row);
  a.save(w);
  a.save_attrs(w);
  { a.load(r) } -> std::same_as<std::int64_t>;
};

/// When the loop writes, and what it shows.
struct RunLoopOptions {
  std::int64_t updates = 0;           ///< the run ends at this update counter
  std::int64_t log_every = 1;         ///< updates per progress row (and the last update)
  std::int64_t checkpoint_every = 0;  ///< updates per checkpoint (and the last); 0: every row
  bool resume = false;                ///< continue from checkpoint.h5 when there is one
  bool record_milliseconds = false;   ///< write the counter "milliseconds" into checkpoints
  std::string label{};                ///< progress bar label ("train cql")
  bool quiet = false;                 ///< no progress bar
  std::string status = "score";       ///< progress bar text before the value
  std::string status_column = "normalized_score";  ///< progress column shown after `status`
};

/// Where a run loop ended.
struct RunLoopResult {
  std::int64_t updates = 0;  ///< the update counter (the larger of updates and a resumed one)
  double seconds = 0.0;      ///< wall seconds, including those before a resume
};

/// Whether `run` continues from its checkpoint (resume asked for and a checkpoint exists).
inline bool resuming(const RunDir& run, bool resume) {
  return resume && std::filesystem::exists(run.checkpoint_path());
}

/// Runs (or resumes) `algo` in `run` as the file header says; `config` goes to config.json and
/// is what a fresh run records. @tparam A a `RunAlgorithm`.
template <RunAlgorithm A>
RunLoopResult run_loop(RunDir& run, A& algo, const JsonObject& config, const RunLoopOptions& o) {
  require(o.log_every >= 1, "run_loop", "log_every", o.log_every, ">= 1");
  require(o.checkpoint_every >= 0, "run_loop", "checkpoint_every", o.checkpoint_every, ">= 0");
  std::int64_t done = 0;
  double seconds0 = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return seconds0 + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  auto save = [&] {
    CheckpointWriter w(run.checkpoint_path().string());
    algo.save(w);
    w.set_counter(ckpt::kUpdate, done);
    if (o.record_milliseconds)
      w.set_counter(ckpt::kMilliseconds, static_cast<std::int64_t>(elapsed() * 1000.0));
    algo.save_attrs(w);
    w.commit();
  };
  if (resuming(run, o.resume)) {
    const CheckpointReader r(run.checkpoint_path().string());
    done = algo.load(r);
    const bool timed = r.has_counter(ckpt::kMilliseconds);
    if (timed)
      seconds0 =
          static_cast<double>(r.counter(ckpt::kMilliseconds, 0, kMaxCheckpointUpdates)) / 1000.0;
    run.truncate_after(done);
    if (!timed && !run.rows().empty()) seconds0 = run.rows().back().seconds;
  } else {
    run.write_config(config);
    save();  // the first checkpoint comes before the first progress row
  }
  auto status = [&] {  // "<status> <value>" of the last row; nothing without the column
    if (run.rows().empty()) return std::string();
    for (const auto& [name, value] : run.rows().back().values)
      if (name == o.status_column) return o.status + " " + std::to_string(value);
    return std::string();
  };
  std::string shown = status();
  ProgressBar bar(o.label, o.updates, !o.quiet);
  while (done < o.updates) {
    algo.step();
    ++done;
    const bool last = done == o.updates;
    const bool row_due = done % o.log_every == 0 || last;
    if (row_due) {
      ProgressRow row;
      row.update = done;
      algo.log(row);
      row.seconds = elapsed();
      run.append(std::move(row));
      shown = status();
    }
    if (o.checkpoint_every == 0 ? row_due : done % o.checkpoint_every == 0 || last) save();
    bar.update(done, shown);
  }
  bar.finish(shown);
  return {done, elapsed()};
}

}  // namespace synthrl
