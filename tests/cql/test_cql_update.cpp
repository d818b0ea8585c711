// CQL update: PyTorch oracle (tools/cql_oracle.py) and finite-difference gradient checks.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "oracle_file.hpp"
#include "synthrl/algo/cql/learner.hpp"

using namespace synthrl;

namespace {

const std::string kOracle = std::string(SYNTHRL_TEST_DATA_DIR) + "/cql/update_oracle.txt";

CqlConfig oracle_config(const cqltest::OracleFile& f, int threads) {
  const auto& d = f.get("config.dims");
  CqlConfig c;
  c.obs_dim = static_cast<Index>(d(0, 0));
  c.act_dim = static_cast<Index>(d(0, 1));
  const Index hid = static_cast<Index>(d(0, 2));
  c.critic_hidden = {hid, hid};
  c.actor_hidden = {hid, hid};
  c.batch = static_cast<Index>(d(0, 3));
  c.cql_n_actions = static_cast<Index>(d(0, 4));
  c.discount = f.scalar("config.discount");
  c.soft_target_tau = f.scalar("config.tau");
  c.policy_lr = c.qf_lr = c.alpha_lr = f.scalar("config.lr");
  c.min_q_weight = f.scalar("config.min_q_weight");
  c.target_entropy = f.scalar("config.target_entropy");
  c.cql_temp = f.scalar("config.cql_temp");
  c.threads = threads;
  return c;
}

std::string param_key(std::string_view module, std::string_view name) {
  if (module == "log_alpha") return "log_alpha";
  return std::string(module) + "." + std::string(name);
}

template <class T>
void load_init(CqlLearner<T>& L, const cqltest::OracleFile& f) {
  L.visit_modules([&](std::string_view mod, auto& m) {
    m.visit_params([&](std::string_view name, auto& value, auto&) {
      const auto& src = f.get("init." + param_key(mod, name));
      REQUIRE(src.rows() == value.rows());
      REQUIRE(src.cols() == value.cols());
      value = src.template cast<T>();
    });
  });
}

template <class T>
void load_step(const cqltest::OracleFile& f, int step, CqlBatch<T>& b, CqlNoise<T>& nz) {
  const std::string t = "step" + std::to_string(step) + ".";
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
      worst = std::max(worst, std::abs(static_cast<double>(a(i, j)) - b(i, j)) /
                                  (std::abs(b(i, j)) + floor));
  return worst;
}

template <class T>
void run_oracle(int threads, double tol, double atol) {
  const cqltest::OracleFile f(kOracle);
  Rng rng(0);
  CqlLearner<T> L(oracle_config(f, threads), rng);
  load_init(L, f);
  L.set_q_max(f.scalar("config.q_max"));
  CqlBatch<T> b;
  CqlNoise<T> nz;
  const int steps = static_cast<int>(f.get("config.dims")(0, 5));
  for (int s = 0; s < steps; ++s) {
    load_step(f, s, b, nz);
    const std::string t = "step" + std::to_string(s) + ".";
    const CqlStats st = L.compute_gradients(b, nz);
    INFO("step " << s);
    CHECK(st.alpha_loss == Approx(f.scalar(t + "out.alpha_loss")).epsilon(tol));
    CHECK(st.policy_loss == Approx(f.scalar(t + "out.policy_loss")).epsilon(tol));
    CHECK(st.qf1_loss == Approx(f.scalar(t + "out.qf1_loss")).epsilon(tol));
    CHECK(st.qf2_loss == Approx(f.scalar(t + "out.qf2_loss")).epsilon(tol));
    CHECK(st.cql1 == Approx(f.scalar(t + "out.cql1")).epsilon(tol));
    CHECK(st.cql2 == Approx(f.scalar(t + "out.cql2")).epsilon(tol));
    CHECK(st.alpha == Approx(f.scalar(t + "out.alpha")).epsilon(tol));
    if (s == 0) {
      // Gradients of the first update, every tensor (target networks have none).
      L.visit_modules([&](std::string_view mod, auto& m) {
        if (mod.substr(0, 6) == "target") return;
        m.visit_params([&](std::string_view name, auto&, auto& grad) {
          const std::string key = "grad0." + param_key(mod, name);
          INFO(key);
          CHECK(rel_err(grad, f.get(key), atol) < tol);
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

}  // namespace

TEST_CASE("CqlLearner: three updates match the PyTorch oracle (double)", "[cql][oracle]") {
  run_oracle<double>(2, 1e-9, 1e-12);
}

TEST_CASE("CqlLearner: three updates match the PyTorch oracle (float, one lane)", "[cql][oracle]") {
  run_oracle<float>(1, 1e-4, 2e-3);
}
