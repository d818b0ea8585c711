#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "golden.hpp"
#include "synthrl/core/generator.hpp"
#include "synthrl/core/seed_sequence.hpp"

using synthrl::Index;
using synthrl::np::Generator;
using synthrl::np::SeedSequence;

namespace {
const std::vector<std::uint64_t> kSeeds = {0u,    42u,         666u,
                                           1000u, 4294967295u, 18446744073709551615ull};

std::vector<std::uint64_t> state_words(const SeedSequence& ss) {
  std::vector<std::uint64_t> out;
  std::uint32_t w32[9];
  ss.generate_state(w32, 9);
  out.assign(w32, w32 + 9);
  std::uint64_t w64[4];
  ss.generate_state64(w64, 4);
  out.insert(out.end(), w64, w64 + 4);
  return out;
}

const char* const kProbNames[] = {"uniform100", "soft100", "zeros12", "skewed4",
                                  "near100",    "short10", "single1", "head1"};
}  // namespace

TEST_CASE("SeedSequence: generate_state equals numpy for int and int-array entropy",
          "[random][seedseq]") {
  for (const std::uint64_t e : {0ull, 1ull, 667ull, 4294967295ull, 4294967296ull, 4294967297ull,
                                9223372036854775813ull, 18446744073709551615ull}) {
    INFO("entropy " << e);
    CHECK(state_words(SeedSequence(e)) == golden::u64("ss_int_" + std::to_string(e)));
  }
  const std::map<std::string, std::vector<std::uint64_t>> arrays = {
      {"667", {667}},
      {"5_3_1", {5, 3, 1}},
      {"1_3_5", {1, 3, 5}},
      {"big", {1ull << 33, 7, 18446744073709551615ull}},
      {"empty", {}},
      {"zeros6", {0, 0, 0, 0, 0, 0}},
      {"ten", {100, 101, 102, 103, 104, 105, 106, 107, 108, 109}}};
  for (const auto& [name, e] : arrays) {
    INFO("entropy array " << name);
    const SeedSequence ss{std::span<const std::uint64_t>(e)};
    CHECK(state_words(ss) == golden::u64("ss_arr_" + name));
    const auto pool = golden::u64("ss_pool_" + name);
    CHECK(std::vector<std::uint64_t>(ss.pool().begin(), ss.pool().end()) == pool);
  }
  // [x] and x give the same stream; the order of array entropy matters.
  CHECK(state_words(SeedSequence(667)) == golden::u64("ss_arr_667"));
  CHECK(golden::u64("ss_arr_5_3_1") != golden::u64("ss_arr_1_3_5"));
}

TEST_CASE("Generator: PCG64 raw outputs and random() equal default_rng", "[random][generator]") {
  for (const auto s : kSeeds) {
    INFO("seed " << s);
    Generator g(s);
    std::vector<std::uint64_t> raw;
    for (int i = 0; i < 16; ++i) raw.push_back(g.bit_generator().next64());
    CHECK(raw == golden::u64("pcg_raw_" + std::to_string(s)));
    Generator h(s);
    std::vector<double> u(30);
    h.random(u.data(), 30);
    CHECK(u == golden::f64("gen_random_" + std::to_string(s)));
    h.reseed(s);
    CHECK(h.random() == u[0]);
  }
  const std::uint64_t e531[3] = {5, 3, 1}, e667[1] = {667};
  for (const auto& [name, e] : {std::pair{"5_3_1", std::span<const std::uint64_t>(e531)},
                                std::pair{"667", std::span<const std::uint64_t>(e667)}}) {
    Generator g(e);
    std::vector<std::uint64_t> raw;
    for (int i = 0; i < 16; ++i) raw.push_back(g.bit_generator().next64());
    CHECK(raw == golden::u64(std::string("pcg_raw_arr_") + name));
  }
}

TEST_CASE("Generator: integers equals numpy for small and >= 2^32 ranges", "[random][generator]") {
  const std::vector<std::pair<std::int64_t, std::int64_t>> ranges = {
      {0, 1},
      {0, 2},
      {0, 100},
      {-7, 993},
      {0, (1LL << 32) - 1},
      {0, 1LL << 32},
      {0, (1LL << 32) + 1},
      {-5, 1LL << 40},
      {0, (1LL << 62) + 3},
      {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()}};
  for (const std::uint64_t s : {0ull, 42ull, 666ull}) {
    const std::string ss = std::to_string(s);
    for (const auto& [lo, hi] : ranges) {
      INFO("seed " << s << " [" << lo << ", " << hi << ")");
      Generator g(s);
      std::vector<std::int64_t> v(25);
      g.integers(lo, hi, v.data(), 25);
      CHECK(v == golden::i64("gen_integers_" + ss + "_" + std::to_string(lo) + "_" +
                             std::to_string(hi)));
    }
    // Interleaved 32-bit (buffered half words) and 64-bit draws.
    Generator g(s);
    const auto want = golden::f64("gen_integers_mix_" + ss);
    std::vector<double> got;
    for (int i = 0; i < 10; ++i) {
      got.push_back(static_cast<double>(g.integers(0, 100)));
      got.push_back(g.random());
      got.push_back(static_cast<double>(g.integers(0, 1LL << 40)));
    }
    CHECK(got == want);
    // reseed() drops a buffered 32-bit half word, as a fresh default_rng(seed).
    Generator fresh(s);
    const std::int64_t first = fresh.integers(0, 100);
    g.integers(0, 100);  // an odd number of 32-bit draws leaves the upper half buffered
    g.reseed(s);
    CHECK(g.integers(0, 100) == first);
  }
}

TEST_CASE("Generator: choice and multinomial(1, p) equal numpy", "[random][generator]") {
  for (const std::uint64_t s : {0ull, 42ull, 666ull}) {
    const std::string ss = std::to_string(s);
    for (const char* name : kProbNames) {
      const auto p = golden::f64(std::string("p_") + name);
      const Index k = static_cast<Index>(p.size());
      INFO("p " << name << " seed " << s);
      if (std::string(name) != "short10") {
        Generator g(s);
        std::vector<std::int64_t> v(40);
        g.choice(k, p.data(), 40, v.data());
        CHECK(v == golden::i64(std::string("gen_choice_") + name + "_" + ss));
      }
      Generator g(s);
      std::vector<std::int64_t> m;
      for (int i = 0; i < 40; ++i) m.push_back(g.multinomial1(p.data(), k));
      CHECK(m == golden::i64(std::string("gen_mn1_") + name + "_" + ss));
      // The precomputed table gives the same draws.
      const synthrl::np::Multinomial1Table table(p.data(), k);
      Generator t(s);
      std::vector<std::int64_t> mt(40);
      t.multinomial1(table, 40, mt.data());
      CHECK(mt == m);
    }
    Generator g(s);
    std::vector<std::int64_t> v(20);
    g.choice(1000, nullptr, 20, v.data());
    CHECK(v == golden::i64("gen_choice_nop_" + ss));
    const auto P = golden::f64("gen_mn2d_P");
    std::vector<std::int64_t> rows(50);
    Generator h(s);
    h.multinomial1(P.data(), 50, 7, rows.data());
    CHECK(rows == golden::i64("gen_mn2d_" + ss));
  }
}

TEST_CASE("Multinomial1Table: equals the direct sampler on random rows", "[random][generator]") {
  Generator pg(11);
  std::uint64_t diff = 0;
  for (int row = 0; row < 200; ++row) {
    const Index k = 2 + row % 60;
    std::vector<double> p(static_cast<std::size_t>(k));  // (k,) random, some zeros, some skew
    double sum = 0;
    for (auto& v : p) {
      const double u = pg.random();
      v = u < 0.15 ? 0.0 : (row % 3 == 0 ? u * u * u * u : u);
      sum += v;
    }
    if (sum == 0) p[0] = sum = 1.0;
    for (auto& v : p) v /= sum;
    const synthrl::np::Multinomial1Table table(p.data(), k);
    Generator a(static_cast<std::uint64_t>(row)), b(static_cast<std::uint64_t>(row));
    for (int i = 0; i < 50; ++i) diff += a.multinomial1(p.data(), k) != b.multinomial1(table);
    diff += a.random() != b.random();  // same number of doubles consumed
  }
  CHECK(diff == 0);
}

TEST_CASE("Generator: bad input throws with a clear message", "[random][generator][errors]") {
  Generator g(1);
  CHECK_THROWS_WITH(g.integers(3, 3), Catch::Contains("Generator::integers: high (got 3"));
  std::int64_t out[4];
  const double p[3] = {0.5, 0.3, 0.3};
  CHECK_THROWS_WITH(g.choice(3, p, 4, out), Catch::Contains("do not sum to 1"));
  const double q[3] = {0.6, 0.6, 0.0};  // sum(p[:-1]) = 1.2
  CHECK_THROWS_WITH(g.multinomial1(q, 3), Catch::Contains("sum(pvals[:-1])"));
  const double ok_q[3] = {0.5, 0.5 + 4e-13, 0.7};  // within numpy's 1e-12 slack, last unchecked
  CHECK_NOTHROW(g.multinomial1(ok_q, 3));
  const double r[3] = {0.5, -0.1, 0.6};
  CHECK_THROWS_WITH(g.multinomial1(r, 3), Catch::Contains("pvals[1]"));
  const double P[6] = {0.2, 0.3, 0.5, 0.9, 0.9, 0.0};
  std::int64_t rows[2] = {-1, -1};
  Generator a(3), b(3);
  CHECK_THROWS_WITH(a.multinomial1(P, 2, 3, rows), Catch::Contains("of row 1"));
  CHECK(rows[0] == -1);             // all rows are checked before any draw
  CHECK(a.random() == b.random());  // and nothing was consumed
  CHECK_THROWS_AS(g.multinomial1(p, 0), std::invalid_argument);
  CHECK_THROWS_WITH(synthrl::np::Multinomial1Table(q, 3), Catch::Contains("Multinomial1Table"));
  CHECK_THROWS_AS(g.normal(0.0, -1.0), std::invalid_argument);
  CHECK_THROWS_AS(g.choice(0, nullptr, 3, out), std::invalid_argument);
  const double nan[2] = {std::numeric_limits<double>::quiet_NaN(), 0.5};
  CHECK_THROWS_AS(g.choice(2, nan, 1, out), std::invalid_argument);
  CHECK_THROWS_AS(g.multinomial1(nan, 2), std::invalid_argument);
}

namespace {
template <class T>
std::uint64_t fnv1a64(const std::array<T, 256>& table) {
  std::uint64_t h = 0xCBF29CE484222325ull;
  for (const T& v : table) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, 8);
    for (int b = 0; b < 8; ++b) {  // little-endian bytes, as stored by numpy's module
      h ^= (bits >> (8 * b)) & 0xffu;
      h *= 0x100000001B3ull;
    }
  }
  return h;
}
}  // namespace

TEST_CASE("Ziggurat: every entry of the built tables equals numpy's",
          "[random][generator][ziggurat]") {
  const auto& t = synthrl::np::detail::ziggurat_tables();
  const auto head = golden::u64("zig_ki_head");
  for (std::size_t i = 0; i < head.size(); ++i) CHECK(t.ki[i] == head[i]);
  CHECK(fnv1a64(t.ki) == golden::u64("zig_fnv_ki").at(0));
  CHECK(fnv1a64(t.wi) == golden::u64("zig_fnv_wi").at(0));
  CHECK(fnv1a64(t.fi) == golden::u64("zig_fnv_fi").at(0));
}

TEST_CASE("Generator: standard_normal and normal equal numpy", "[random][generator][ziggurat]") {
  for (const std::uint64_t s : {0ull, 42ull, 666ull}) {
    const std::string ss = std::to_string(s);
    Generator g(s);
    std::vector<double> z;
    for (int i = 0; i < 400; ++i) z.push_back(g.standard_normal());
    CHECK(z == golden::f64("gen_normal_" + ss));
    Generator h(s);
    std::vector<double> n;
    for (int i = 0; i < 20; ++i) n.push_back(h.normal(3.0, 0.5));
    CHECK(n == golden::f64("gen_normal_ls_" + ss));
  }
}

TEST_CASE("Generator: a long standard_normal stream (tail and wedges) equals numpy",
          "[random][generator][ziggurat]") {
  const auto want = golden::u64("gen_normal_long_7");
  Generator g(7);
  std::uint64_t h = 0xCBF29CE484222325ull, tail = 0;
  for (int i = 0; i < 200000; ++i) {
    const double z = g.standard_normal();
    tail += std::abs(z) > synthrl::np::detail::kZigguratR;
    std::uint64_t bits = 0;
    std::memcpy(&bits, &z, 8);
    for (int b = 0; b < 8; ++b) {
      h ^= (bits >> (8 * b)) & 0xffu;
      h *= 0x100000001B3ull;
    }
  }
  CHECK(tail == want.at(1));
  CHECK(tail > 0);
  CHECK(h == want.at(0));
}
