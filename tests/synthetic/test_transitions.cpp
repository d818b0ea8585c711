// Transition sources: the synthetic MDP, IID transitions, identity and mapping targets.
#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <sstream>

#include "golden.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/softmax.hpp"

using namespace synthrl;

TEST_CASE("softmax_torch_f32: bit-identical to torch's float32 exp and softmax",
          "[synthetic][mdp]") {
  int rows = 0, exps = 0;
  for (const auto& b : golden::read("mdp.txt")) {
    for (const auto& [key, rest] : b.lines) {
      if (key == "softmax") {
        std::istringstream is(rest);
        Index n;
        double tau;
        std::uint32_t seed;
        is >> n >> tau >> seed;
        std::vector<double> u(static_cast<std::size_t>(n));
        np::RandomState rs(seed);
        rs.rand(u.data(), n);
        std::vector<float> p(u.size());
        softmax_torch_f32(u.data(), p.data(), n, tau);
        INFO("n=" << n << " tau=" << tau << " seed=" << seed);
        for (Index j = 0; j < n; ++j) {
          std::uint32_t bits;
          is >> bits;
          REQUIRE(std::bit_cast<std::uint32_t>(p[static_cast<std::size_t>(j)]) == bits);
        }
        ++rows;
      } else if (key == "exp") {
        std::istringstream is(rest);
        std::string pair;
        while (is >> pair) {
          const auto colon = pair.find(':');
          const auto x =
              std::bit_cast<float>(static_cast<std::uint32_t>(std::stoul(pair.substr(0, colon))));
          const auto want = static_cast<std::uint32_t>(std::stoul(pair.substr(colon + 1)));
          INFO("x=" << x);
          REQUIRE(std::bit_cast<std::uint32_t>(expf_sleef(x)) == want);
          ++exps;
        }
      }
    }
  }
  CHECK(rows == 24);
  CHECK(exps == 2500);
}

TEST_CASE("SyntheticMdp: exact mode reproduces the reference generator", "[synthetic][mdp]") {
  int cases = 0;
  for (const auto& b : golden::read("mdp.txt")) {
    if (b.kind != "mdp") continue;
    MdpConfig c;
    c.states = b.i("states");
    c.actions = b.i("actions");
    c.trajectories = b.i("trajectories");
    c.length = b.i("length");
    c.policy_temperature = b.d("policy_temperature");
    c.transition_temperature = b.d("transition_temperature");
    c.start = b.at("start") == "fixed" ? MdpStart::fixed : MdpStart::random;
    c.threads = 1 + cases % 2;
    INFO("S=" << c.states << " A=" << c.actions << " J=" << c.trajectories << " T=" << c.length
              << " tau=" << c.policy_temperature << "/" << c.transition_temperature
              << " start=" << b.at("start"));
    SyntheticMdp<ExactSampling> mdp(c);
    const auto N = static_cast<std::size_t>(mdp.size());
    std::vector<std::int32_t> s(N), a(N), s2(N);
    mdp.generate(0, c.trajectories, s, a, s2);
    for (std::size_t r = 0; r < b.rows.size(); ++r) {
      INFO("transition " << r);
      REQUIRE(s[r] == b.rows[r][0]);
      REQUIRE(a[r] == b.rows[r][1]);
      REQUIRE(s2[r] == b.rows[r][2]);
    }
    std::uint64_t h = golden::kFnvOffset;
    long long sum = 0;
    for (std::size_t i = 0; i < N; ++i) {
      for (std::int32_t v : {s[i], a[i], s2[i]}) {
        h = golden::fnv1a_update(h, v);
        sum += v;
      }
    }
    CHECK(sum == b.i("sum"));
    CHECK(h == b.u("fnv"));
    ++cases;
  }
  CHECK(cases == 14);
}

#include "synthrl/synthetic/transitions.hpp"

TEST_CASE("IidTransitions and IndexTables: reproduce numpy's RandomState draws",
          "[synthetic][iid]") {
  int n_iid = 0, n_tab = 0, n_map = 0;
  for (const auto& b : golden::read("mdp.txt")) {
    if (b.kind == "iid_transitions") {
      IidTransitionsConfig c;
      c.states = b.i("states");
      c.actions = b.i("actions");
      c.count = b.i("count");
      c.seed = static_cast<std::uint32_t>(b.u("seed"));
      IidTransitions<ExactSampling> g(c);
      std::uint64_t h = golden::kFnvOffset;
      long long sum = 0;
      for (Index i = 0; i < c.count; ++i) {
        const auto k = static_cast<std::size_t>(i);
        for (std::int32_t v : {g.states()[k], g.actions()[k], g.next_states()[k]}) {
          h = golden::fnv1a_update(h, v);
          sum += v;
        }
      }
      for (std::size_t r = 0; r < b.rows.size(); ++r) {
        CHECK(g.states()[r] == b.rows[r][0]);
        CHECK(g.actions()[r] == b.rows[r][1]);
        CHECK(g.next_states()[r] == b.rows[r][2]);
      }
      CHECK(sum == b.i("sum"));
      CHECK(h == b.u("fnv"));
      ++n_iid;
    } else if (b.kind == "tables") {
      IndexTables t(b.i("states"), b.i("actions"), b.i("state_dim"), b.i("action_dim"),
                    static_cast<std::uint32_t>(b.u("seed")));
      for (const auto& [key, rest] : b.lines) {
        if (key != "state_row" && key != "action_row") continue;
        const auto v = golden::numbers<std::uint64_t>(rest);
        const Mat<float>& m = key == "state_row" ? t.states() : t.actions();
        const auto row = static_cast<Index>(v[0]);
        REQUIRE(static_cast<Index>(v.size()) == m.cols() + 1);
        for (Index j = 0; j < m.cols(); ++j)
          CHECK(std::bit_cast<std::uint32_t>(m(row, j)) == v[static_cast<std::size_t>(j) + 1]);
      }
      CHECK(t.states().cast<double>().sum() == Approx(b.d("state_sum")).epsilon(1e-12));
      CHECK(t.actions().cast<double>().sum() == Approx(b.d("action_sum")).epsilon(1e-12));
      ++n_tab;
    } else if (b.kind == "pair_mapping") {
      const auto want = golden::numbers<std::int64_t>(b.at("map"));
      const auto m =
          make_pair_map(b.i("states"), b.i("actions"), static_cast<std::uint32_t>(b.u("seed")));
      REQUIRE(m.size() == want.size());
      for (std::size_t i = 0; i < m.size(); ++i) CHECK(m[i] == want[i]);
      ++n_map;
    }
  }
  CHECK(n_iid == 2);
  CHECK(n_tab == 3);
  CHECK(n_map == 1);
}

#include "synthrl/synthetic/detail/mt_prefix.hpp"

TEST_CASE("mt_first_doubles: equals seed(k) then random_sample() for many seeds",
          "[synthetic][mdp]") {
  std::vector<std::uint32_t> seeds;
  for (std::uint32_t k = 0; k < 3000; ++k) seeds.push_back(k * 2654435761u);
  seeds.push_back(0xFFFFFFFFu);
  seeds.push_back(1000);
  std::vector<double> got(seeds.size());
  detail::mt_first_doubles(seeds.data(), got.data(), static_cast<Index>(seeds.size()));
  np::RandomState rs(0);
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    rs.seed(seeds[i]);
    REQUIRE(got[i] == rs.random_sample());
  }
}
