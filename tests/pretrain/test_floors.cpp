// Loss floors of the two pre-training objectives (synthetic/next_token_floor.hpp,
// synthetic/forward_dynamics_floor.hpp): the numpy oracle (tools/floor_oracle.py), closed forms,
// the generators' own data, and bad input.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "synthetic/golden.hpp"
#include "synthrl/synthetic/forward_dynamics_floor.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/next_token_floor.hpp"
#include "synthrl/synthetic/transitions.hpp"

using namespace synthrl;

namespace {

// Tolerances against the oracle. Markov chain: both sides float64 (numpy's exp and sums vs
// libm's; GTH or power iteration vs a least-squares solve), measured worst 2e-15 relative (GTH),
// 2e-14 (power iteration). MDP: numpy's float32 softmax and torch's (which the generator
// reproduces) may differ in the last bits of a row, so the model floors get a float32-level
// tolerance (measured worst 9e-9); the empirical floors see only the data and phi (measured
// worst 1e-15).
constexpr double kChainTolerance = 1e-12;
constexpr double kRowTolerance = 1e-7;
constexpr double kDataTolerance = 1e-12;

template <class E, class F>
void check_throws(F&& f, const std::string& part) {
  try {
    f();
    FAIL("no exception; expected one whose message contains: " << part);
  } catch (const E& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains(part));
  }
}

// A chain given by a row function of the context (for closed forms).
template <class RowFn>
struct TestChain {
  Index V, n;
  std::vector<double> p0;
  RowFn row;
  Index states() const { return V; }
  Index order() const { return n; }
  std::span<const double> initial_distribution() const { return p0; }
  void transition_row(std::span<const std::int32_t> ctx, double* p) const { row(ctx, p); }
};
template <class RowFn>
TestChain<RowFn> test_chain(Index V, Index n, std::vector<double> p0, RowFn row) {
  return TestChain<RowFn>{V, n, std::move(p0), row};
}

// A transition model given by a row function of (s, a).
template <class RowFn>
struct TestMdp {
  Index S, A;
  RowFn row;
  Index state_count() const { return S; }
  Index action_count() const { return A; }
  void transition_row(std::int32_t s, std::int32_t a, double* p) const { row(s, a, p); }
};
template <class RowFn>
TestMdp<RowFn> test_mdp(Index S, Index A, RowFn row) {
  return TestMdp<RowFn>{S, A, row};
}

std::vector<double> uniform(Index V) {
  return std::vector<double>(static_cast<std::size_t>(V), 1.0 / static_cast<double>(V));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Markov chain next-token floor
// ---------------------------------------------------------------------------------------------

TEST_CASE("next_token_floor, stationary_entropy: equal the numpy oracle", "[floors][next_token]") {
  int cases = 0;
  for (const auto& b : golden::read("floors.txt")) {
    if (b.kind != "mc_floor") continue;
    MarkovChainConfig c;
    c.states = b.i("states");
    c.order = b.i("order");
    c.temperature = b.d("temperature");
    c.seed = b.u("seed");
    c.length = b.i("length");
    INFO("V=" << c.states << " n=" << c.order << " tau=" << c.temperature << " L=" << c.length);
    const MarkovChain<ExactSampling> chain(c);
    const NextTokenFloor f = next_token_floor(chain);
    CHECK(f.loss == Approx(b.d("loss")).epsilon(kChainTolerance));
    CHECK(f.unigram_loss == Approx(b.d("unigram_loss")).epsilon(kChainTolerance));
    const auto want = golden::numbers<double>(b.at("position_entropy"));
    REQUIRE(f.position_entropy.size() == want.size());
    for (std::size_t i = 0; i < want.size(); ++i)
      CHECK(f.position_entropy[i] == Approx(want[i]).epsilon(kChainTolerance));
    // Direct (GTH) and power-iteration stationary laws.
    FloorLimits power;
    power.max_direct_contexts = 0;
    for (const FloorLimits& lim : {FloorLimits{}, power}) {
      const ChainStationary st = stationary_entropy(chain, lim);
      CHECK(st.entropy_rate == Approx(b.d("entropy_rate")).epsilon(kChainTolerance));
      CHECK(st.marginal_entropy == Approx(b.d("marginal_entropy")).epsilon(kChainTolerance));
      CHECK(st.residual < 1e-13);
    }
    // The fast sampler draws from the same rows: the same floor, bit for bit.
    const MarkovChain<FastSampling> fast(c);
    CHECK(next_token_floor(fast).loss == f.loss);
    ++cases;
  }
  CHECK(cases == 8);
}

TEST_CASE("next_token_floor: closed forms", "[floors][next_token]") {
  const Index V = 5, L = 16;
  const double logV = std::log(static_cast<double>(V));
  auto copy_last = [V](std::span<const std::int32_t> ctx, double* p) {
    for (Index x = 0; x < V; ++x) p[x] = x == ctx.back() ? 1.0 : 0.0;
  };
  auto iid = [V](std::span<const std::int32_t>, double* p) {
    for (Index x = 0; x < V; ++x) p[x] = 1.0 / static_cast<double>(V);
  };
  SECTION("identity chain: floor 0, unigram log V; no unique stationary law") {
    for (Index n : {1, 2}) {
      const auto chain = test_chain(V, n, uniform(V), copy_last);
      const NextTokenFloor f = next_token_floor(chain, L);
      CHECK(f.loss == 0.0);
      CHECK(f.unigram_loss == Approx(logV).epsilon(1e-14));
      check_throws<NumericalError>([&] { stationary_entropy(chain); }, "irreducible");
    }
  }
  SECTION("cyclic shift: floor 0, entropy rate 0, stationary unigram log V (both solvers)") {
    auto shift = [V](std::span<const std::int32_t> c, double* p) {
      for (Index x = 0; x < V; ++x) p[x] = x == (c[0] + 1) % V ? 1.0 : 0.0;
    };
    const auto chain = test_chain(V, 1, uniform(V), shift);
    CHECK(next_token_floor(chain, L).loss == 0.0);
    FloorLimits power;
    power.max_direct_contexts = 0;
    for (const FloorLimits& lim : {FloorLimits{}, power}) {
      const ChainStationary st = stationary_entropy(chain, lim);
      CHECK(st.entropy_rate == 0.0);
      CHECK(st.marginal_entropy == Approx(logV).epsilon(1e-13));
    }
  }
  SECTION("IID uniform rows: every number is log V, for n = 1 and n = 2") {
    for (Index n : {1, 2}) {
      const auto chain = test_chain(V, n, std::vector<double>{0.5, 0.2, 0.1, 0.1, 0.1}, iid);
      const NextTokenFloor f = next_token_floor(chain, L);
      CHECK(f.loss == Approx(logV).epsilon(1e-14));
      CHECK(f.unigram_loss == Approx(logV).epsilon(1e-14));
      const ChainStationary st = stationary_entropy(chain);
      CHECK(st.entropy_rate == Approx(logV).epsilon(1e-14));
      CHECK(st.marginal_entropy == Approx(logV).epsilon(1e-14));
    }
  }
  SECTION("n = 2: a one-token context has its own row (copy), two-token rows are uniform") {
    const std::vector<double> p0{0.5, 0.2, 0.1, 0.1, 0.1};
    const auto chain = test_chain(V, 2, p0, [&](std::span<const std::int32_t> c, double* p) {
      c.size() == 1 ? copy_last(c, p) : iid(c, p);
    });
    const NextTokenFloor f = next_token_floor(chain, L);
    CHECK(f.position_entropy[0] == 0.0);  // x_1 = x_0
    for (std::size_t i = 1; i < f.position_entropy.size(); ++i)
      CHECK(f.position_entropy[i] == Approx(logV).epsilon(1e-14));
    CHECK(f.loss == Approx(static_cast<double>(L - 2) / static_cast<double>(L - 1) * logV));
    // q = (p0 + (L-2) uniform) / (L-1)
    double H = 0;
    for (double p : p0) {
      const double q =
          (p + static_cast<double>(L - 2) / static_cast<double>(V)) / static_cast<double>(L - 1);
      H -= q * std::log(q);
    }
    CHECK(f.unigram_loss == Approx(H).epsilon(1e-14));
  }
  SECTION("two states: pi = (b, a) / (a + b); started from pi every position scores the rate") {
    const double a = 0.2, b = 0.05;
    auto h = [](double p) { return -p * std::log(p) - (1 - p) * std::log(1 - p); };
    const double rate = (b * h(a) + a * h(b)) / (a + b);
    const auto chain = test_chain(2, 1, {b / (a + b), a / (a + b)},
                                  [&](std::span<const std::int32_t> c, double* p) {
                                    p[1] = c[0] == 0 ? a : 1 - b;
                                    p[0] = 1 - p[1];
                                  });
    const ChainStationary st = stationary_entropy(chain);
    CHECK(st.distribution[0] == Approx(b / (a + b)).epsilon(1e-14));
    CHECK(st.entropy_rate == Approx(rate).epsilon(1e-14));
    // Power iteration stops at ||pi T - pi||_1 <= 1e-13: pi to ~ 1e-13 / (1 - 0.875).
    FloorLimits power;
    power.max_direct_contexts = 0;
    const ChainStationary pw = stationary_entropy(chain, power);
    CHECK(pw.distribution[0] == Approx(b / (a + b)).epsilon(1e-11));
    CHECK(pw.entropy_rate == Approx(rate).epsilon(1e-11));
    const NextTokenFloor f = next_token_floor(chain, L);
    CHECK(f.loss == Approx(rate).epsilon(1e-13));
    CHECK(f.unigram_loss == Approx(h(a / (a + b))).epsilon(1e-13));
  }
}

TEST_CASE("next_token_floor: the generator's own sequences score it under the true rows",
          "[floors][next_token]") {
  // The mean of -log P(x_{t+1} | c_{t+1}) over generated sequences has the floor as its
  // expectation (checked to 4 standard errors); the entropy of the generated tokens' frequencies
  // estimates the unigram loss.
  MarkovChainConfig c;
  c.states = 6;
  c.order = 2;
  c.temperature = 0.3;
  c.length = 12;
  c.batch = 1024;
  const auto check = [&](auto& chain) {
    const NextTokenFloor f = next_token_floor(chain);
    TokenMat tok(c.batch, c.length);
    chain.generate_iteration(0, tok);
    std::vector<double> freq(6, 0.0);  // tokens at positions 1..L-1
    for (Index b = 0; b < tok.rows(); ++b)
      for (Index t = 1; t < c.length; ++t) freq[static_cast<std::size_t>(tok(b, t))] += 1;
    double plug_in = 0;
    for (double& v : freq) {
      v /= static_cast<double>(tok.rows() * (c.length - 1));
      if (v > 0) plug_in -= v * std::log(v);
    }
    std::vector<double> row(6);
    double s = 0, s2 = 0;
    for (Index b = 0; b < tok.rows(); ++b) {
      double nll = 0;
      for (Index t = 0; t + 1 < c.length; ++t) {
        const Index k = std::min<Index>(t + 1, c.order);
        const std::span<const std::int32_t> ctx(&tok(b, t + 1 - k), static_cast<std::size_t>(k));
        chain.transition_row(ctx, row.data());
        nll -= std::log(row[static_cast<std::size_t>(tok(b, t + 1))]);
      }
      nll /= static_cast<double>(c.length - 1);
      s += nll;
      s2 += nll * nll;
    }
    const auto B = static_cast<double>(tok.rows());
    const double mean = s / B, se = std::sqrt((s2 / B - mean * mean) / B);
    INFO("floor " << f.loss << ", sampled " << mean << " +- " << se);
    CHECK(se < 0.01);
    CHECK(std::abs(mean - f.loss) < 4 * se);
    CHECK(f.unigram_loss - f.loss > 10 * se);  // the two references are told apart
    INFO("unigram loss " << f.unigram_loss << ", entropy of the sampled tokens " << plug_in);
    CHECK(std::abs(plug_in - f.unigram_loss) < 0.01);
  };
  MarkovChain<ExactSampling> exact(c);
  check(exact);
  MarkovChain<FastSampling> fast(c);
  check(fast);
}

TEST_CASE("next_token_floor, stationary_entropy: bad input is named", "[floors][next_token]") {
  MarkovChainConfig c;
  c.states = 100;
  c.order = 3;
  c.cache_bytes = 1 << 20;  // rows on demand
  const MarkovChain<ExactSampling> big(c);
  check_throws<InvalidArgument>([&] { next_token_floor(big); },
                                "V^(n+1) row entries for V = 100, n = 3 (got 100000000");
  check_throws<InvalidArgument>([&] { stationary_entropy(big); }, "max_row_entries");
  c.states = 6;
  c.order = 1;
  const MarkovChain<ExactSampling> small(c);
  check_throws<InvalidArgument>([&] { next_token_floor(small, 1); },
                                "sequence length (got 1, expected >= 2");
  FloorLimits few;
  few.max_direct_contexts = 0;
  few.max_power_iterations = 2;
  check_throws<NumericalError>([&] { stationary_entropy(small, few); }, "after 2 power iterations");
  auto negative = [](std::span<const std::int32_t> ctx, double* p) {
    p[0] = 0.2, p[1] = 0.3, p[2] = 0.5;
    if (ctx[0] == 2) p[0] = 0.6, p[1] = -0.1;
  };
  check_throws<DataError>([&] { next_token_floor(test_chain(3, 1, uniform(3), negative), 4); },
                          "row of context (2) entry 1 (got -0.1");
  auto leaky = [](std::span<const std::int32_t>, double* p) { p[0] = p[1] = p[2] = 0.3; };
  check_throws<DataError>([&] { stationary_entropy(test_chain(3, 1, uniform(3), leaky)); },
                          "row of context (0) sum (got 0.8999");
  auto good = [](std::span<const std::int32_t>, double* p) { p[0] = p[1] = 0.5; };
  check_throws<InvalidArgument>([&] { next_token_floor(test_chain(2, 1, uniform(3), good), 4); },
                                "initial distribution length (got 3, expected 2)");
  check_throws<DataError>(
      [&] {
        next_token_floor(test_chain(2, 1, {0.5, 0.6}, good), 4);
      },
      "initial distribution sum");
  check_throws<InvalidArgument>([&] { next_token_floor(test_chain(2, 0, uniform(2), good), 4); },
                                "order (got 0");
}

// ---------------------------------------------------------------------------------------------
// Forward-dynamics floor
// ---------------------------------------------------------------------------------------------

TEST_CASE("forward_dynamics_floor: equals the numpy oracle on the generator's data",
          "[floors][forward_dynamics]") {
  int cases = 0;
  for (const auto& b : golden::read("floors.txt")) {
    if (b.kind != "fd_floor") continue;
    MdpConfig c;
    c.states = b.i("states");
    c.actions = b.i("actions");
    c.policy_temperature = b.d("policy_temperature");
    c.transition_temperature = b.d("transition_temperature");
    c.trajectories = b.i("trajectories");
    c.length = b.i("length");
    INFO("S=" << c.states << " A=" << c.actions << " tau_T=" << c.transition_temperature);
    SyntheticMdp<ExactSampling> mdp(c);
    const auto N = static_cast<std::size_t>(mdp.size());
    std::vector<std::int32_t> s(N), a(N), s2(N);
    mdp.generate(0, c.trajectories, s, a, s2);
    const IndexTables tables(c.states, c.actions, b.i("state_dim"), b.i("action_dim"));
    const std::vector<double> counts = pair_counts(s, a, c.states, c.actions);
    REQUIRE(counts == golden::numbers<double>(b.at("counts")));  // the same data set
    const DynamicsFloor f = forward_dynamics_floor(mdp, tables.states(), s, a);
    CHECK(f.weight == static_cast<double>(N));
    CHECK(f.floor == Approx(b.d("floor")).epsilon(kRowTolerance));
    CHECK(f.constant_loss == Approx(b.d("constant")).epsilon(kRowTolerance));
    const std::vector<double> ones(counts.size(), 1.0);
    const DynamicsFloor u = forward_dynamics_floor(mdp, tables.states(), ones);
    CHECK(u.floor == Approx(b.d("uniform_floor")).epsilon(kRowTolerance));
    CHECK(u.constant_loss == Approx(b.d("uniform_constant")).epsilon(kRowTolerance));
    const DynamicsFloor e = empirical_forward_dynamics_floor(tables.states(), c.actions, s, a, s2);
    CHECK(e.floor == Approx(b.d("empirical_floor")).epsilon(kDataTolerance));
    CHECK(e.constant_loss == Approx(b.d("empirical_constant")).epsilon(kDataTolerance));
    ++cases;
  }
  CHECK(cases == 4);
}

TEST_CASE("forward_dynamics_floor: closed forms", "[floors][forward_dynamics]") {
  const Index S = 6, A = 3;
  const IndexTables tables(S, A, 4, 2);
  const Mat<double> phi = tables.states().cast<double>();
  std::vector<double> w(static_cast<std::size_t>(S * A));
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 1.0 + static_cast<double>(i % 4);
  SECTION("deterministic s' = (s + 2a) mod S: floor 0, constant = variance of the image") {
    auto next = [](std::int32_t s, std::int32_t a) { return (s + 2 * a) % S; };
    const auto mdp = test_mdp(S, A, [&](std::int32_t s, std::int32_t a, double* p) {
      for (Index j = 0; j < S; ++j) p[j] = j == next(s, a) ? 1.0 : 0.0;
    });
    const DynamicsFloor f = forward_dynamics_floor(mdp, tables.states(), w);
    CHECK(f.floor == 0.0);
    // Variance of phi(s') with s' drawn by weight: computed here from its definition.
    RowVec<double> mean = RowVec<double>::Zero(4);
    double W = 0;
    for (Index s = 0; s < S; ++s)
      for (Index a = 0; a < A; ++a) {
        const double wi = w[static_cast<std::size_t>(s * A + a)];
        mean += wi * phi.row(next(static_cast<std::int32_t>(s), static_cast<std::int32_t>(a)));
        W += wi;
      }
    mean /= W;
    double var = 0;
    for (Index s = 0; s < S; ++s)
      for (Index a = 0; a < A; ++a)
        var += w[static_cast<std::size_t>(s * A + a)] / W *
               (phi.row(next(static_cast<std::int32_t>(s), static_cast<std::int32_t>(a))) - mean)
                   .squaredNorm();
    CHECK(f.constant_loss == Approx(var / 4).epsilon(1e-14));
    CHECK(f.constant_loss > 0.1);
    // A data set of that map: the empirical floor is 0 as well.
    std::vector<std::int32_t> s, a, s2;
    for (int i = 0; i < 100; ++i) {
      s.push_back(i % S);
      a.push_back((i / S) % A);
      s2.push_back(next(s.back(), a.back()));
    }
    const DynamicsFloor e = empirical_forward_dynamics_floor(tables.states(), A, s, a, s2);
    CHECK(e.floor == Approx(0.0).margin(1e-30));
    CHECK(e.constant_loss > 0.1);
  }
  SECTION("s' independent of (s, a): floor = constant = the variance of phi under the row") {
    const std::vector<double> q{0.3, 0.05, 0.25, 0.1, 0.2, 0.1};
    const auto mdp = test_mdp(S, A, [&](std::int32_t, std::int32_t, double* p) {
      for (Index j = 0; j < S; ++j) p[j] = q[static_cast<std::size_t>(j)];
    });
    const DynamicsFloor f = forward_dynamics_floor(mdp, tables.states(), w);
    RowVec<double> mean = RowVec<double>::Zero(4);
    for (Index j = 0; j < S; ++j) mean += q[static_cast<std::size_t>(j)] * phi.row(j);
    double var = 0;
    for (Index j = 0; j < S; ++j)
      var += q[static_cast<std::size_t>(j)] * (phi.row(j) - mean).squaredNorm();
    CHECK(f.floor == Approx(var / 4).epsilon(1e-14));
    CHECK(f.constant_loss == Approx(var / 4).epsilon(1e-14));
  }
  SECTION("the synthetic MDP with tau_T = inf: floor = constant") {
    MdpConfig c;
    c.states = S;
    c.actions = A;
    c.transition_temperature = HUGE_VAL;
    const SyntheticMdp<ExactSampling> mdp(c);
    const DynamicsFloor f = forward_dynamics_floor(mdp, tables.states(), w);
    CHECK(f.floor == Approx(f.constant_loss).epsilon(1e-14));
  }
  SECTION("a peaky MDP: 0 < floor < constant") {
    MdpConfig c;
    c.states = S;
    c.actions = A;
    c.transition_temperature = 0.1;
    const SyntheticMdp<ExactSampling> mdp(c);
    const DynamicsFloor f = forward_dynamics_floor(mdp, tables.states(), w);
    CHECK(f.floor > 0.0);
    CHECK(f.floor < 0.5 * f.constant_loss);
  }
}

TEST_CASE("forward_dynamics_floor: a large generated data set's own floor approaches it",
          "[floors][forward_dynamics]") {
  // 20,000 transitions over 18 pairs: the empirical floor (per-pair means of the data) is
  // within sampling error of the model floor with the data's counts (measured 0.05%, constant
  // predictor 0.5%).
  MdpConfig c;
  c.states = 6;
  c.actions = 3;
  c.transition_temperature = 0.2;
  c.trajectories = 40;
  c.length = 500;
  SyntheticMdp<ExactSampling> mdp(c);
  const auto N = static_cast<std::size_t>(mdp.size());
  std::vector<std::int32_t> s(N), a(N), s2(N);
  mdp.generate(0, c.trajectories, s, a, s2);
  const IndexTables tables(c.states, c.actions, 5, 2);
  const DynamicsFloor f = forward_dynamics_floor(mdp, tables.states(), s, a);
  const DynamicsFloor e = empirical_forward_dynamics_floor(tables.states(), c.actions, s, a, s2);
  INFO("model floor " << f.floor << " / " << f.constant_loss << ", data " << e.floor << " / "
                      << e.constant_loss);
  CHECK(e.floor == Approx(f.floor).epsilon(0.03));
  CHECK(e.constant_loss == Approx(f.constant_loss).epsilon(0.03));
  CHECK(f.constant_loss - f.floor > 0.1 * f.floor);  // the gap is larger than the tolerance
}

TEST_CASE("forward_dynamics_floor: bad input is named", "[floors][forward_dynamics]") {
  const Index S = 4, A = 2;
  const IndexTables tables(S, A, 3, 2);
  MdpConfig c;
  c.states = S;
  c.actions = A;
  const SyntheticMdp<ExactSampling> mdp(c);
  const std::vector<double> w(static_cast<std::size_t>(S * A), 1.0);
  check_throws<InvalidArgument>(
      [&] { forward_dynamics_floor(mdp, tables.states(), std::span(w).first(5)); },
      "weights length (got 5, expected states * actions = 8)");
  std::vector<double> bad = w;
  bad[3] = -1;
  check_throws<InvalidArgument>([&] { forward_dynamics_floor(mdp, tables.states(), bad); },
                                "weight of pair 3 (got -1");
  const std::vector<double> zeros(w.size(), 0.0);
  check_throws<InvalidArgument>([&] { forward_dynamics_floor(mdp, tables.states(), zeros); },
                                "sum of weights (got 0");
  const IndexTables other(S + 1, A, 3, 2);
  check_throws<InvalidArgument>([&] { forward_dynamics_floor(mdp, other.states(), w); },
                                "state vector rows (got 5, expected 4)");
  const std::vector<std::int32_t> s{0, 1, 4}, a{0, 1, 1}, a2{0, 1}, empty, s2{0, 1, 2};
  check_throws<OutOfRange>([&] { forward_dynamics_floor(mdp, tables.states(), s, a); },
                           "state id at row 2 (got 4, expected in [0, 4))");
  check_throws<InvalidArgument>([&] { forward_dynamics_floor(mdp, tables.states(), s, a2); },
                                "actions length (got 2, expected 3)");
  check_throws<InvalidArgument>([&] { pair_counts(empty, empty, S, A); }, "transitions (got 0");
  const std::vector<std::int32_t> ok{0, 1, 3}, far{0, 1, 7};
  check_throws<OutOfRange>(
      [&] { empirical_forward_dynamics_floor(tables.states(), A, ok, a, far); },
      "next state id at row 2 (got 7");
  check_throws<InvalidArgument>(
      [&] { empirical_forward_dynamics_floor(tables.states(), A, ok, a, a2); },
      "next_states length (got 2, expected 3)");
  const auto leaky = test_mdp(S, A, [](std::int32_t, std::int32_t, double* p) {
    for (Index j = 0; j < S; ++j) p[j] = 0.2;
  });
  check_throws<DataError>([&] { forward_dynamics_floor(leaky, tables.states(), w); },
                          "row sum of P(. | 0, 0) (got 0.8");
}
