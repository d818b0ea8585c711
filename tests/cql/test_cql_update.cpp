// CQL update and critic pre-training: PyTorch oracles (tools/cql_oracle.py), finite-difference
// gradient checks, and the initialisation of the networks (docs/reference.md sections 5, 6.1).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "oracle_file.hpp"
#include "synthrl/algo/cql/learner.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"

using namespace synthrl;

namespace {

const std::string kOracle = std::string(SYNTHRL_TEST_DATA_DIR) + "/cql/update_oracle.txt";
const std::string kVariantsOracle =
    std::string(SYNTHRL_TEST_DATA_DIR) + "/cql/update_variants_oracle.txt";
const std::string kPretrainOracle =
    std::string(SYNTHRL_TEST_DATA_DIR) + "/cql/forward_dynamics_oracle.txt";

// The config of the oracle case whose arrays are named p + ... (p = "" for the default case,
// which leaves the switches at their defaults).
CqlConfig oracle_config(const cqltest::OracleFile& f, int threads, const std::string& p = "") {
  const auto& d = f.get(p + "config.dims");
  CqlConfig c;
  c.obs_dim = static_cast<Index>(d(0, 0));
  c.act_dim = static_cast<Index>(d(0, 1));
  const Index hid = static_cast<Index>(d(0, 2));
  c.critic_hidden = {hid, hid};
  c.actor_hidden = {hid, hid};
  c.batch = static_cast<Index>(d(0, 3));
  c.cql_n_actions = static_cast<Index>(d(0, 4));
  c.discount = f.scalar(p + "config.discount");
  c.soft_target_tau = f.scalar(p + "config.tau");
  c.policy_lr = c.qf_lr = c.alpha_lr = f.scalar(p + "config.lr");
  c.min_q_weight = f.scalar(p + "config.min_q_weight");
  c.target_entropy = f.scalar(p + "config.target_entropy");
  c.cql_temp = f.scalar(p + "config.cql_temp");
  if (f.has(p + "config.backup_entropy"))
    c.backup_entropy = f.scalar(p + "config.backup_entropy") != 0.0;
  if (f.has(p + "config.automatic_entropy"))
    c.automatic_entropy = f.scalar(p + "config.automatic_entropy") != 0.0;
  if (f.has(p + "config.fixed_alpha")) c.fixed_alpha = f.scalar(p + "config.fixed_alpha");
  c.threads = threads;
  return c;
}

std::string param_key(std::string_view module, std::string_view name) {
  if (module == "log_alpha") return "log_alpha";
  return std::string(module) + "." + std::string(name);
}

template <class Learner>
void load_init(Learner& L, const cqltest::OracleFile& f, const std::string& p = "") {
  L.visit_modules([&](std::string_view mod, auto& m) {
    m.visit_params([&](std::string_view name, auto& value, auto&) {
      const auto& src = f.get(p + "init." + param_key(mod, name));
      REQUIRE(src.rows() == value.rows());
      REQUIRE(src.cols() == value.cols());
      value = src.template cast<typename std::decay_t<decltype(value)>::Scalar>();
    });
  });
}

template <class T>
void load_step(const cqltest::OracleFile& f, int step, CqlBatch<T>& b, CqlNoise<T>& nz,
               const std::string& p = "") {
  const std::string t = p + "step" + std::to_string(step) + ".";
  b.obs = f.get(t + "obs").cast<T>();
  b.act = f.get(t + "act").cast<T>();
  b.next_obs = f.get(t + "next_obs").cast<T>();
  b.rew = f.get(t + "rew").col(0).cast<T>();
  b.done = f.get(t + "done").col(0).cast<T>();
  nz.eps_pi = f.get(t + "eps_pi").cast<T>();
  nz.eps_next = f.get(t + "eps_next").cast<T>();
  nz.rand_act = f.get(t + "rand_act").cast<T>();
  nz.eps_cur = f.get(t + "eps_cur").cast<T>();
  nz.eps_nxt = f.get(t + "eps_nxt").cast<T>();
}

// max over elements of |a - b| / (|b| + floor), floor = max(atol, 1e-3 * max|b|): relative to
// the element, with a floor relative to the tensor (and an absolute one for float, where sums
// that cancel, like a bias gradient of O(1e-3) made of O(5) CQL terms, lose digits).
template <class A>
double rel_err(const A& a, const Mat<double>& b, double atol = 1e-12) {
  const double floor = std::max(atol, 1e-3 * b.cwiseAbs().maxCoeff());
  double worst = 0;
  for (Index i = 0; i < b.rows(); ++i)
    for (Index j = 0; j < b.cols(); ++j)
      worst = std::max(
          worst, std::abs(static_cast<double>(a(i, j)) - b(i, j)) / (std::abs(b(i, j)) + floor));
  return worst;
}

// Every update of the oracle case p: losses, first-update gradients, parameters after each
// update. A case without config.q_max has no clamp (PlainTarget, or SafeQTarget at +inf).
template <class T, class Target = SafeQTarget>
void run_oracle_case(const cqltest::OracleFile& f, const std::string& p, int threads, double tol,
                     double atol, double grad_tol) {
  INFO("oracle case '" << p << "', threads " << threads);
  Rng rng(0);
  CqlLearner<T, CqlH, Target> L(oracle_config(f, threads, p), rng);
  load_init(L, f, p);
  if constexpr (BoundedTargetRule<Target>) {
    L.set_q_max(f.has(p + "config.q_max") ? f.scalar(p + "config.q_max")
                                          : std::numeric_limits<double>::infinity());
  } else {
    REQUIRE_FALSE(f.has(p + "config.q_max"));
  }
  CqlBatch<T> b;
  CqlNoise<T> nz;
  const int steps = static_cast<int>(f.get(p + "config.dims")(0, 5));
  for (int s = 0; s < steps; ++s) {
    load_step(f, s, b, nz, p);
    const std::string t = p + "step" + std::to_string(s) + ".";
    const CqlStats st = L.compute_gradients(b, nz);
    INFO("step " << s);
    CHECK(st.alpha_loss == Approx(f.scalar(t + "out.alpha_loss")).epsilon(tol));
    CHECK(st.policy_loss == Approx(f.scalar(t + "out.policy_loss")).epsilon(tol));
    CHECK(st.qf1_loss == Approx(f.scalar(t + "out.qf1_loss")).epsilon(tol));
    CHECK(st.qf2_loss == Approx(f.scalar(t + "out.qf2_loss")).epsilon(tol));
    CHECK(st.cql1 == Approx(f.scalar(t + "out.cql1")).epsilon(tol));
    CHECK(st.cql2 == Approx(f.scalar(t + "out.cql2")).epsilon(tol));
    CHECK(st.alpha == Approx(f.scalar(t + "out.alpha")).epsilon(tol));
    CHECK(st.log_pi == Approx(f.scalar(t + "out.log_pi_mean")).epsilon(tol));
    if (s == 0) {
      // Gradients of the first update, every tensor (target networks have none).
      L.visit_modules([&](std::string_view mod, auto& m) {
        if (mod.substr(0, 6) == "target") return;
        m.visit_params([&](std::string_view name, auto&, auto& grad) {
          const std::string key = p + "grad0." + param_key(mod, name);
          INFO(key);
          CHECK(rel_err(grad, f.get(key), atol) < grad_tol);
        });
      });
    }
    L.apply_gradients();
    L.visit_modules([&](std::string_view mod, auto& m) {
      m.visit_params([&](std::string_view name, auto& value, auto&) {
        const std::string key = t + "after." + param_key(mod, name);
        INFO(key);
        CHECK(rel_err(value, f.get(key), atol) < tol);
      });
    });
  }
}

template <class T>
void run_oracle(int threads, double tol, double atol, double grad_tol) {
  run_oracle_case<T>(cqltest::OracleFile(kOracle), "", threads, tol, atol, grad_tol);
}

}  // namespace

TEST_CASE("CqlLearner: three updates match the PyTorch oracle (double)", "[cql][oracle]") {
  run_oracle<double>(2, 1e-9, 1e-12, 1e-9);
}

TEST_CASE("CqlLearner: three updates match the PyTorch oracle (float, one lane)", "[cql][oracle]") {
  // float: parameters to 1e-4; gradients to 1e-3 (one bias gradient is a 1e-3 sum of O(5) terms).
  run_oracle<float>(1, 1e-4, 1e-4, 1e-3);
}

TEST_CASE("CqlLearner: entropy backup, fixed alpha and CQL temperatures match the oracle",
          "[cql][oracle]") {
  // backup_entropy: y = min(y', q_max) - alpha log pi(a'|s'); fixed_alpha: alpha = 0.3 in the
  // policy loss and the backup, no alpha loss or step; cql_temp 0.5 and 2. Tolerances as for
  // the default case.
  const cqltest::OracleFile f(kVariantsOracle);
  for (const char* p : {"backup_entropy.", "fixed_alpha.", "cql_temp_0.5.", "cql_temp_2."}) {
    run_oracle_case<double>(f, p, 2, 1e-9, 1e-12, 1e-9);
    run_oracle_case<float>(f, p, 1, 1e-4, 1e-4, 1e-3);
  }
}

TEST_CASE("CqlLearner with PlainTarget: updates without a clamp match the oracle",
          "[cql][oracle]") {
  const cqltest::OracleFile f(kVariantsOracle);
  run_oracle_case<double, PlainTarget>(f, "plain_target.", 2, 1e-9, 1e-12, 1e-9);
  run_oracle_case<float, PlainTarget>(f, "plain_target.", 1, 1e-4, 1e-4, 1e-3);
  run_oracle_case<double, SafeQTarget>(f, "plain_target.", 1, 1e-9, 1e-12, 1e-9);  // q_max +inf
}

namespace {

// Pre-training steps of the oracle on the given minibatch rows: loss, both critics' gradients
// (the Q heads' are zero) and parameters after each step.
template <class T>
void run_pretrain_oracle(int threads, double tol, double atol, double grad_tol) {
  INFO("threads " << threads);
  const cqltest::OracleFile f(kPretrainOracle);
  const auto& d = f.get("config.dims");
  const auto dim = [&](int k) { return static_cast<Index>(d(0, k)); };
  CqlConfig c;
  c.obs_dim = dim(0);
  c.act_dim = dim(1);
  c.critic_hidden = c.actor_hidden = {dim(2), dim(2)};
  c.qf_lr = f.scalar("config.lr");
  c.threads = threads;
  Rng rng(0);
  CqlLearner<T> L(c, rng);
  for (int i = 0; i < 2; ++i) {
    L.critic(i).visit_params([&](std::string_view name, auto& value, auto&) {
      value = f.get("init.qf" + std::to_string(i + 1) + "." + std::string(name)).cast<T>();
    });
  }
  const auto ids = [&](const std::string& name) {
    const auto& m = f.get(name);
    std::vector<std::int32_t> v(static_cast<std::size_t>(m.size()));
    for (Index k = 0; k < m.size(); ++k)
      v[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(m(0, k));
    return v;
  };
  const std::vector<std::int32_t> s = ids("states"), a = ids("actions"), s2 = ids("next_states");
  // The tables hold float32 values (the oracle rounds them), so these casts are exact.
  const Mat<float> st = f.get("state_table").cast<float>();
  const Mat<float> at = f.get("action_table").cast<float>();
  ForwardDynamicsConfig pc;
  pc.batch = dim(3);
  pc.threads = threads;
  ForwardDynamicsPretrainer<T> pre(L.critic(0), L.critic(1), L.q_optimizer(), {s, a, s2, &st, &at},
                                   pc);
  for (int step = 0; step < static_cast<int>(dim(4)); ++step) {
    const std::string t = "step" + std::to_string(step) + ".";
    INFO("step " << step);
    const auto& r = f.get(t + "rows");
    std::vector<Index> rows(static_cast<std::size_t>(r.size()));
    for (Index k = 0; k < r.size(); ++k)
      rows[static_cast<std::size_t>(k)] = static_cast<Index>(r(0, k));
    CHECK(pre.step(rows) == Approx(f.scalar(t + "loss")).epsilon(tol));
    for (int i = 0; i < 2; ++i) {
      const std::string q = "qf" + std::to_string(i + 1) + ".";
      L.critic(i).visit_params([&](std::string_view name, auto& value, auto& grad) {
        INFO(q << name);
        CHECK(rel_err(grad, f.get(t + "grad." + q + std::string(name)), atol) < grad_tol);
        CHECK(rel_err(value, f.get(t + "after." + q + std::string(name)), atol) < tol);
      });
    }
  }
}

}  // namespace

TEST_CASE("ForwardDynamicsPretrainer: three steps match the PyTorch oracle", "[cql][oracle]") {
  run_pretrain_oracle<double>(2, 1e-9, 1e-12, 1e-9);
  run_pretrain_oracle<float>(1, 1e-4, 1e-4, 1e-3);
}

namespace {

// Sample statistics of a set of parameters expected to be U(-bound, bound): every |v| <= bound,
// the largest within 12 / n of it (a smaller bound fails), mean and variance (bound^2 / 3)
// within 5 standard errors (Var(v^2) / E[v^2]^2 = 4/5 for a uniform).
void check_uniform(const std::vector<double>& v, double bound) {
  const double n = static_cast<double>(v.size());
  double mean = 0, sq = 0, largest = 0;
  for (double x : v) {
    mean += x;
    sq += x * x;
    largest = std::max(largest, std::abs(x));
  }
  mean /= n;
  const double var = sq / n - mean * mean, want_var = bound * bound / 3.0;
  INFO("n " << v.size() << ", bound " << bound << ", largest " << largest << ", mean " << mean
            << ", variance " << var << " (want " << want_var << ")");
  CHECK(largest <= bound);
  CHECK(largest >= bound * (1.0 - 12.0 / n));
  CHECK(std::abs(mean) <= 5.0 * std::sqrt(want_var / n));
  CHECK(std::abs(var / want_var - 1.0) <= 5.0 * std::sqrt(0.8 / n));
}

}  // namespace

TEST_CASE("CqlLearner: networks start from the reference's initialisation", "[cql][init]") {
  // Hidden layers: PyTorch's default (kaiming_uniform(a = sqrt(5)) weights = U(+-1/sqrt(fan_in)),
  // biases U(+-1/sqrt(fan_in))); Q head, next-obs head and the actor's last layer:
  // xavier_uniform(gain 0.01) = U(+-0.01 sqrt(6 / (fan_in + fan_out))), zero bias; targets copy
  // the critics; log alpha 0; log-std multiplier and offset at their configured values.
  // Pooled over 16 learners; every fan_in differs from its fan_out.
  CqlConfig c;
  c.obs_dim = 11;
  c.act_dim = 6;
  c.critic_hidden = c.actor_hidden = {256, 128};
  c.log_std_multiplier_init = 0.7;
  c.log_std_offset_init = -0.4;
  std::map<std::string, std::vector<double>> pooled;  // "critic.fc0.weight", "policy.fc0.bias"
  std::map<std::string, Index> fan_in, fan_out;       // by weight name
  int learners = 0, targets_equal = 0;
  for (std::uint64_t seed = 1; seed <= 16; ++seed, ++learners) {
    Rng rng(seed);
    CqlLearner<double> L(c, rng);
    const auto collect = [&](const std::string& module, auto& m) {
      std::vector<double> all;
      m.visit_params([&](std::string_view name, auto& value, auto&) {
        const std::string key = module + "." + std::string(name);
        if (key.size() > 7 && key.substr(key.size() - 7) == ".weight") {
          fan_in[key] = value.cols();
          fan_out[key] = value.rows();
        }
        pooled[key].insert(pooled[key].end(), value.data(), value.data() + value.size());
        all.insert(all.end(), value.data(), value.data() + value.size());
      });
      return all;
    };
    for (int i = 0; i < 2; ++i) {
      const std::vector<double> q = collect("critic", L.critic(i));
      std::vector<double> t;
      L.target(i).visit_params([&](std::string_view, auto& value, auto&) {
        t.insert(t.end(), value.data(), value.data() + value.size());
      });
      targets_equal += q == t ? 1 : 0;
    }
    collect("policy", L.actor());
    CHECK(L.log_alpha().value(0) == 0.0);
  }
  CHECK(targets_equal == 2 * learners);
  const auto ends = [](const std::string& k, const std::string& suffix) {
    return k.size() >= suffix.size() && k.substr(k.size() - suffix.size()) == suffix;
  };
  int checked = 0;
  for (const auto& [key, values] : pooled) {
    CAPTURE(key);
    const bool head = key.find("last_fc_layer") != std::string::npos ||
                      key.find("hidden_to_next_obs") != std::string::npos;
    if (ends(key, ".weight")) {
      const double fi = static_cast<double>(fan_in.at(key));
      const double fo = static_cast<double>(fan_out.at(key));
      REQUIRE(fi != fo);
      check_uniform(values, head ? 0.01 * std::sqrt(6.0 / (fi + fo)) : 1.0 / std::sqrt(fi));
      ++checked;
    } else if (ends(key, ".bias")) {
      const std::string weight = key.substr(0, key.size() - 4) + "weight";
      if (head) {
        CHECK(*std::max_element(values.begin(), values.end()) == 0.0);
        CHECK(*std::min_element(values.begin(), values.end()) == 0.0);
      } else {
        check_uniform(values, 1.0 / std::sqrt(static_cast<double>(fan_in.at(weight))));
      }
      ++checked;
    } else {
      const double want = ends(key, "multiplier") ? 0.7 : -0.4;
      CHECK(values == std::vector<double>(values.size(), want));
    }
  }
  CHECK(checked == 14);  // weights and biases: 4 critic layers (next-obs head too), 3 actor
}

namespace {

struct FdSetup {
  CqlConfig cfg;
  CqlBatch<double> b;
  CqlNoise<double> nz;
  FdSetup() {
    cfg.obs_dim = 3;
    cfg.act_dim = 2;
    cfg.critic_hidden = {8, 7};
    cfg.actor_hidden = {6, 8};
    cfg.batch = 5;
    cfg.cql_n_actions = 2;
    cfg.threads = 1;
    Rng rng(7);
    b.resize(cfg.batch, cfg.obs_dim, cfg.act_dim);
    rng.fill_normal(b.obs, 0.0, 1.0);
    rng.fill_normal(b.next_obs, 0.0, 1.0);
    rng.fill_uniform(b.act, -0.999, 0.999);
    for (Index i = 0; i < cfg.batch; ++i) {
      b.rew(i) = rng.normal();
      b.done(i) = i % 3 == 0 ? 1.0 : 0.0;
    }
    nz.resize(cfg.batch, cfg.act_dim, cfg.cql_n_actions);
    nz.draw(rng);
  }
};

// Larger-than-default weights so Q values and log-std are far from trivial.
template <class L>
void scramble(L& learner, std::uint64_t seed) {
  Rng rng(seed);
  learner.visit_modules([&](std::string_view, auto& m) {
    m.visit_params([&](std::string_view, auto& value, auto&) {
      for (Index i = 0; i < value.size(); ++i) value.data()[i] = rng.normal(0.0, 0.6);
    });
  });
}

// Max relative error of the analytical gradient of `loss` with respect to the parameters of
// the modules accepted by `which`, by central differences.
template <class Learner, class Which, class Loss>
double fd_check(Learner& L, FdSetup& s, Which which, Loss loss, int* checked) {
  L.compute_gradients(s.b, s.nz);
  std::vector<std::pair<double*, double>> coords;  // (parameter entry, analytical gradient)
  L.visit_modules([&](std::string_view mod, auto& m) {
    if (!which(mod)) return;
    m.visit_params([&](std::string_view, auto& value, auto& grad) {
      for (Index i = 0; i < value.size(); ++i)
        coords.emplace_back(value.data() + i, grad.data()[i]);
    });
  });
  const double h = 1e-6;
  double worst = 0;
  for (auto& [p, ana] : coords) {
    const double keep = *p;
    *p = keep + h;
    const double up = loss(L.compute_gradients(s.b, s.nz));
    *p = keep - h;
    const double dn = loss(L.compute_gradients(s.b, s.nz));
    *p = keep;
    const double num = (up - dn) / (2 * h);
    worst = std::max(worst, std::abs(num - ana) / std::max({1.0, std::abs(num), std::abs(ana)}));
  }
  *checked = static_cast<int>(coords.size());
  return worst;
}

}  // namespace

TEST_CASE("CqlLearner: critic, actor and alpha gradients match central differences",
          "[cql][gradcheck]") {
  FdSetup s;
  Rng rng(3);
  CqlLearner<double> L(s.cfg, rng);
  scramble(L, 11);
  L.hard_update_targets();
  L.visit_modules([&](std::string_view mod, auto& m) {  // targets differ from the critics
    if (mod.substr(0, 6) != "target") return;
    m.visit_params([&](std::string_view, auto& value, auto&) { value.array() *= 0.9; });
  });
  // Safe-Q bound inside the range of the targets so the clamp is active for some rows.
  L.set_q_max(L.compute_gradients(s.b, s.nz).target_q);
  int n = 0;
  SECTION("critic loss (TD + CQL) w.r.t. both critics") {
    const double err = fd_check(
        L, s, [](std::string_view m) { return m == "qf1" || m == "qf2"; },
        [](const CqlStats& st) { return st.qf1_loss + st.qf2_loss + st.cql1 + st.cql2; }, &n);
    CHECK(n > 200);
    CHECK(err < 1e-6);
  }
  SECTION("critic loss without importance sampling") {
    L.regulariser().importance_sampling = false;
    const double err = fd_check(
        L, s, [](std::string_view m) { return m == "qf1" || m == "qf2"; },
        [](const CqlStats& st) { return st.qf1_loss + st.qf2_loss + st.cql1 + st.cql2; }, &n);
    CHECK(err < 1e-6);
  }
  SECTION("actor loss w.r.t. the policy (incl. log-std multiplier and offset)") {
    const double err = fd_check(
        L, s, [](std::string_view m) { return m == "policy"; },
        [](const CqlStats& st) { return st.policy_loss; }, &n);
    CHECK(n > 100);
    CHECK(err < 1e-6);
  }
  SECTION("alpha loss w.r.t. log alpha") {
    const double err = fd_check(
        L, s, [](std::string_view m) { return m == "log_alpha"; },
        [](const CqlStats& st) { return st.alpha_loss; }, &n);
    CHECK(n == 1);
    CHECK(err < 1e-6);
  }
}

TEST_CASE("CqlLearner: one and two lanes give bit-identical updates", "[cql]") {
  FdSetup s;
  s.cfg.critic_hidden = {16, 16};
  auto run = [&](int threads) {
    CqlConfig c = s.cfg;
    c.threads = threads;
    Rng rng(5);
    CqlLearner<float> L(c, rng);
    CqlBatch<float> b;
    b.obs = s.b.obs.cast<float>();
    b.next_obs = s.b.next_obs.cast<float>();
    b.act = s.b.act.cast<float>();
    b.rew = s.b.rew.cast<float>();
    b.done = s.b.done.cast<float>();
    CqlNoise<float> nz;
    nz.resize(c.batch, c.act_dim, c.cql_n_actions);
    Rng nrng(9);
    for (int k = 0; k < 5; ++k) {
      nz.draw(nrng);
      L.update(b, nz);
    }
    std::vector<float> out;
    L.visit_modules([&](std::string_view, auto& m) {
      m.visit_params([&](std::string_view, auto& value, auto&) {
        out.insert(out.end(), value.data(), value.data() + value.size());
      });
    });
    return out;
  };
  CHECK(run(1) == run(2));
}

TEST_CASE("CqlLearner: bad shapes and a NaN loss are rejected before any change", "[cql]") {
  FdSetup s;
  Rng rng(1);
  CqlLearner<double> L(s.cfg, rng);
  CqlBatch<double> bad = s.b;
  bad.obs.resize(s.cfg.batch, s.cfg.obs_dim + 1);
  CHECK_THROWS_AS(L.update(bad, s.nz), InvalidArgument);
  CqlBatch<double> nan = s.b;
  nan.rew(2) = std::nan("");
  const Mat<double> before = L.critic(0).net().layer(0).weight();
  CHECK_THROWS_AS(L.update(nan, s.nz), NumericalError);
  CHECK(L.critic(0).net().layer(0).weight() == before);
  CqlConfig c = s.cfg;
  c.cql_n_actions = 0;
  CHECK_THROWS_AS(CqlLearner<double>(c, rng), InvalidArgument);
}

TEST_CASE("FusedMlp: row blocks and weight gradients handed to the other lane give one lane's bits",
          "[cql]") {
  // Three set-ups against a network run on one lane without a side: (a) the other lane serves
  // from the start (a phase with one task), (b) each lane runs one network and helps the other
  // when done, (c) a side without a second lane (every piece runs in place).
  const std::vector<Index> shallow{9}, deep{64, 48, 5};
  detail::TwoLane two_lanes(2), one_lane(1);
  detail::LaneHelp help;
  for (const Index N : {200, 600, 1100}) {
    const Index g = N * 53 / 60, dx_row0 = N / 2, dx_col0 = 4;
    for (const Index out : {1, 3}) {
      for (const auto* hidden : {&shallow, &deep}) {
        CAPTURE(N, out, hidden->size());
        Rng r0(5), r1(5), r2(5), r3(5), rng(6);
        FusedMlp<float> ref(7, *hidden, out, r0), a(7, *hidden, out, r1), b(7, *hidden, out, r2),
            c(7, *hidden, out, r3);
        Mat<float> x(N, 7), dy(N, out);
        rng.fill_normal(x, 0.0, 1.0);
        rng.fill_normal(dy, 0.0, 1.0);
        for (auto* net : {&ref, &a, &b, &c}) net->zero_grad();
        ref.forward(x);
        ref.backward(dy, g, dx_row0, dx_col0);
        help.run(
            two_lanes, [&](auto& side) { a.forward(x, &side); }, [](auto&) {});
        help.run(
            two_lanes, [&](auto& side) { a.backward(dy, g, dx_row0, dx_col0, &side); },
            [](auto&) {});
        help.run(
            two_lanes, [&](auto& side) { b.forward(x, &side); },
            [&](auto& side) { c.forward(x, &side); });
        help.run(
            two_lanes, [&](auto& side) { b.backward(dy, g, dx_row0, dx_col0, &side); },
            [&](auto& side) { c.backward(dy, g, dx_row0, dx_col0, &side); });
        const auto same_as_ref = [&](FusedMlp<float>& net) {
          CHECK(ref.output() == net.output());
          for (std::size_t k = 0; k <= hidden->size(); ++k) {
            CAPTURE(k);
            CHECK(ref.layer(k).weight_grad() == net.layer(k).weight_grad());
            CHECK(ref.layer(k).bias_grad() == net.layer(k).bias_grad());
          }
          CHECK(ref.input_grad() == net.input_grad());
        };
        for (auto* net : {&a, &b, &c}) same_as_ref(*net);
        c.zero_grad();
        help.run(
            one_lane, [&](auto& side) { c.forward(x, &side); }, [](auto&) {});
        help.run(
            one_lane, [&](auto& side) { c.backward(dy, g, dx_row0, dx_col0, &side); },
            [](auto&) {});
        same_as_ref(c);
        for (std::size_t k = 0; k <= hidden->size(); ++k)
          CHECK(ref.layer(k).weight_grad().cwiseAbs().maxCoeff() > 0.0f);
      }
    }
  }
}
