#include <catch2/catch.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "golden.hpp"
#include "synthrl/core/mt19937.hpp"
#include "synthrl/core/random_state.hpp"

using synthrl::Index;
using synthrl::np::Mt19937;
using synthrl::np::RandomState;

namespace {
const std::vector<std::uint32_t> kSeeds = {0u, 42u, 666u, 1000u, 4294967295u};

std::map<std::string, std::vector<double>> probs() {
  std::map<std::string, std::vector<double>> m;
  for (const char* n :
       {"uniform100", "soft100", "zeros12", "skewed4", "near100", "short10", "single1", "head1"})
    m[n] = golden::f64(std::string("p_") + n);
  return m;
}
}  // namespace

TEST_CASE("Mt19937: raw outputs equal numpy's for init_genrand seeds", "[random][mt19937]") {
  for (const auto s : kSeeds) {
    const auto want = golden::u64("mt_raw_" + std::to_string(s));
    Mt19937 lazy(s), full(0);
    full.seed_full(s);
    for (std::size_t i = 0; i < want.size(); ++i) {
      INFO("seed " << s << " output " << i);
      REQUIRE(lazy.next32() == want[i]);
      REQUIRE(full.next32() == want[i]);
    }
  }
}

TEST_CASE("Mt19937: lazy reseeding gives the full generator's outputs", "[random][mt19937]") {
  Mt19937 lazy(0), full(0);
  std::uint64_t mismatches = 0, checked = 0;
  for (std::uint32_t k = 0; k < 3000; ++k) {
    const std::uint32_t s = k * 2654435761u;  // spread over the seed range
    lazy.seed(s);
    full.seed_full(s);
    // Short prefixes for most seeds (the reseed-per-draw pattern), past one block for some.
    const int n = k % 100 == 0 ? 1400 : static_cast<int>(1 + k % 7) * 37;
    for (int i = 0; i < n; ++i, ++checked) mismatches += lazy.next32() != full.next32();
  }
  CHECK(checked > 300000);
  CHECK(mismatches == 0);
}

TEST_CASE("Mt19937: get_state matches the eager state after any number of draws",
          "[random][mt19937]") {
  for (int draws : {0, 1, 226, 227, 500, 623, 624, 700}) {
    Mt19937 lazy(777), full(0);
    full.seed_full(777);
    for (int i = 0; i < draws; ++i) REQUIRE(lazy.next32() == full.next32());
    std::array<std::uint32_t, Mt19937::kN> a{}, b{};
    int pa = -1, pb = -2;
    lazy.get_state(a, pa);
    full.get_state(b, pb);
    INFO("draws " << draws);
    CHECK(pa == pb);
    CHECK(a == b);
    CHECK(lazy.next32() == full.next32());
  }
}

TEST_CASE("RandomState: rand, randint and scalar randint equal numpy", "[random][legacy]") {
  for (const auto s : kSeeds) {
    const std::string ss = std::to_string(s);
    RandomState rs(s);
    const auto want = golden::f64("rs_rand_" + ss);
    std::vector<double> got(want.size());
    rs.rand(got.data(), static_cast<Index>(got.size()));
    CHECK(got == want);
    for (const std::int64_t high : {1LL, 2LL, 3LL, 7LL, 100LL, 1000LL, 1LL << 31, (1LL << 32) - 1,
                                    1LL << 32, (1LL << 32) + 1, 1LL << 40, 1LL << 62}) {
      INFO("seed " << s << " high " << high);
      const auto w = golden::i64("rs_randint_" + ss + "_" + std::to_string(high));
      std::vector<std::int64_t> g(w.size());
      rs.seed(s);
      rs.randint(high, g.data(), static_cast<Index>(g.size()));
      CHECK(g == w);
    }
    rs.seed(s);
    const auto ws = golden::i64("rs_randint_scalar_" + ss);
    std::vector<std::int64_t> g;
    for (int i = 0; i < 10; ++i) g.push_back(rs.randint(100));
    g.push_back(rs.randint(0, 1LL << 40));
    CHECK(g == ws);
  }
  RandomState rs(1000);
  CHECK(rs.randint(100) == golden::i64("mdp_start_1000_100").at(0));
}

TEST_CASE("RandomState: choice with and without p equals numpy", "[random][legacy]") {
  const auto ps = probs();
  const auto p32d = golden::f64("rs_choice_f32_p");
  std::vector<float> p32(p32d.begin(), p32d.end());
  for (const auto s : kSeeds) {
    const std::string ss = std::to_string(s);
    for (const auto& [name, p] : ps) {
      if (name == "near100" || name == "short10") continue;
      RandomState rs(s);
      std::vector<std::int64_t> got;
      for (int i = 0; i < 30; ++i) got.push_back(rs.choice(static_cast<Index>(p.size()), p.data()));
      INFO("p " << name << " seed " << s);
      CHECK(got == golden::i64("rs_choice_" + name + "_" + ss));
    }
    RandomState rs(s);
    std::vector<std::int64_t> got;
    for (int i = 0; i < 20; ++i) got.push_back(rs.choice(1000));
    CHECK(got == golden::i64("rs_choice_nop_" + ss));
    rs.seed(s);
    got.clear();
    for (int i = 0; i < 30; ++i) got.push_back(rs.choice(100, p32.data()));
    CHECK(got == golden::i64("rs_choice_f32_" + ss));
  }
}

TEST_CASE("RandomState: permutation, shuffle and standard_normal equal numpy", "[random][legacy]") {
  for (const auto s : kSeeds) {
    const std::string ss = std::to_string(s);
    RandomState rs(s);
    auto a = rs.permutation(10);
    const auto b = rs.permutation(300);
    a.insert(a.end(), b.begin(), b.end());
    CHECK(a == golden::i64("rs_perm_" + ss));
    rs.seed(s);
    std::vector<std::int64_t> x(57);
    for (std::int64_t i = 0; i < 57; ++i) x[static_cast<std::size_t>(i)] = (1LL << 33) + i;
    rs.shuffle(x.data(), 57);
    CHECK(x == golden::i64("rs_shuffle_" + ss));
    rs.seed(s);
    std::vector<double> n;
    for (int i = 0; i < 41; ++i) n.push_back(rs.standard_normal());
    CHECK(n == golden::f64("rs_normal_" + ss));
    // seed() drops the cached second value of the polar pair.
    rs.seed(s);
    const double first = rs.standard_normal();
    rs.seed(s);
    CHECK(rs.standard_normal() == first);
  }
}

TEST_CASE("RandomState: reseed-before-every-draw pattern equals numpy", "[random][legacy]") {
  const auto want = golden::f64("rs_reseed_pattern");
  const double p[5] = {0.1, 0.2, 0.3, 0.2, 0.2};
  RandomState rs;
  std::vector<double> got;
  for (std::uint32_t s = 0; s < 200; ++s) {
    rs.seed(888 * s + 777 * (s % 7));
    double u[3];
    rs.rand(u, 3);
    got.insert(got.end(), u, u + 3);
    rs.seed(42 + 1000 * s + 333);
    got.push_back(static_cast<double>(rs.choice(5, p)));
  }
  CHECK(got == want);
}

TEST_CASE("RandomState: bad input throws with a clear message", "[random][legacy][errors]") {
  RandomState rs(0);
  CHECK_THROWS_AS(rs.randint(0), std::invalid_argument);
  CHECK_THROWS_WITH(rs.randint(-3), Catch::Contains("RandomState::randint: high (got -3"));
  CHECK_THROWS_AS(rs.randint(5, 5), std::invalid_argument);
  const double bad_sum[3] = {0.2, 0.2, 0.2};
  CHECK_THROWS_WITH(rs.choice(3, bad_sum), Catch::Contains("do not sum to 1"));
  const double neg[3] = {1.2, -0.2, 0.0};
  CHECK_THROWS_WITH(rs.choice(3, neg), Catch::Contains("p[1] (got -0.2"));
  const double nan[2] = {0.5, std::numeric_limits<double>::quiet_NaN()};
  CHECK_THROWS_WITH(rs.choice(2, nan), Catch::Contains("NaN"));
  CHECK_THROWS_AS(rs.choice(0, bad_sum), std::invalid_argument);
  CHECK_THROWS_AS(rs.choice(0), std::invalid_argument);
  CHECK_THROWS_AS(rs.permutation(-1), std::invalid_argument);
  CHECK_THROWS_AS(rs.normal(0.0, -1.0), std::invalid_argument);
  CHECK_THROWS_AS(rs.rand(nullptr, 3), std::invalid_argument);
  // float32 p gets numpy's wider tolerance, float64 p does not.
  const float pf[2] = {0.5f, 0.5001f};
  const double pd[2] = {0.5, 0.5001};
  CHECK_NOTHROW(rs.choice(2, pf));
  CHECK_THROWS_AS(rs.choice(2, pd), std::invalid_argument);
  // A failed check consumes no randomness.
  RandomState a(5), b(5);
  CHECK_THROWS(a.choice(3, bad_sum));
  CHECK(a.random_sample() == b.random_sample());
}
