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
ProgressRow row(std::int64_t u, double score) {
  return {u, 0.5 * static_cast<double>(u), {{"loss", 1.0 / static_cast<double>(u)}, {"normalized_score", score}}};
}
}  // namespace

TEST_CASE("JsonObject: numbers round-trip, strings are escaped, NaN is null", "[io]") {
  JsonObject j;
  j.set("a", 0.1).set("b", std::int64_t{-3}).set("s", "q\"x\n").set("n", std::nan("")).set("t", true);
  CHECK(j.dump() == R"({"a":0.10000000000000001,"b":-3,"s":"q\"x\n","n":null,"t":true})");
  j.set("a", 2.0);
  CHECK(j.dump().rfind(R"({"a":2,)", 0) == 0);
}

TEST_CASE("RunDir: final is the mean of the last four evaluations, best the max", "[io]") {
  const auto d = fresh_dir("rundir_metrics");
  RunDir run(d, false);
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

TEST_CASE("AtomicFile: commit publishes, no commit leaves the target alone, modes follow the umask", "[io]") {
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
        (fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read));
  CHECK_THROWS_AS(AtomicFile((dir / "missing" / "x").string()), IoError);
}
