// D4RL and Minari layouts: write with synthrl, read back, convert both ways, detect layouts,
// and reject malformed files with synthrl errors.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "synthrl/data/format.hpp"

namespace fs = std::filesystem;
using namespace synthrl;

namespace {
fs::path scratch(const std::string& name) {
  fs::path p =
      fs::temp_directory_path() / ("synthrl_test_fmt_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// Three episodes (terminal, timeout, unterminated) of obs_dim 3, act_dim 2 with infos/qpos.
DatasetArrays sample(bool next_obs) {
  DatasetArrays a;
  const Index n = 9;
  a.observations.resize(n, 3);
  a.actions.resize(n, 2);
  a.rewards.resize(n);
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < 3; ++j)
      a.observations(i, j) = 0.25f * static_cast<float>(i) + static_cast<float>(j);
    for (Index j = 0; j < 2; ++j) a.actions(i, j) = -0.5f * static_cast<float>(i * j);
    a.rewards[i] = 1.0f + 0.125f * static_cast<float>(i);
  }
  a.terminals = {0, 0, 1, 0, 0, 0, 0, 0, 0};
  a.timeouts = {0, 0, 0, 0, 0, 1, 0, 0, 0};
  if (next_obs) {
    a.next_observations = Mat<float>(n, 3);
    for (Index i = 0; i < n; ++i)
      a.next_observations->row(i) = a.observations.row(i).array() + 0.25f;
  }
  std::vector<double> q(n * 2);
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = 0.1 * static_cast<double>(i);
  a.extras.emplace("infos/qpos", NdArray::from(q, {static_cast<std::size_t>(n), 2}));
  a.extras.emplace("metadata/algorithm", NdArray::string("SAC"));
  a.extras.emplace("metadata/iteration", NdArray::from(std::vector<std::int32_t>{7}, {}));
  return a;
}

void same_core(const Dataset& a, const Dataset& b) {
  CHECK(a.observations() == b.observations());
  CHECK(a.actions() == b.actions());
  CHECK(a.rewards() == b.rewards());
  CHECK(a.terminals() == b.terminals());
  CHECK(a.timeouts() == b.timeouts());
}
}  // namespace

TEST_CASE("read_d4rl: round trip keeps every key, dtype and value", "[data][d4rl]") {
  const auto dir = scratch("d4rl");
  const std::string path = (dir / "hopper_medium-v2.hdf5").string();
  const Dataset d(sample(true));
  write_d4rl(path, d);
  CHECK(detect_format(path) == DataFormat::D4rl);
  const Dataset r = read_d4rl(path);
  same_core(d, r);
  CHECK(r.next_observations() == d.next_observations());
  REQUIRE(r.extras().size() == 3);
  CHECK(r.extras().at("infos/qpos").dtype == DType::Float64);
  CHECK(r.extras().at("infos/qpos").bytes == d.extras().at("infos/qpos").bytes);
  CHECK(r.extras().at("metadata/algorithm").text == "SAC");
  CHECK(r.extras().at("metadata/iteration").dtype == DType::Int32);
  CHECK(r.extras().at("metadata/iteration").as_double(0) == 7.0);
  const auto members = describe_members(path);
  CHECK(members.size() == 9);
  fs::remove_all(dir);
}

TEST_CASE("read_d4rl: float64 replay files, (N,1) rewards and float flags are converted",
          "[data][d4rl]") {
  const auto dir = scratch("replay");
  const std::string path = (dir / "r.hdf5").string();
  {
    auto f = h5::File::create(path);
    Mat<double> obs(4, 2);
    obs << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8;
    f.root().write("observations", obs, {.gzip = 4});
    f.root().write("actions", Mat<double>(Mat<double>::Constant(4, 1, 0.5)));
    f.root().write("rewards", Mat<double>(Mat<double>::Constant(4, 1, 2.0)));
    f.root().write("terminals", std::vector<float>{0, 1, 0, 0});
    f.commit();
  }
  const Dataset d = read_d4rl(path);
  CHECK(d.observations()(1, 1) == static_cast<float>(0.4));
  CHECK(d.rewards().size() == 4);
  CHECK(d.terminals() == std::vector<std::uint8_t>{0, 1, 0, 0});
  CHECK_FALSE(d.has_timeouts());
  bool squeezed = false, converted = false;
  for (const auto& p : d.problems()) {
    squeezed = squeezed || p.find("squeezed") != std::string::npos;
    converted = converted || p.find("float64 converted") != std::string::npos;
  }
  CHECK(squeezed);
  CHECK(converted);
  fs::remove_all(dir);
}

TEST_CASE("read_d4rl: malformed files raise DataError naming the problem", "[data][d4rl]") {
  const auto dir = scratch("bad");
  auto make = [&](const std::string& name, auto&& fill) {
    const std::string p = (dir / name).string();
    auto f = h5::File::create(p);
    fill(f.root());
    f.commit();
    return p;
  };
  const Mat<float> obs = Mat<float>::Zero(3, 2);
  const std::vector<float> r3{1, 2, 3};
  const std::vector<std::uint8_t> t3{0, 0, 1};
  const auto missing = make("missing.h5", [&](const h5::Group& g) {
    g.write("observations", obs);
    g.write("actions", obs);
    g.write("rewards", r3);
  });
  CHECK_THROWS_WITH(read_d4rl(missing), Catch::Contains("missing key 'terminals'"));
  const auto len = make("len.h5", [&](const h5::Group& g) {
    g.write("observations", obs);
    g.write("actions", obs);
    g.write("rewards", std::vector<float>{1, 2});
    g.write_bool("terminals", t3);
  });
  CHECK_THROWS_WITH(read_d4rl(len), Catch::Contains("rewards length (got 2, expected 3"));
  const auto rank = make("rank.h5", [&](const h5::Group& g) {
    g.write("observations", r3);
    g.write("actions", obs);
    g.write("rewards", r3);
    g.write_bool("terminals", t3);
  });
  CHECK_THROWS_WITH(read_d4rl(rank), Catch::Contains("observations rank"));
  const auto str = make("str.h5", [&](const h5::Group& g) {
    g.write_string("observations", "x");
    g.write("actions", obs);
    g.write("rewards", r3);
    g.write_bool("terminals", t3);
  });
  CHECK_THROWS_AS(read_d4rl(str), DataError);
  const auto flag = make("flag.h5", [&](const h5::Group& g) {
    g.write("observations", obs);
    g.write("actions", obs);
    g.write("rewards", r3);
    g.write("terminals", std::vector<float>{0, 0.5f, 1});
  });
  CHECK_THROWS_WITH(read_d4rl(flag), Catch::Contains("terminals[1]"));
  const auto nan = make("nan.h5", [&](const h5::Group& g) {
    Mat<double> o = Mat<double>::Zero(3, 2);
    o(2, 1) = 1e300;  // becomes inf in float32
    g.write("observations", o);
    g.write("actions", obs);
    g.write("rewards", r3);
    g.write_bool("terminals", t3);
  });
  CHECK_THROWS_WITH(read_d4rl(nan), Catch::Contains("observations entry (2, 1)"));
  const auto empty = make("empty.h5", [](const h5::Group&) {});
  CHECK_THROWS_WITH(read_d4rl(empty), Catch::Contains("empty file"));
  CHECK_THROWS_AS(detect_format(empty), DataError);
  { std::ofstream(dir / "text.hdf5") << "observations,actions\n1,2\n"; }
  CHECK_THROWS_WITH(load_dataset((dir / "text.hdf5").string()),
                    Catch::Contains("not an HDF5 file"));
  fs::remove_all(dir);
}

TEST_CASE("Minari: D4RL -> Minari -> D4RL keeps steps, flags and infos", "[data][minari]") {
  const auto dir = scratch("minari");
  const Dataset d(sample(true));
  const std::string out = (dir / "hopper" / "medium-v0").string();
  const auto problems = write_minari(out, d);
  REQUIRE(problems.size() == 1);  // metadata/* has no place in Minari
  CHECK_THAT(problems[0], Catch::Contains("2 keys"));
  CHECK(fs::is_regular_file(dir / "hopper" / "medium-v0" / "data" / "main_data.hdf5"));
  CHECK(fs::is_regular_file(dir / "hopper" / "medium-v0" / "data" / "metadata.json"));
  CHECK(detect_format(out) == DataFormat::Minari);
  {
    auto f = h5::File::open((dir / "hopper" / "medium-v0" / "data" / "main_data.hdf5").string());
    const auto e1 = f.root().group("episode_1");
    CHECK(e1.dataset("observations").shape() == h5::Shape{4, 3});
    CHECK(e1.dataset("actions").shape() == h5::Shape{3, 2});
    CHECK(e1.dataset("truncations").read_bool() == std::vector<std::uint8_t>{0, 0, 1});
    CHECK(e1.read_attr<std::int64_t>("total_steps") == 3);
    CHECK(e1.read_attr<double>("rewards_sum") == Approx(1.375 + 1.5 + 1.625));
    CHECK(e1.dataset("infos/qpos").shape() == h5::Shape{3, 2});
  }
  for (const std::string& p : {out, out + "/data", out + "/data/main_data.hdf5"}) {
    const Dataset m = load_dataset(p);
    same_core(d, m);
    CHECK(m.next_observations() == d.next_observations());
    CHECK(m.extras().at("infos/qpos").bytes == d.extras().at("infos/qpos").bytes);
    CHECK(m.extras().at("metadata/minari_json").text.find("\"total_steps\": 9") !=
          std::string::npos);
  }
  fs::remove_all(dir);
}

TEST_CASE("Minari: without next_observations the last observation is repeated and reported",
          "[data][minari]") {
  const auto dir = scratch("minari_nonext");
  const Dataset d(sample(false));
  const auto problems = write_minari((dir / "main_data.hdf5").string(), d);
  REQUIRE(problems.size() == 2);
  CHECK_THAT(problems[1], Catch::Contains("3 episodes"));
  const Dataset m = read_minari((dir / "main_data.hdf5").string());
  same_core(d, m);
  CHECK(m.next_observations().row(2) == d.observations().row(2));
  CHECK(m.next_observations().row(1) == d.observations().row(2));
  fs::remove_all(dir);
}

TEST_CASE("Minari: malformed episode groups raise DataError", "[data][minari]") {
  const auto dir = scratch("minari_bad");
  const std::string p = (dir / "main_data.hdf5").string();
  {
    auto f = h5::File::create(p);
    const auto g = f.root().create_group("episode_0");
    g.write("observations", Mat<float>(Mat<float>::Zero(3, 2)));  // T+1 = 3 but T = 3 below
    g.write("actions", Mat<float>(Mat<float>::Zero(3, 1)));
    g.write("rewards", std::vector<float>{1, 2, 3});
    g.write_bool("terminations", std::vector<std::uint8_t>{0, 0, 1});
    g.write_bool("truncations", std::vector<std::uint8_t>{0, 0, 0});
    f.commit();
  }
  CHECK_THROWS_WITH(read_minari(p), Catch::Contains("observations rows (got 3, expected 4"));
  {
    auto f = h5::File::create(p);
    const auto g = f.root().create_group("episode_0");
    g.write("observations", Mat<float>(Mat<float>::Zero(4, 2)));
    g.write("actions", Mat<float>(Mat<float>::Zero(3, 1)));
    g.write("rewards", std::vector<float>{1, 2, 3});
    g.write_bool("terminations", std::vector<std::uint8_t>{0, 0, 1});
    g.write_bool("truncations", std::vector<std::uint8_t>{0, 0, 0});
    g.write_attr("total_steps", std::int64_t{5});
    f.commit();
  }
  const Dataset one = read_minari(p);
  CHECK(one.size() == 3);
  bool noted = false;
  for (const auto& q : one.problems())
    noted = noted || q.find("total_steps = 5") != std::string::npos;
  CHECK(noted);
  {
    auto f = h5::File::create(p);
    f.root().create_group("episode_0").write("observations", Mat<float>(Mat<float>::Zero(2, 2)));
    f.root().create_group("episode_2");
    f.commit();
  }
  CHECK_THROWS_AS(read_minari(p), DataError);
  CHECK_THROWS_AS(read_minari((dir / "nothing").string()), IoError);
  fs::remove_all(dir);
}
