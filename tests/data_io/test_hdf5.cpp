// HDF5 wrapper: round trips of every supported dtype, attributes, strings, groups, atomic create.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "synthrl/io/hdf5.hpp"

namespace fs = std::filesystem;
using namespace synthrl;

namespace {
/// A fresh, empty directory for one test case.
fs::path scratch(const std::string& name) {
  fs::path p =
      fs::temp_directory_path() / ("synthrl_test_h5_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}
std::size_t count_files(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}
}  // namespace

TEST_CASE("h5::File: create writes a temp file and commit renames it", "[io][hdf5]") {
  const auto dir = scratch("atomic");
  const std::string path = (dir / "out.h5").string();
  {
    auto f = h5::File::create(path);
    f.root().write("x", std::vector<float>{1.f, 2.f});
    CHECK_FALSE(fs::exists(path));
    CHECK(count_files(dir) == 1);
    f.commit();
  }
  CHECK(fs::exists(path));
  CHECK(count_files(dir) == 1);
  {
    auto f = h5::File::create(path);
    f.root().write("y", std::vector<float>{3.f});
    // destroyed without commit: the temp file goes, the old file stays.
  }
  CHECK(count_files(dir) == 1);
  auto g = h5::File::open(path);
  CHECK(g.root().exists("x"));
  CHECK_FALSE(g.root().exists("y"));
  CHECK(g.root().dataset("x").read<float>() == std::vector<float>{1.f, 2.f});
  fs::remove_all(dir);
}

TEST_CASE("h5::Group: numeric datasets round trip with conversion", "[io][hdf5]") {
  const auto dir = scratch("numeric");
  const std::string path = (dir / "n.h5").string();
  Mat<double> m(3, 2);
  m << 1.5, -2.25, 3, 4, 1e300, -0.0;
  {
    auto f = h5::File::create(path);
    const auto& r = f.root();
    r.write("m", m, {.gzip = 4, .chunk_rows = 2});
    r.write("i32", std::vector<std::int32_t>{-3, 0, 7});
    r.write("i64", std::vector<std::int64_t>{1ll << 40, -5});
    r.write("u8", std::vector<std::uint8_t>{0, 255});
    r.write_bool("b", std::vector<std::uint8_t>{0, 1, 2, 0});
    r.write_scalar("deep/er/it", std::int32_t{42});
    f.commit();
  }
  auto f = h5::File::open(path);
  const auto& r = f.root();
  CHECK(r.dataset("m").shape() == h5::Shape{3, 2});
  CHECK(r.dataset("m").dtype() == DType::Float64);
  CHECK(r.dataset("m").read_matrix<double>() == m);
  const auto mf = r.dataset("m").read<float>();
  CHECK(mf[0] == 1.5f);
  CHECK(std::isinf(mf[4]));  // 1e300 overflows float32
  CHECK(r.dataset("i32").read<double>() == std::vector<double>{-3, 0, 7});
  CHECK(r.dataset("i64").read<std::int64_t>() == std::vector<std::int64_t>{1ll << 40, -5});
  CHECK_THROWS_AS(r.dataset("i64").read<std::int32_t>(), DataError);  // 2^40 does not fit
  CHECK_THROWS_AS(r.dataset("m").read<std::int32_t>(), DataError);    // 1.5 is not integral
  CHECK(r.dataset("u8").read<std::int32_t>() == std::vector<std::int32_t>{0, 255});
  CHECK(r.dataset("b").dtype() == DType::Bool);
  CHECK(r.dataset("b").read_bool() == std::vector<std::uint8_t>{0, 1, 1, 0});
  CHECK(r.dataset("b").read<float>() == std::vector<float>{0, 1, 1, 0});
  CHECK(r.dataset("deep/er/it").rank() == 0);
  CHECK(r.dataset("deep/er/it").read<std::int64_t>() == std::vector<std::int64_t>{42});
  const auto arr = r.dataset("b").read_array();
  CHECK(arr.dtype == DType::Bool);
  CHECK(arr.as_double(1) == 1.0);
  std::vector<float> small(2);
  CHECK_THROWS_AS(r.dataset("m").read_into(small.data(), small.size()), InvalidArgument);
  fs::remove_all(dir);
}

TEST_CASE("h5::Object: attributes and string datasets", "[io][hdf5]") {
  const auto dir = scratch("attrs");
  const std::string path = (dir / "a.h5").string();
  {
    auto f = h5::File::create(path);
    auto g = f.root().create_group("episode_0", true);
    g.write_attr("id", std::int64_t{0});
    g.write_attr("rewards_mean", 0.25);
    g.write_attr("name", "vlen text");
    g.write_attr("fixed", std::string("abc"), h5::StringKind::Fixed);
    g.write_attr("flag", true);
    g.write_attr("id", std::int64_t{7});  // replaces
    f.root().write_string("metadata/algorithm", "SAC");
    f.root().write_string("metadata/vlen", "relu", h5::StringKind::Variable);
    f.root().write_string("metadata/empty", "");
    f.commit();
  }
  auto f = h5::File::open(path);
  const auto g = f.root().group("episode_0");
  CHECK(g.attr_names() == std::vector<std::string>{"fixed", "flag", "id", "name", "rewards_mean"});
  CHECK(g.read_attr<std::int64_t>("id") == 7);
  CHECK(g.read_attr<double>("rewards_mean") == 0.25);
  CHECK(g.read_attr<std::string>("name") == "vlen text");
  CHECK(g.read_attr<std::string>("fixed") == "abc");
  CHECK(g.read_attr<std::int32_t>("flag") == 1);
  CHECK_THROWS_AS(g.read_attr<double>("missing"), DataError);
  CHECK_THROWS_AS(g.read_attr<double>("name"), DataError);
  CHECK(f.root().dataset("metadata/algorithm").read_string() == "SAC");
  CHECK(f.root().dataset("metadata/algorithm").dtype() == DType::String);
  CHECK(f.root().dataset("metadata/vlen").read_string() == "relu");
  CHECK(f.root().dataset("metadata/empty").read_string().empty());
  fs::remove_all(dir);
}

TEST_CASE("h5::Group: visit lists every member depth first", "[io][hdf5]") {
  const auto dir = scratch("visit");
  const std::string path = (dir / "v.h5").string();
  {
    auto f = h5::File::create(path);
    f.root().write("b", std::vector<float>{1});
    f.root().write("a/y", std::vector<float>{1});
    f.root().write("a/x/z", std::vector<float>{1});
    f.commit();
  }
  auto f = h5::File::open(path);
  const auto m = f.root().visit();
  REQUIRE(m.size() == 5);
  CHECK(m[0].path == "a");
  CHECK(m[0].kind == h5::Kind::Group);
  CHECK(m[1].path == "a/x");
  CHECK(m[2].path == "a/x/z");
  CHECK(m[2].kind == h5::Kind::Dataset);
  CHECK(m[3].path == "a/y");
  CHECK(m[4].path == "b");
  CHECK(f.root().members() == std::vector<std::string>{"a", "b"});
  fs::remove_all(dir);
}

TEST_CASE("h5::File: clear errors for missing, non-HDF5 and missing members", "[io][hdf5]") {
  const auto dir = scratch("errors");
  CHECK_THROWS_AS(h5::File::open((dir / "nope.h5").string()), IoError);
  { std::ofstream((dir / "text.h5").string()) << "not hdf5 at all"; }
  CHECK_THROWS_WITH(h5::File::open((dir / "text.h5").string()),
                    Catch::Contains("not an HDF5 file"));
  CHECK_THROWS_AS(h5::File::create((dir / "no/such/dir/x.h5").string()), IoError);
  const std::string path = (dir / "x.h5").string();
  {
    auto f = h5::File::create(path);
    f.root().write("g/d", std::vector<float>{1});
    CHECK_THROWS_AS(f.root().write("g/d", std::vector<float>{1}), InvalidArgument);
    f.commit();
  }
  auto f = h5::File::open(path);
  CHECK_THROWS_WITH(f.root().dataset("g/missing"), Catch::Contains("x.h5:/g/missing"));
  CHECK_THROWS_AS(f.root().dataset("g"), DataError);
  CHECK_THROWS_AS(f.root().group("g/d"), DataError);
  CHECK_THROWS_AS(f.root().dataset("g/d").read_string(), DataError);
  CHECK_THROWS_AS(f.commit(), LogicError);
  fs::remove_all(dir);
}
