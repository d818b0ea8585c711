// Reader robustness: truncated files, random bytes, flipped bytes, wrong dtypes and ranks must
// raise synthrl exceptions (never crash, never another exception type). Runs under ASan in CI.
#include <catch2/catch.hpp>

#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include "synthrl/core/rng.hpp"
#include "synthrl/data/format.hpp"

namespace fs = std::filesystem;
using namespace synthrl;

namespace {
fs::path scratch(const std::string& name) {
  fs::path p =
      fs::temp_directory_path() / ("synthrl_test_fuzz_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}
std::vector<char> slurp(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>()};
}
void spit(const fs::path& path, const std::vector<char>& bytes, std::size_t n) {
  std::ofstream os(path, std::ios::binary | std::ios::trunc);
  os.write(bytes.data(), static_cast<std::streamsize>(n));
}
/// Loading must succeed or throw a synthrl::Error; returns true if it threw.
bool loads_or_throws_synthrl(const std::string& path, std::string& other) {
  try {
    (void)load_dataset(path);
    (void)describe_members(path);
    return false;
  } catch (const synthrl::Error&) {
    return true;
  } catch (const std::exception& e) {
    other = e.what();
    return true;
  }
}
/// Loads `path` in a forked child (so a crash or sanitizer report inside libhdf5 is seen as such,
/// and libhdf5's own leaks on corrupt input do not pollute this process): 0 loaded, 1 synthrl
/// error, 2 other exception, 3 abnormal end (signal, sanitizer abort).
int load_in_child(const std::string& path) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    int code = 0;
    try {
      (void)load_dataset(path);
      (void)describe_members(path);
    } catch (const synthrl::Error&) {
      code = 1;
    } catch (...) {
      code = 2;
    }
    ::_exit(code);  // no atexit handlers: no leak check of the child
  }
  int status = 0;
  if (pid < 0 || ::waitpid(pid, &status, 0) != pid) return 3;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 3;
}
const std::string kTiny = std::string(SYNTHRL_TEST_DATA_DIR) + "/datasets/tiny_d4rl.hdf5";
const std::string kTinyMinari =
    std::string(SYNTHRL_TEST_DATA_DIR) + "/datasets/tiny_minari/data/main_data.hdf5";
}  // namespace

TEST_CASE("Fuzz: the h5py-written fixtures load", "[data][fuzz]") {
  const Dataset d = load_dataset(kTiny);
  CHECK(d.size() == 60);
  CHECK(d.extras().at("metadata/algorithm").text == "SAC");
  CHECK(load_dataset(kTinyMinari).episodes().size() == 3);
}

TEST_CASE("Fuzz: truncated files raise synthrl errors", "[data][fuzz]") {
  const auto dir = scratch("trunc");
  for (const std::string& src : {kTiny, kTinyMinari}) {
    const auto bytes = slurp(src);
    REQUIRE(bytes.size() > 1000);
    int threw = 0, tried = 0;
    for (std::size_t n = 0; n < bytes.size(); n += 1 + n / 6) {
      const auto p = dir / "t.hdf5";
      spit(p, bytes, n);
      std::string other;
      threw += loads_or_throws_synthrl(p.string(), other);
      ++tried;
      INFO("truncated at " << n << " of " << bytes.size());
      CHECK(other.empty());
    }
    CHECK(threw == tried);  // every prefix is missing data the file declares
  }
  fs::remove_all(dir);
}

TEST_CASE("Fuzz: random bytes, with and without the HDF5 signature, raise synthrl errors",
          "[data][fuzz]") {
  const auto dir = scratch("random");
  Rng rng(11);
  const char sig[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<char> bytes(static_cast<std::size_t>(rng.below(4096)) + 8);
    for (auto& b : bytes) b = static_cast<char>(rng.below(256));
    if (trial % 2) std::copy(sig, sig + 8, bytes.begin());
    const auto p = dir / "r.hdf5";
    spit(p, bytes, bytes.size());
    CHECK_THROWS_AS(load_dataset(p.string()), synthrl::Error);
  }
  fs::remove_all(dir);
}

TEST_CASE("Fuzz: flipped bytes in a file synthrl wrote load or raise synthrl errors",
          "[data][fuzz]") {
  // libhdf5 1.10.8 decodes unchecked metadata of old-format files (h5py's default) and overreads
  // heap buffers on some corruptions (seen under ASan inside H5T_copy), and it overreads when a
  // corrupt deflate chunk inflates to fewer bytes than declared. Files synthrl writes use the
  // 1.8 format, whose metadata is checksummed; uncompressed, every flip is then either caught
  // or lands in raw values. Each load runs in a child process (libhdf5 leaks on corrupt input).
  const auto dir = scratch("flip");
  const auto plain = (dir / "plain.hdf5").string();
  write_d4rl(plain, load_dataset(kTiny), {.gzip = 0});
  const auto bytes = slurp(plain);
  Rng rng(5);
  int threw = 0;
  for (int trial = 0; trial < 120; ++trial) {
    auto b = bytes;
    const int flips = 1 + static_cast<int>(rng.below(4));
    for (int k = 0; k < flips; ++k) b[rng.below(b.size())] ^= static_cast<char>(1 + rng.below(255));
    const auto p = dir / "f.hdf5";
    spit(p, b, b.size());
    const int r = load_in_child(p.string());
    INFO("trial " << trial);
    CHECK(r <= 1);
    threw += r == 1;
  }
  CHECK(threw > 0);
  fs::remove_all(dir);
}

TEST_CASE("Fuzz: wrong dtypes and ranks raise DataError naming the key", "[data][fuzz]") {
  const auto dir = scratch("dtype");
  const Mat<float> obs = Mat<float>::Zero(4, 2);
  const std::vector<float> r4{1, 2, 3, 4};
  const std::vector<std::uint8_t> t4{0, 1, 0, 0};
  auto base = [&](const h5::Group& g, const char* skip) {
    if (std::string(skip) != "observations") g.write("observations", obs);
    if (std::string(skip) != "actions") g.write("actions", obs);
    if (std::string(skip) != "rewards") g.write("rewards", r4);
    if (std::string(skip) != "terminals") g.write_bool("terminals", t4);
  };
  auto raw = [&](const h5::Group& g, const char* name, hid_t type, std::vector<hsize_t> dims) {
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t d = H5Dcreate2(g.id(), name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(d);
    H5Sclose(space);
  };
  struct Case {
    const char* name;
    const char* key;
    std::function<void(const h5::Group&)> fill;
  };
  const hid_t compound = H5Tcreate(H5T_COMPOUND, 8);
  H5Tinsert(compound, "a", 0, H5T_NATIVE_FLOAT);
  H5Tinsert(compound, "b", 4, H5T_NATIVE_FLOAT);
  const hid_t enum3 = H5Tenum_create(H5T_NATIVE_INT8);
  for (std::int8_t v = 0; v < 3; ++v) H5Tenum_insert(enum3, ("S" + std::to_string(v)).c_str(), &v);
  const std::vector<Case> cases{
      {"compound observations", "observations",
       [&](const h5::Group& g) {
         base(g, "observations");
         raw(g, "observations", compound, {4, 2});
       }},
      {"half-precision rewards", "rewards",
       [&](const h5::Group& g) {
         base(g, "rewards");
         const hid_t f16 = H5Tcopy(H5T_IEEE_F32LE);
         H5Tset_fields(f16, 15, 10, 5, 0, 10);
         H5Tset_size(f16, 2);
         H5Tset_ebias(f16, 15);
         raw(g, "rewards", f16, {4});
         H5Tclose(f16);
       }},
      {"rank-3 observations", "observations",
       [&](const h5::Group& g) {
         base(g, "observations");
         const std::vector<float> z(4 * 2 * 2);
         g.write("observations", z.data(), h5::Shape{4, 2, 2});
       }},
      {"rank-2 terminals (N, 2)", "terminals",
       [&](const h5::Group& g) {
         base(g, "terminals");
         g.write("terminals", obs);
       }},
      {"three-valued enum terminals", "terminals",
       [&](const h5::Group& g) {
         base(g, "terminals");
         const std::vector<std::int8_t> v{0, 2, 1, 0};
         const hsize_t n = 4;
         const hid_t space = H5Screate_simple(1, &n, nullptr);
         const hid_t d =
             H5Dcreate2(g.id(), "terminals", enum3, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
         H5Dwrite(d, enum3, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
         H5Dclose(d);
         H5Sclose(space);
       }},
      {"group instead of dataset", "actions",
       [&](const h5::Group& g) {
         base(g, "actions");
         g.create_group("actions");
       }},
      {"string actions", "actions",
       [&](const h5::Group& g) {
         base(g, "actions");
         g.write_string("actions", "up");
       }},
      {"negative integer terminals", "terminals",
       [&](const h5::Group& g) {
         base(g, "terminals");
         g.write("terminals", std::vector<std::int32_t>{0, -1, 0, 0});
       }},
  };
  for (const auto& c : cases) {
    const auto p = (dir / "c.hdf5").string();
    {
      auto f = h5::File::create(p);
      c.fill(f.root());
      f.commit();
    }
    INFO(c.name);
    try {
      (void)read_d4rl(p);
      FAIL("no exception for " << c.name);
    } catch (const DataError& e) {
      CHECK_THAT(std::string(e.what()), Catch::Contains(c.key));
    }
  }
  H5Tclose(compound);
  H5Tclose(enum3);
  // Integer observations are a valid numeric type: converted, not rejected.
  const auto p = (dir / "int.hdf5").string();
  {
    auto f = h5::File::create(p);
    base(f.root(), "observations");
    f.root().write("observations", std::vector<std::int16_t>{1, 2, 3, 4, 5, 6, 7, 8}.data(),
                   h5::Shape{4, 2});
    f.commit();
  }
  CHECK(read_d4rl(p).observations()(3, 1) == 8.0f);
  fs::remove_all(dir);
}
