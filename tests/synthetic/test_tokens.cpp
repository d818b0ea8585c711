// Token sources: the Markov chain, IID tokens, identity and mapping tasks.
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>

#include "golden.hpp"
#include "synthrl/synthetic/markov_chain.hpp"

using namespace synthrl;

namespace {
MarkovChainConfig mc_config(const golden::Block& b) {
  MarkovChainConfig c;
  c.states = b.i("states");
  c.order = b.i("order");
  c.temperature = b.d("temperature");
  c.streams = b.i("streams");
  c.batch = b.i("batch");
  c.length = b.i("length");
  c.seed = b.u("seed");
  return c;
}

template <class Gen>
TokenMat run_iterations(Gen& g, Index first, Index count, Index B, Index L) {
  TokenMat all(B * count, L);
  TokenMat it(B, L);
  for (Index k = 0; k < count; ++k) {
    g.generate_iteration(first + k, it);
    all.middleRows(k * B, B) = it;
  }
  return all;
}

void check_golden(const TokenMat& ids, const golden::Block& b) {
  std::uint64_t h = golden::kFnvOffset;
  long long sum = 0;
  for (Index r = 0; r < ids.rows(); ++r)
    for (Index c = 0; c < ids.cols(); ++c) {
      h = golden::fnv1a_update(h, ids(r, c));
      sum += ids(r, c);
    }
  for (std::size_t r = 0; r < b.rows.size(); ++r) {
    INFO("row " << r);
    REQUIRE(static_cast<Index>(b.rows[r].size()) == ids.cols());
    for (Index c = 0; c < ids.cols(); ++c) {
      INFO("column " << c);
      REQUIRE(ids(static_cast<Index>(r), c) == b.rows[r][static_cast<std::size_t>(c)]);
    }
  }
  CHECK(sum == b.i("sum"));
  CHECK(h == b.u("fnv"));
}
}  // namespace

TEST_CASE("MarkovChain: exact mode reproduces the numpy reference token for token",
          "[synthetic][mc]") {
  int cases = 0;
  for (const auto& b : golden::read("mc.txt")) {
    if (b.kind != "mc") continue;
    auto cfg = mc_config(b);
    INFO("V=" << cfg.states << " n=" << cfg.order << " tau=" << cfg.temperature
              << " W=" << cfg.streams << " B=" << cfg.batch << " L=" << cfg.length);
    cfg.threads = (cases % 2) + 1;
    MarkovChain<ExactSampling> mc(cfg);
    const TokenMat ids =
        run_iterations(mc, b.i("first_iteration"), b.i("iterations"), cfg.batch, cfg.length);
    check_golden(ids, b);
    ++cases;
  }
  CHECK(cases >= 55);
}

TEST_CASE("MarkovChain: rows and the initial distribution match numpy's softmax",
          "[synthetic][mc]") {
  for (const auto& b : golden::read("mc.txt")) {
    if (b.kind != "mc_rows") continue;
    MarkovChainConfig cfg;
    cfg.states = b.i("states");
    MarkovChain<ExactSampling> mc(cfg);
    std::vector<double> p(static_cast<std::size_t>(cfg.states));
    for (const auto& [key, rest] : b.lines) {
      if (key != "prob") continue;
      auto v = golden::numbers<double>(rest);
      const auto x = static_cast<std::int32_t>(v[0]);
      mc.transition_row(std::span<const std::int32_t>(&x, 1), p.data());
      for (Index j = 0; j < cfg.states; ++j)
        CHECK(p[static_cast<std::size_t>(j)] ==
              Approx(v[static_cast<std::size_t>(j) + 1]).epsilon(1e-14));
    }
    const auto p0 = golden::numbers<double>(b.at("prob0"));
    for (Index j = 0; j < cfg.states; ++j)
      CHECK(mc.initial_distribution()[static_cast<std::size_t>(j)] ==
            Approx(p0[static_cast<std::size_t>(j)]).epsilon(1e-14));
  }
}

#include "synthrl/synthetic/iid_tokens.hpp"
#include "synthrl/synthetic/token_tasks.hpp"

TEST_CASE("IidTokens: exact mode reproduces numpy's multinomial argmax", "[synthetic][iid]") {
  int cases = 0;
  for (const auto& b : golden::read("iid.txt")) {
    if (b.kind != "iid") continue;
    IidTokensConfig c;
    c.states = b.i("states");
    c.streams = b.i("streams");
    c.batch = b.i("batch");
    c.length = b.i("length");
    c.seed = b.u("seed");
    c.threads = 1 + cases % 2;
    if (b.at("distribution") == "softmax") {
      c.distribution = IidDistribution::softmax;
      c.temperature = b.d("temperature");
    }
    INFO("V=" << c.states << " W=" << c.streams << " " << b.at("distribution"));
    IidTokens<ExactSampling> g(c);
    check_golden(run_iterations(g, b.i("first_iteration"), b.i("iterations"), c.batch, c.length),
                 b);
    ++cases;
  }
  CHECK(cases == 9);
}

TEST_CASE("MappingTask: the map is numpy's seeded permutation prefix", "[synthetic][iid]") {
  int cases = 0;
  for (const auto& b : golden::read("iid.txt")) {
    if (b.kind != "mapping") continue;
    const auto want = golden::numbers<std::int64_t>(b.at("map"));
    const auto m = make_token_map(b.i("states"), b.i("target_states"),
                                  static_cast<std::uint32_t>(b.u("seed")));
    REQUIRE(m.size() == want.size());
    for (std::size_t i = 0; i < m.size(); ++i) CHECK(m[i] == want[i]);
    ++cases;
  }
  CHECK(cases == 3);
}
