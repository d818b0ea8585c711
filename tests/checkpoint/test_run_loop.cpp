#include <catch2/catch.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/json_writer.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/run/loop.hpp"

using namespace synthrl;
namespace fs = std::filesystem;

namespace {
// A user's RunAlgorithm: x <- x + 1 per update; a row holds the mean x of its window.
struct Counter {
  double x = 0, window = 0;
  std::int64_t n = 0, saves = 0;
  void step() {
    x += 1;
    window += x;
    ++n;
  }
  void log(ProgressRow& row) {
    row.values = {{"mean_x", window / static_cast<double>(n)}, {"loss", x}};
    window = 0;
    n = 0;
  }
  void save(CheckpointWriter& w) {
    Mat<double> m(1, 1);
    m(0, 0) = x;
    w.add_tensor("x", m);
    ++saves;
  }
  void save_attrs(CheckpointWriter& w) { w.set_attr("kind", "counter"); }
  std::int64_t load(const CheckpointReader& r) {
    x = r.tensor<double>("x")(0, 0);
    return ckpt::read_update(r);
  }
};

fs::path fresh_dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("synthrl_test_run_loop_" + name);
  fs::remove_all(d);
  return d;
}

std::vector<std::int64_t> updates_of(const RunDir& run) {
  std::vector<std::int64_t> u;
  for (const ProgressRow& r : run.rows()) u.push_back(r.update);
  return u;
}
}  // namespace

TEST_CASE("run_loop: rows, checkpoints and a resume equal to an uninterrupted run", "[io][run]") {
  static_assert(RunAlgorithm<Counter>);
  JsonObject config;
  config.set("algorithm", "counter");
  RunLoopOptions o{.updates = 5, .log_every = 2, .label = "counter", .quiet = true};
  const fs::path a = fresh_dir("a"), b = fresh_dir("b");
  RunDir run_a(a, false);
  Counter ca;
  const RunLoopResult ra = run_loop(run_a, ca, config, o);
  CHECK(ra.updates == 5);
  CHECK(updates_of(run_a) == std::vector<std::int64_t>{2, 4, 5});
  CHECK(RunDir::value(run_a.rows()[1], "mean_x") == 3.5);  // (3 + 4) / 2
  CHECK(ca.saves == 4);                                    // update 0 and every row
  CHECK(fs::exists(run_a.config_path()));
  {
    const CheckpointReader r(run_a.checkpoint_path().string());
    CHECK(ckpt::read_update(r) == 5);
    CHECK(r.attr("kind") == "counter");
    CHECK_FALSE(r.has_counter(ckpt::kMilliseconds));
  }

  RunLoopOptions first = o;
  first.updates = 3;  // interrupted after update 3: its last checkpoint is at update 3
  {
    RunDir run_b(b, false);
    Counter cb;
    run_loop(run_b, cb, config, first);
  }
  RunLoopOptions again = o;
  again.resume = true;
  RunDir run_b(b, true);
  Counter cb;
  const RunLoopResult rb = run_loop(run_b, cb, config, again);
  CHECK(rb.updates == 5);
  CHECK(updates_of(run_b) == std::vector<std::int64_t>{2, 3, 4, 5});
  CHECK(cb.x == ca.x);
  CHECK(RunDir::value(run_b.rows().back(), "loss") == 5.0);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("run_loop: checkpoint_every apart from the rows, milliseconds on request", "[io][run]") {
  JsonObject config;
  const fs::path d = fresh_dir("every");
  RunDir run(d, false);
  Counter c;
  run_loop(run, c, config,
           {.updates = 7,
            .log_every = 1,
            .checkpoint_every = 3,
            .record_milliseconds = true,
            .quiet = true,
            .status = "loss",
            .status_column = "loss"});
  CHECK(run.rows().size() == 7);
  CHECK(c.saves == 4);  // updates 0, 3, 6 and 7
  const CheckpointReader r(run.checkpoint_path().string());
  CHECK(r.has_counter(ckpt::kMilliseconds));
  fs::remove_all(d);
}
