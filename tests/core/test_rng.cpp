#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "synthrl/core/rng.hpp"

using namespace synthrl;

TEST_CASE("Rng: same seed and stream give the same numbers; streams differ", "[core][rng]") {
  Rng a(7, 0), b(7, 0), c(7, 1), d(8, 0);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.bits();
    CHECK(x == b.bits());
    CHECK(x != c.bits());
    CHECK(x != d.bits());
  }
}

TEST_CASE("Rng: discard(n) equals n draws", "[core][rng]") {
  Rng a(3, 5), b(3, 5);
  for (int i = 0; i < 1000; ++i) a.bits();
  b.discard(1000);
  CHECK(a.bits() == b.bits());
  b.discard(0);
  CHECK(a.bits() == b.bits());
}

TEST_CASE("Rng: fill_bits(n) gives the next n draws and leaves the stream after them",
          "[core][rng]") {
  for (std::size_t n : {0u, 1u, 3u, 4u, 5u, 8u, 17u, 1000u}) {
    Rng a(8, 2), b(8, 2);
    std::vector<std::uint64_t> bulk(n + 1, 0);
    a.fill_bits(bulk.data(), n);
    CAPTURE(n);
    for (std::size_t i = 0; i < n; ++i) CHECK(bulk[i] == b.bits());
    CHECK(bulk[n] == 0);  // nothing written past n
    CHECK(a.bits() == b.bits());
  }
}

TEST_CASE("Rng: save/restore continues the stream exactly", "[core][rng]") {
  Rng a(11);
  a.normal();  // leaves a spare normal pending
  const auto s = a.save();
  Rng b(999);
  b.restore(s);
  for (int i = 0; i < 10; ++i) CHECK(a.normal() == b.normal());
}

TEST_CASE("Rng: uniform, below and normal have the right moments", "[core][rng]") {
  Rng r(1);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  std::vector<int> counts(7, 0);
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    su += u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
    const auto k = r.below(7);
    REQUIRE(k < 7);
    ++counts[k];
  }
  CHECK(su / n == Approx(0.5).margin(0.005));
  CHECK(sn / n == Approx(0.0).margin(0.01));
  CHECK(sn2 / n == Approx(1.0).margin(0.01));
  double chi2 = 0;
  for (int c : counts) chi2 += (c - n / 7.0) * (c - n / 7.0) / (n / 7.0);
  CHECK(chi2 < 22.46);  // chi-square(6) 99.9% quantile
  CHECK_THROWS_AS(r.below(0), InvalidArgument);
}
