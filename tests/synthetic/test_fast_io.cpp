// Fast samplers and a user-written row sampler (statistics, determinism), streaming, bad input,
// and file round trips.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "synthrl/synthetic/csv_io.hpp"
#include "synthrl/synthetic/iid_tokens.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/token_tasks.hpp"
#include "synthrl/synthetic/transitions.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/synthetic/hdf5_io.hpp"
#endif

using namespace synthrl;

namespace {
// Pearson chi-square of observed counts against expected probabilities (cells with E < 5
// merged into one), returned with its degrees of freedom.
std::pair<double, double> chi_square(const std::vector<double>& counts,
                                     const std::vector<double>& p) {
  double n = 0;
  for (double c : counts) n += c;
  double chi = 0, small_o = 0, small_e = 0;
  int cells = 0;
  for (std::size_t j = 0; j < p.size(); ++j) {
    const double e = n * p[j];
    if (e < 5) {
      small_o += counts[j];
      small_e += e;
      continue;
    }
    chi += (counts[j] - e) * (counts[j] - e) / e;
    ++cells;
  }
  if (small_e >= 5) {
    chi += (small_o - small_e) * (small_o - small_e) / small_e;
    ++cells;
  }
  return {chi, cells - 1.0};
}
// Accept at ~5 sigma: chi2 with k dof has mean k and variance 2k.
bool chi_ok(std::pair<double, double> r) {
  return r.first < r.second + 5.0 * std::sqrt(2.0 * r.second);
}

double entropy(const std::vector<double>& p) {
  double h = 0;
  for (double x : p)
    if (x > 0) h -= x * std::log(x);
  return h;
}

template <class P>
void check_transitions_chi2(Index V, double tau, std::size_t budget = std::size_t{1} << 30) {
  MarkovChainConfig c;
  c.cache_bytes = budget;
  c.states = V;
  c.temperature = tau;
  c.length = 2048;
  c.batch = 64;
  c.threads = 2;
  MarkovChain<P> mc(c);
  TokenMat x(c.batch, c.length);
  std::vector<std::vector<double>> counts(static_cast<std::size_t>(V),
                                          std::vector<double>(static_cast<std::size_t>(V)));
  for (Index itr = 0; itr < 2; ++itr) {
    mc.generate_iteration(itr, x);
    for (Index r = 0; r < x.rows(); ++r)
      for (Index t = 1; t < x.cols(); ++t)
        counts[static_cast<std::size_t>(x(r, t - 1))][static_cast<std::size_t>(x(r, t))] += 1;
  }
  std::vector<double> p(static_cast<std::size_t>(V));
  double chi = 0, dof = 0;
  for (std::int32_t s = 0; s < V; ++s) {
    mc.transition_row(std::span<const std::int32_t>(&s, 1), p.data());
    const auto r = chi_square(counts[static_cast<std::size_t>(s)], p);
    chi += r.first;
    dof += r.second;
  }
  INFO("chi2 " << chi << " dof " << dof);
  CHECK(dof > 0);
  CHECK(chi_ok({chi, dof}));
}
}  // namespace

TEST_CASE("MarkovChain: transition counts fit the row probabilities (chi-square)",
          "[synthetic][stats]") {
  check_transitions_chi2<FastSampling>(10, 1.0);
  check_transitions_chi2<FastSampling>(20, 0.3);
  check_transitions_chi2<ExactSampling>(10, 0.5);
  // Rows that do not fit the budget: fast mode samples by rejection from the row streams,
  // exact mode rebuilds rows in a small cache.
  check_transitions_chi2<FastSampling>(20, 1.0, 2000);
  check_transitions_chi2<FastSampling>(12, 0.2, 1000);
  check_transitions_chi2<ExactSampling>(10, 1.0, 300);
}

TEST_CASE("MarkovChain: row entropy follows the temperature (4.57 nats at V=100, tau=1)",
          "[synthetic][stats]") {
  auto mean_entropy = [](double tau) {
    MarkovChainConfig c;
    c.temperature = tau;
    MarkovChain<ExactSampling> mc(c);
    std::vector<double> p(100);
    double h = 0;
    for (std::int32_t s = 0; s < 100; ++s) {
      mc.transition_row(std::span<const std::int32_t>(&s, 1), p.data());
      double sum = 0;
      for (double v : p) sum += v;
      CHECK(sum == Approx(1.0).epsilon(1e-12));
      h += entropy(p) / 100;
    }
    return h;
  };
  const double h1 = mean_entropy(1.0);
  CHECK(h1 == Approx(4.57).margin(0.01));
  const double h01 = mean_entropy(0.1), h10 = mean_entropy(10.0);
  CHECK(h01 < h1);
  CHECK(h1 < h10);
  CHECK(h10 < std::log(100.0));
  CHECK(mean_entropy(0.01) < 1.5);
}

TEST_CASE("MarkovChain: fast mode is deterministic for a seed, whatever the thread count",
          "[synthetic][stats]") {
  MarkovChainConfig c;
  c.batch = 16;
  c.length = 64;
  c.order = 2;
  c.threads = 1;
  MarkovChain<FastSampling> a(c);
  c.threads = 2;
  MarkovChain<FastSampling> b(c);
  c.seed = 667;
  MarkovChain<FastSampling> d(c);
  TokenMat x(16, 64), y(16, 64), z(16, 64);
  a.generate_iteration(3, x);
  b.generate_iteration(3, y);
  d.generate_iteration(3, z);
  CHECK(x == y);
  CHECK(x != z);
  // tokens in range
  CHECK(x.minCoeff() >= 0);
  CHECK(x.maxCoeff() < 100);
}

TEST_CASE("MarkovChain: next() streams the iterations in order and seek() resumes",
          "[synthetic][mc]") {
  MarkovChainConfig c;
  c.batch = 8;
  c.length = 32;
  MarkovChain<ExactSampling> mc(c);
  TokenMat it0(8, 32), it1(8, 32), s(5, 32), t(11, 32);
  mc.generate_iteration(0, it0);
  mc.generate_iteration(1, it1);
  mc.next(s);
  mc.next(t);
  CHECK(s == it0.topRows(5));
  CHECK(t.topRows(3) == it0.bottomRows(3));
  CHECK(t.bottomRows(8) == it1);
  TokenMat r(2, 32);
  mc.seek(7);
  mc.next(r);
  CHECK(r.row(0) == it0.row(7));
  CHECK(r.row(1) == it1.row(0));
}

namespace {
// IID tokens (uniform and softmax) and the MDP's action and next-state counts against their rows.
template <class P>
void check_iid_and_mdp_chi2() {
  for (auto dist : {IidDistribution::uniform, IidDistribution::softmax}) {
    IidTokensConfig c;
    c.states = 50;
    c.batch = 32;
    c.length = 512;
    c.distribution = dist;
    c.temperature = 0.5;
    IidTokens<P> g(c);
    TokenMat x(32, 512);
    g.generate_iteration(0, x);
    std::vector<double> counts(50);
    for (Index i = 0; i < x.size(); ++i) counts[static_cast<std::size_t>(x.data()[i])] += 1;
    CHECK(chi_ok(chi_square(counts, g.distribution())));
  }

  MdpConfig m;
  m.states = 10;
  m.actions = 10;
  m.trajectories = 50;
  m.length = 1000;
  m.policy_temperature = 0.5;
  m.transition_temperature = 0.5;
  SyntheticMdp<P> mdp(m);
  std::vector<std::int32_t> s(50000), a(50000), s2(50000);
  mdp.generate(0, 50, s, a, s2);
  std::vector<std::vector<double>> pa(10, std::vector<double>(10));
  std::vector<std::vector<double>> ps(100, std::vector<double>(10));
  for (std::size_t i = 0; i < s.size(); ++i) {
    pa[static_cast<std::size_t>(s[i])][static_cast<std::size_t>(a[i])] += 1;
    ps[static_cast<std::size_t>(s[i] * 10 + a[i])][static_cast<std::size_t>(s2[i])] += 1;
    if (i + 1 < s.size() && (i + 1) % 1000 != 0) CHECK(s[i + 1] == s2[i]);
  }
  std::vector<double> row(10);
  double chi = 0, dof = 0;
  for (std::int32_t st = 0; st < 10; ++st) {
    mdp.policy_row(st, row.data());
    auto r = chi_square(pa[static_cast<std::size_t>(st)], row);
    chi += r.first;
    dof += r.second;
    for (std::int32_t ac = 0; ac < 10; ++ac) {
      mdp.transition_row(st, ac, row.data());
      r = chi_square(ps[static_cast<std::size_t>(st * 10 + ac)], row);
      chi += r.first;
      dof += r.second;
    }
  }
  INFO("chi2 " << chi << " dof " << dof);
  CHECK(chi_ok({chi, dof}));
}

// A user's row sampler: cumulative sums, drawn by binary search of u * total.
struct CdfSampling {
  static constexpr const char* kName = "cdf";
  using Entry = double;
  static void build(const double* p, Index n, double* row) {
    double total = 0;
    for (Index j = 0; j < n; ++j) row[j] = total += p[j];
  }
  static std::int32_t draw(const double* row, Index n, Rng& rng) {
    const double u = rng.uniform() * row[n - 1];
    const auto j = std::upper_bound(row, row + n, u) - row;
    return static_cast<std::int32_t>(std::min<std::ptrdiff_t>(j, n - 1));
  }
};
struct NoDraw {
  static constexpr const char* kName = "no-draw";
  using Entry = double;
  static void build(const double*, Index, double*) {}
};
}  // namespace

TEST_CASE("IidTokens and SyntheticMdp: fast mode fits the distributions", "[synthetic][stats]") {
  check_iid_and_mdp_chi2<FastSampling>();
}

TEST_CASE("a user-written sampling policy drives every generator and fits the distributions",
          "[synthetic][stats]") {
  static_assert(SamplingPolicy<CdfSampling> && RowSampler<CdfSampling>);
  static_assert(!SamplingPolicy<NoDraw>);
  static_assert(kReferenceSampling<ExactSampling> && !kReferenceSampling<FastSampling>);
  check_transitions_chi2<CdfSampling>(10, 1.0);
  check_transitions_chi2<CdfSampling>(20, 0.3);
  check_transitions_chi2<CdfSampling>(12, 0.5, 1000);  // rows in a small cache, or by rejection
  check_iid_and_mdp_chi2<CdfSampling>();
  // Its own stream layout: deterministic for a seed and thread count, not FastSampling's bits.
  MarkovChainConfig c;
  c.batch = 16;
  c.length = 64;
  c.order = 2;
  MarkovChain<CdfSampling> a(c), b(c);
  MarkovChain<FastSampling> f(c);
  TokenMat x(16, 64), y(16, 64), z(16, 64);
  a.generate_iteration(1, x);
  b.generate_iteration(1, y);
  f.generate_iteration(1, z);
  CHECK(x == y);
  CHECK(x != z);
  IidTransitionsConfig t;
  t.count = 100;
  IidTransitions<CdfSampling> it(t);
  CHECK(it.states() == IidTransitions<FastSampling>(t).states());
}

TEST_CASE("alias tables: frequencies match p and zero-probability tokens never appear",
          "[synthetic][stats]") {
  std::vector<double> p = {0.5, 0.0, 0.2, 0.1, 0.0, 0.15, 0.05};
  std::vector<AliasEntry> t(p.size());
  std::vector<double> scratch;
  std::vector<std::int32_t> work;
  build_alias(p.data(), static_cast<Index>(p.size()), t.data(), scratch, work);
  Rng rng(5);
  std::vector<double> counts(p.size());
  for (int i = 0; i < 200000; ++i)
    counts[static_cast<std::size_t>(alias_draw(t.data(), p.size(), rng.bits()))] += 1;
  CHECK(counts[1] == 0);
  CHECK(counts[4] == 0);
  CHECK(chi_ok(chi_square(counts, p)));
  std::vector<double> bad = {0.5, -0.1};
  CHECK_THROWS_AS(build_alias(bad.data(), 2, t.data(), scratch, work), InvalidArgument);
}

TEST_CASE("synthetic generators: bad configurations throw with clear messages",
          "[synthetic][errors]") {
  auto mc = [](auto edit) {
    MarkovChainConfig c;
    edit(c);
    MarkovChain<ExactSampling> m(c);
  };
  CHECK_THROWS_WITH(mc([](auto& c) { c.states = 0; }),
                    "MarkovChain::MarkovChain: states (got 0, expected in [1, 2^31-1])");
  CHECK_THROWS_AS(mc([](auto& c) { c.order = 0; }), InvalidArgument);
  CHECK_THROWS_AS(mc([](auto& c) { c.temperature = 0; }), InvalidArgument);
  CHECK_THROWS_AS(mc([](auto& c) { c.temperature = -1; }), InvalidArgument);
  CHECK_THROWS_AS(mc([](auto& c) { c.temperature = std::nan(""); }), InvalidArgument);
  CHECK_THROWS_AS(mc([](auto& c) { c.temperature = INFINITY; }), InvalidArgument);
  CHECK_THROWS_WITH(
      mc([](auto& c) { c.batch = 100; }),
      "MarkovChain::MarkovChain: batch (got 100, expected a positive multiple of streams (8))");
  CHECK_THROWS_AS(mc([](auto& c) { c.length = 0; }), InvalidArgument);
  {
    MarkovChainConfig c;
    MarkovChain<ExactSampling> m(c);
    TokenMat wrong(3, 3);
    CHECK_THROWS_AS(m.generate_iteration(0, wrong), InvalidArgument);
    std::vector<double> p(100);
    const std::int32_t tok = 100;
    CHECK_THROWS_AS(m.transition_row(std::span<const std::int32_t>(&tok, 1), p.data()), OutOfRange);
  }
  auto mdp = [](auto edit) {
    MdpConfig c;
    edit(c);
    SyntheticMdp<ExactSampling> m(c);
  };
  CHECK_THROWS_AS(mdp([](auto& c) { c.states = 0; }), InvalidArgument);
  CHECK_THROWS_AS(mdp([](auto& c) { c.policy_temperature = 0; }), InvalidArgument);
  CHECK_THROWS_AS(mdp([](auto& c) {
                    c.states = 3000000;
                    c.actions = 3000000;
                  }),
                  InvalidArgument);
  CHECK_THROWS_AS(mdp([](auto& c) { c.trajectories = 5000000; }), InvalidArgument);
  CHECK_THROWS_AS(make_token_map(10, 5, 0), InvalidArgument);
  IidTokensConfig ic;
  ic.streams = 3;
  CHECK_THROWS_AS(IidTokens<ExactSampling>(ic), InvalidArgument);
  IidTransitionsConfig tc;
  tc.count = 0;
  CHECK_THROWS_AS(IidTransitions<ExactSampling>(tc), InvalidArgument);
  CHECK_THROWS_AS(IndexTables(10, 10, 0, 3), InvalidArgument);
}

TEST_CASE("IdentityTask and MappingTask: targets follow the inputs", "[synthetic][iid]") {
  IidTokensConfig c;
  c.states = 20;
  c.batch = 8;
  c.length = 16;
  IdentityTask<IidTokens<ExactSampling>> id{IidTokens<ExactSampling>(c)};
  MappingTask<IidTokens<ExactSampling>> mp(IidTokens<ExactSampling>(c), 50, 3);
  TokenMat x(8, 16), y(8, 16), x2(8, 16), y2(8, 16);
  id.next(x, y);
  CHECK(x == y);
  mp.next(x2, y2);
  CHECK(x2 == x);
  std::vector<int> seen(50);
  for (Index i = 0; i < x2.size(); ++i) {
    CHECK(y2.data()[i] == mp.map()[static_cast<std::size_t>(x2.data()[i])]);
    CHECK(y2.data()[i] < 50);
  }
  std::vector<std::int32_t> m = mp.map();
  std::sort(m.begin(), m.end());
  CHECK(std::adjacent_find(m.begin(), m.end()) == m.end());  // one-to-one

  IidTransitionsConfig tc;
  tc.states = 6;
  tc.actions = 4;
  tc.count = 100;
  MappingTransitions<IidTransitions<ExactSampling>> mt(IidTransitions<ExactSampling>(tc), 9);
  std::vector<std::int32_t> s(100), a(100), s2(100), ts(100), ta(100);
  mt.next(s, a, s2);
  mt.targets(s, a, ts, ta);
  for (std::size_t i = 0; i < 100; ++i) {
    const auto m2 = mt.map()[static_cast<std::size_t>(s[i] * 4 + a[i])];
    CHECK(ts[i] == m2 / 4);
    CHECK(ta[i] == m2 % 4);
  }
  IndexTables tab(6, 4, 3, 2);
  Mat<float> v;
  tab.pair_vectors(ts, ta, v);
  CHECK(v.cols() == 5);
  CHECK(v(0, 0) == tab.states()(ts[0], 0));
  CHECK(v(0, 4) == tab.actions()(ta[0], 1));
  CHECK(v.cwiseAbs().maxCoeff() <= 1.0f);
}

TEST_CASE("CSV files: written atomically, read back, malformed files rejected", "[synthetic][io]") {
  const auto dir = std::filesystem::temp_directory_path() / "synthrl_synthetic_io";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "tok.csv").string();
  TokenMat x(3, 4), y(3, 4);
  x << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12;
  y = x.array() + 100;
  {
    CsvSink sink(path);
    for (Index r = 0; r < 3; ++r) {
      sink.line(&x(r, 0), 4);
      sink.line(&y(r, 0), 4);
    }
    CHECK_FALSE(std::filesystem::exists(path));  // nothing visible before commit
    sink.commit();
  }
  auto d = read_token_csv(path, true);
  CHECK(d.tokens == x);
  CHECK(d.targets == y);
  CHECK(read_token_csv(path, false).tokens.rows() == 6);
  {
    std::ofstream bad(path);
    bad << "1,2,3\n4,x,6\n";
  }
  CHECK_THROWS_AS(read_token_csv(path), DataError);
  {
    std::ofstream bad(path);
    bad << "1,2,3\n4,5\n";
  }
  CHECK_THROWS_AS(read_token_csv(path), DataError);
  {
    std::ofstream bad(path);
    bad << "1,2,-3\n";
  }
  CHECK_THROWS_AS(read_token_csv(path), DataError);
  CHECK_THROWS_AS(read_token_csv((dir / "missing.csv").string()), IoError);
  {
    CsvSink sink((dir / "never.csv").string());
    sink.text("abc\n");
  }  // destroyed without commit
  CHECK_FALSE(std::filesystem::exists(dir / "never.csv"));
  CHECK_THROWS_AS(CsvSink("/nonexistent-dir/x.csv"), IoError);

  const std::string tp = (dir / "tr.csv").string();
  {
    CsvSink sink(tp);
    sink.text("trajectory,step,state,action,next_state\n");
    std::int32_t row[5] = {0, 0, 5, 6, 7};
    sink.line(row, 5);
    sink.commit();
  }
  auto t = read_transition_csv(tp);
  REQUIRE(t.states.size() == 1);
  CHECK(t.actions[0] == 6);
  CHECK(t.next_states[0] == 7);
  {
    std::ofstream bad(tp);
    bad << "state,action\n1,2\n";
  }
  CHECK_THROWS_AS(read_transition_csv(tp), DataError);
  std::filesystem::remove_all(dir);
}

#ifdef SYNTHRL_HAVE_HDF5
TEST_CASE("HDF5 files: tokens and transitions round trip with their attributes",
          "[synthetic][io]") {
  const auto dir = std::filesystem::temp_directory_path() / "synthrl_synthetic_h5";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "tok.h5").string();
  TokenMat x(2, 3), y;
  x << 1, 2, 3, 4, 5, 6;
  write_token_hdf5(
      path, x, y,
      {{"scheme", std::string("mc")}, {"states", std::int64_t{7}}, {"temperature", 0.5}});
  auto d = read_token_hdf5(path);
  CHECK(d.tokens == x);
  CHECK(d.targets.size() == 0);
  auto f = h5::File::open(path);
  CHECK(f.root().read_attr<std::int64_t>("states") == 7);
  CHECK(f.root().read_attr<double>("temperature") == 0.5);
  CHECK(f.root().read_attr<std::string>("scheme") == "mc");
  CHECK(f.root().read_attr<std::string>("synthrl_version") == kVersion);

  const std::string tp = (dir / "tr.h5").string();
  std::vector<std::int32_t> s = {1, 2}, a = {3, 0}, s2 = {2, 1};
  IndexTables tab(4, 4, 3, 2);
  Mat<float> obs;
  tab.state_vectors(s, obs);
  TransitionArrays arr{s, a, s2, {}, {}};
  arr.observations = &obs;
  write_transition_hdf5(tp, arr, {{"scheme", std::string("mdp")}});
  auto t = read_transition_hdf5(tp);
  CHECK(t.states == s);
  CHECK(t.actions == a);
  CHECK(t.next_states == s2);
  auto g = h5::File::open(tp);
  CHECK(g.root().dataset("observations").read_matrix<float>() == obs);
  std::filesystem::remove_all(dir);
}
#endif

TEST_CASE(
    "SyntheticMdp: next() streams trajectories in order, seek() resumes, threads do not matter",
    "[synthetic][mdp]") {
  MdpConfig c;
  c.states = 20;
  c.actions = 5;
  c.trajectories = 6;
  c.length = 7;
  c.start = MdpStart::random;
  SyntheticMdp<ExactSampling> one(c);
  c.threads = 2;
  SyntheticMdp<ExactSampling> two(c);
  const std::size_t N = 42;
  std::vector<std::int32_t> s(N), a(N), s2(N), t(N), b(N), t2(N);
  one.generate(0, 6, s, a, s2);
  two.generate(0, 6, t, b, t2);
  CHECK(s == t);
  CHECK(a == b);
  CHECK(s2 == t2);
  std::vector<std::int32_t> x(10), y(10), z(10);
  one.next(std::span(x).first(4), std::span(y).first(4), std::span(z).first(4));
  one.next(std::span(x).subspan(4), std::span(y).subspan(4), std::span(z).subspan(4));
  for (std::size_t i = 0; i < 10; ++i) {
    CHECK(x[i] == s[i]);
    CHECK(y[i] == a[i]);
    CHECK(z[i] == s2[i]);
  }
  one.seek(40);
  one.next(std::span(x).first(3), std::span(y).first(3), std::span(z).first(3));
  CHECK(x[0] == s[40]);
  CHECK(x[1] == s[41]);
  CHECK(x[2] == s[0]);  // wraps around after the last trajectory
  CHECK_THROWS_AS(one.generate(5, 2, s, a, s2), InvalidArgument);
}
