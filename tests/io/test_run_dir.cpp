#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "synthrl/io/atomic_file.hpp"
#include "synthrl/io/json_writer.hpp"
#include "synthrl/io/run_dir.hpp"

using namespace synthrl;
namespace fs = std::filesystem;

namespace {
fs::path fresh_dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("synthrl_test_" + name);
  fs::remove_all(d);
  return d;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
// RunDir only checks that a checkpoint exists before the first row; its content is the trainer's.
void touch_checkpoint(const RunDir& run) { std::ofstream(run.checkpoint_path()) << "checkpoint"; }
ProgressRow row(std::int64_t u, double score) {
  return {u,
          0.5 * static_cast<double>(u),
          {{"loss", 1.0 / static_cast<double>(u)}, {"normalized_score", score}}};
}
}  // namespace

TEST_CASE("JsonObject: numbers round-trip, strings are escaped, NaN is null", "[io]") {
  JsonObject j;
  j.set("a", 0.1)
      .set("b", std::int64_t{-3})
      .set("s", "q\"x\n")
      .set("n", std::nan(""))
      .set("t", true);
  CHECK(j.dump() == R"({"a":0.10000000000000001,"b":-3,"s":"q\"x\n","n":null,"t":true})");
  j.set("a", 2.0);
  CHECK(j.dump().rfind(R"({"a":2,)", 0) == 0);
}

TEST_CASE("RunDir: final is the mean of the last four evaluations, best the max", "[io]") {
  const auto d = fresh_dir("rundir_metrics");
  RunDir run(d, false);
  touch_checkpoint(run);
  const double scores[] = {10, 50, 20, 30, 40, 60};
  for (int i = 0; i < 6; ++i) run.append(row(1000 * (i + 1), scores[i]));
  CHECK(run.final_of("normalized_score") == Approx((20 + 30 + 40 + 60) / 4.0));
  CHECK(run.best_of("normalized_score") == 60);
  run.write_summary(6000, 12.5);
  const auto s = slurp(run.summary_path());
  CHECK(s.find("\"final\": 37.5") != std::string::npos);
  CHECK(s.find("\"best\": 60") != std::string::npos);
  CHECK_FALSE(fs::exists(d / "summary.json.tmp"));
  CHECK_THROWS_AS(RunDir(d, false), InvalidArgument);  // refuses to overwrite a finished run
  fs::remove_all(d);
}

TEST_CASE("RunDir: resume reads progress back and truncates rows after the checkpoint", "[io]") {
  const auto d = fresh_dir("rundir_resume");
  {
    RunDir run(d, false);
    touch_checkpoint(run);
    for (int i = 1; i <= 5; ++i) run.append(row(100 * i, i));
  }
  RunDir again(d, true);
  REQUIRE(again.rows().size() == 5);
  CHECK(again.rows()[2].update == 300);
  CHECK(again.rows()[2].values[0].second == 1.0 / 300.0);  // 17 digits: exact round trip
  again.truncate_after(300);
  CHECK(again.rows().size() == 3);
  RunDir third(d, true);
  CHECK(third.rows().size() == 3);
  ProgressRow bad{400, 1.0, {{"other", 1.0}}};
  CHECK_THROWS_AS(third.append(bad), InvalidArgument);
  fs::remove_all(d);
}

TEST_CASE("RunDir: no progress row before the first checkpoint", "[io]") {
  const auto d = fresh_dir("rundir_first_checkpoint");
  RunDir run(d, false);
  CHECK_THROWS_AS(run.append(row(100, 1)), LogicError);
  CHECK_FALSE(fs::exists(run.progress_path()));
  touch_checkpoint(run);
  run.append(row(100, 1));
  CHECK(fs::exists(run.progress_path()));
  fs::remove_all(d);
}

TEST_CASE("RunDir: --resume without a checkpoint never appends to old rows", "[io]") {
  const auto d = fresh_dir("rundir_resume_no_checkpoint");
  fs::create_directories(d);
  std::ofstream(d / "progress.csv") << "update,seconds,loss\n100,1,0.5\n200,2,0.4\n";
  CHECK_THROWS_AS(RunDir(d, true), InvalidArgument);
  CHECK(slurp(d / "progress.csv") == "update,seconds,loss\n100,1,0.5\n200,2,0.4\n");
  // A new directory, or one killed before its first checkpoint (config.json only), starts afresh.
  fs::remove(d / "progress.csv");
  std::ofstream(d / "config.json") << "{}";
  RunDir fresh(d, true);
  CHECK(fresh.rows().empty());
  const auto n = fresh_dir("rundir_resume_new");
  CHECK(RunDir(n, true).rows().empty());
  fs::remove_all(d);
  fs::remove_all(n);
}

TEST_CASE("RunDir: stale temporary files of an interrupted write are removed at start", "[io]") {
  const auto d = fresh_dir("rundir_stale_tmp");
  fs::create_directories(d);
  std::ofstream(d / "checkpoint.h5.tmp-abc123") << "half";
  std::ofstream(d / "progress.csv.tmp-00ff00") << "half";
  std::ofstream(d / "notes.txt.tmp-keep") << "not ours";
  RunDir run(d, false);
  CHECK_FALSE(fs::exists(d / "checkpoint.h5.tmp-abc123"));
  CHECK_FALSE(fs::exists(d / "progress.csv.tmp-00ff00"));
  CHECK(fs::exists(d / "notes.txt.tmp-keep"));
  fs::remove_all(d);
}

TEST_CASE("RunDir: an input file of the run (also through a link) is refused", "[io]") {
  const auto d = fresh_dir("rundir_inputs");
  RunDir run(d, false);
  touch_checkpoint(run);
  const auto link = fresh_dir("rundir_inputs_link.h5");
  fs::create_symlink(run.checkpoint_path(), link);
  CHECK_THROWS_AS(run.check_not_inputs("test", {{"--init", link}}), InvalidArgument);
  CHECK_THROWS_AS(run.check_not_inputs("test", {{"--data", d / "progress.csv"}}), InvalidArgument);
  CHECK_NOTHROW(run.check_not_inputs("test", {{"--data", d / "data.h5"}, {"--init", ""}}));
  fs::remove(link);
  fs::remove_all(d);
}

TEST_CASE("RunDir: a damaged progress.csv is a DataError naming the row", "[io]") {
  const auto d = fresh_dir("rundir_bad_progress");
  fs::create_directories(d);
  std::ofstream(d / "checkpoint.h5") << "x";
  std::ofstream(d / "progress.csv") << "update,seconds,loss\n100,1,0.5\nabc,2,0.4\n";
  try {
    RunDir run(d, true);
    FAIL("no error");
  } catch (const DataError& e) {
    CHECK(std::string(e.what()).find("row 2") != std::string::npos);
  }
  std::ofstream(d / "progress.csv") << "update,seconds,loss\n-5,1,0.5\n";
  CHECK_THROWS_AS(RunDir::read_only(d), DataError);
  fs::remove_all(d);
}

TEST_CASE("AtomicFile: commit publishes, no commit leaves the target alone, modes follow the umask",
          "[io]") {
  const fs::path dir = fresh_dir("atomic_file");
  fs::create_directories(dir);
  const std::string target = (dir / "out.txt").string();
  {
    AtomicFile a(target), b(target);
    CHECK(a.temp_path() != b.temp_path());  // concurrent writers never share a temporary
    std::ofstream(a.temp_path()) << "first";
    a.commit();
    CHECK_THROWS_AS(a.commit(), LogicError);
  }  // b is discarded: its temporary goes, the committed target stays
  std::ifstream in(target);
  std::string text;
  in >> text;
  CHECK(text == "first");
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.is_regular_file();
  CHECK(entries == 1);
  const ::mode_t mask = ::umask(022);
  {
    AtomicFile c(target);
    std::ofstream(c.temp_path()) << "second";
    c.commit();
  }
  ::umask(mask);
  CHECK((fs::status(target).permissions() & fs::perms::all) ==
        (fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
         fs::perms::others_read));
  CHECK_THROWS_AS(AtomicFile((dir / "missing" / "x").string()), IoError);
}
