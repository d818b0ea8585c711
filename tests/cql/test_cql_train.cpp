// CQL training loop: run directory, bit-identical resume, pre-trained critics, bad input, and
// forward-dynamics pre-training.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "pendulum_data.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"
#include "synthrl/collect/collect.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/run/cql.hpp"

using namespace synthrl;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("synthrl_cql_test_" + name);
  fs::remove_all(p);
  return p;
}

CqlConfig tiny_config() {
  CqlConfig c;
  c.obs_dim = 3;
  c.act_dim = 1;
  c.critic_hidden = c.actor_hidden = {16, 16};
  c.batch = 32;
  c.updates = 60;
  c.eval_every = 20;
  c.eval_episodes = 1;
  c.seed = 4;
  c.threads = 2;
  return c;
}

std::vector<float> all_params(const fs::path& ckpt) {
  std::vector<float> out;
  Rng rng(0);
  CqlConfig c = tiny_config();
  CqlLearner<float> L(c, rng);
  CheckpointReader r(ckpt.string());
  L.visit_modules([&](std::string_view name, auto& m) { r.load_module(std::string(name), m); });
  L.visit_modules([&](std::string_view, auto& m) {
    m.visit_params([&](std::string_view, auto& v, auto&) {
      out.insert(out.end(), v.data(), v.data() + v.size());
    });
  });
  return out;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// progress.csv without the wall-clock column.
std::vector<std::vector<double>> progress_values(const RunDir& run) {
  std::vector<std::vector<double>> out;
  for (const auto& r : run.rows()) {
    std::vector<double> v{static_cast<double>(r.update)};
    for (const auto& [k, x] : r.values) v.push_back(x);
    out.push_back(v);
  }
  return out;
}

}  // namespace

TEST_CASE("run_cql: run directory contract and bit-identical resume", "[cql][resume]") {
  const Dataset ds = cqltest::pendulum_dataset(3, 11);
  AnyEnv env = make_env("pendulum");
  const CqlConfig cfg = tiny_config();
  const auto data = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
  CqlRunOptions opt;
  opt.env_name = "pendulum";

  const fs::path a = fresh_dir("full");
  RunDir run_a(a, false);
  const JsonObject sum_a = run_cql<float>(cfg, data, env, run_a, opt);
  for (const char* f : {"config.json", "progress.csv", "checkpoint.h5", "summary.json"})
    CHECK(fs::exists(a / f));
  CHECK(run_a.rows().size() == 3);
  CHECK(read_text(a / "summary.json").find("\"final\"") != std::string::npos);
  CHECK(CheckpointReader((a / "checkpoint.h5").string()).counter("update") == 60);

  // Interrupted after 40 updates (2 evaluations), then resumed to 60.
  const fs::path b = fresh_dir("resumed");
  {
    CqlConfig first = cfg;
    first.updates = 40;
    RunDir run_b(b, false);
    run_cql<float>(first, data, env, run_b, opt);
    CHECK(CheckpointReader((b / "checkpoint.h5").string()).counter("update") == 40);
  }
  CHECK_THROWS_AS(RunDir(b, false), InvalidArgument);  // refuses to overwrite without --resume
  RunDir run_b(b, true);
  CqlRunOptions ropt = opt;
  ropt.resume = true;
  run_cql<float>(cfg, data, env, run_b, ropt);
  CHECK(progress_values(run_b) == progress_values(run_a));
  CHECK(all_params(b / "checkpoint.h5") == all_params(a / "checkpoint.h5"));
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("run_cql: a NaN loss stops the run and keeps the last good checkpoint", "[cql]") {
  AnyEnv env = make_env("pendulum");
  CqlConfig cfg = tiny_config();
  cfg.updates = 20;
  const Dataset ds = cqltest::pendulum_dataset(2, 3);
  const auto good = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
  CqlRunOptions opt;
  opt.env_name = "pendulum";
  const fs::path d = fresh_dir("nan");
  {
    RunDir run(d, false);
    run_cql<float>(cfg, good, env, run, opt);
  }
  const auto before = all_params(d / "checkpoint.h5");
  auto bad = good;
  bad.rew.setConstant(3e38f);  // squared TD errors overflow to inf at the next update
  cfg.updates = 40;
  opt.resume = true;
  RunDir run(d, true);
  CHECK_THROWS_AS(run_cql<float>(cfg, bad, env, run, opt), NumericalError);
  CHECK(CheckpointReader((d / "checkpoint.h5").string()).counter("update") == 20);
  CHECK(all_params(d / "checkpoint.h5") == before);
  fs::remove_all(d);
}

TEST_CASE("CQL input checks: dims, architecture of an init checkpoint", "[cql]") {
  AnyEnv env = make_env("pendulum");
  const Dataset ds = cqltest::pendulum_dataset(1, 5);
  CqlConfig cfg = tiny_config();
  CqlConfig wrong = cfg;
  wrong.obs_dim = 4;
  CHECK_THROWS_AS(make_cql_data<float>(ds, env.action_low(), env.action_high(), wrong),
                  InvalidArgument);
  const auto data = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
  CHECK(data.act.cwiseAbs().maxCoeff() <= 0.999f);
  // A checkpoint whose critics have other hidden sizes is rejected with DataError.
  const fs::path d = fresh_dir("arch");
  fs::create_directories(d);
  {
    CqlConfig other = cfg;
    other.critic_hidden = {8, 8};
    Rng rng(1);
    CqlLearner<float> L(other, rng);
    CheckpointWriter w((d / "checkpoint.h5").string());
    w.add_module("qf1", L.critic(0));
    w.add_module("qf2", L.critic(1));
    w.commit();
  }
  Rng rng(2);
  CqlLearner<float> L(cfg, rng);
  CHECK_THROWS_AS(load_pretrained_critics(L, d / "checkpoint.h5", false), DataError);
  CHECK_THROWS_AS(load_pretrained_critics(L, d / "missing.h5", false), Error);
  fs::remove_all(d);
}

TEST_CASE("ForwardDynamicsPretrainer: loss falls, Q heads untouched, lanes agree, transfer",
          "[cql][pretrain]") {
  CqlConfig cfg = tiny_config();
  const Index S = 10, A = 10, N = 2000;
  Rng data_rng(8);
  std::vector<std::int32_t> s(N), a(N), s2(N);
  for (Index i = 0; i < N; ++i) {  // a deterministic next state: learnable
    s[i] = static_cast<std::int32_t>(data_rng.below(S));
    a[i] = static_cast<std::int32_t>(data_rng.below(A));
    s2[i] = (s[i] + a[i]) % S;
  }
  Mat<float> st(S, cfg.obs_dim), at(A, cfg.act_dim);
  data_rng.fill_uniform(st, -1.0, 1.0);
  data_rng.fill_uniform(at, -1.0, 1.0);
  auto run = [&](int threads, std::vector<float>* params, double* first, double* last) {
    CqlConfig c = cfg;
    c.threads = threads;
    c.qf_lr = 3e-3;
    c.critic_hidden = {32, 32};
    Rng rng(3);
    CqlLearner<float> L(c, rng);
    const Mat<float> head = L.critic(0).net().head().weight();
    ForwardDynamicsConfig pc;
    pc.batch = 64;
    pc.threads = threads;
    ForwardDynamicsPretrainer<float> pre(L.critic(0), L.critic(1), L.q_optimizer(),
                                         {s, a, s2, &st, &at}, pc);
    for (int k = 0; k < 500; ++k) {
      const double l = pre.step();
      if (k == 0) *first = l;
      *last = l;
    }
    CHECK(L.critic(0).net().head().weight() == head);  // Q head never moves
    L.hard_update_targets();
    CHECK(L.target(1).net().layer(0).weight() == L.critic(1).net().layer(0).weight());
    params->clear();
    L.visit_modules([&](std::string_view, auto& m) {
      m.visit_params([&](std::string_view, auto& v, auto&) {
        params->insert(params->end(), v.data(), v.data() + v.size());
      });
    });
  };
  std::vector<float> p1, p2;
  double f1 = 0, l1 = 0, f2 = 0, l2 = 0;
  run(1, &p1, &f1, &l1);
  run(2, &p2, &f2, &l2);
  CHECK(l1 < 0.7 * f1);  // 0.59 -> 0.36 in 500 updates
  CHECK(p1 == p2);
  CHECK(l1 == l2);
  // Ids outside the tables are rejected.
  std::vector<std::int32_t> bad = s;
  bad[5] = static_cast<std::int32_t>(S);
  Rng rng(3);
  CqlLearner<float> L(cfg, rng);
  CHECK_THROWS_AS(ForwardDynamicsPretrainer<float>(L.critic(0), L.critic(1), L.q_optimizer(),
                                                   {bad, a, s2, &st, &at}, {}),
                  OutOfRange);
}

TEST_CASE("CqlCritic: forward-dynamics gradient matches central differences", "[cql][gradcheck]") {
  Rng rng(5);
  CqlCritic<double> c(3, 2, {6, 5}, rng);
  // Non-trivial head weights.
  init_uniform(c.next_obs_head().weight(), -0.8, 0.8, rng);
  Mat<double> x(4, 5), R(4, 3);
  rng.fill_normal(x, 0.0, 1.0);
  rng.fill_normal(R, 0.0, 1.0);
  auto loss = [&] { return (c.forward_next_obs(x).array() * R.array()).sum(); };
  c.zero_grad();
  loss();
  c.backward_next_obs(R);
  std::vector<std::pair<double*, double>> coords;
  c.visit_params([&](std::string_view name, auto& v, auto& g) {
    if (name.find("last_fc_layer") != std::string_view::npos) {
      CHECK(g.cwiseAbs().maxCoeff() == 0.0);  // the Q head gets no gradient
      return;
    }
    for (Index i = 0; i < v.size(); ++i) coords.emplace_back(v.data() + i, g.data()[i]);
  });
  double worst = 0;
  for (auto& [p, ana] : coords) {
    const double keep = *p, h = 1e-6;
    *p = keep + h;
    const double up = loss();
    *p = keep - h;
    const double dn = loss();
    *p = keep;
    const double num = (up - dn) / (2 * h);
    worst = std::max(worst, std::abs(num - ana) / std::max({1.0, std::abs(num), std::abs(ana)}));
  }
  CHECK(coords.size() > 50);
  CHECK(worst < 1e-6);
}

TEST_CASE("CqlTrainer: beats the behaviour policy and untrained networks on Pendulum",
          "[cql][learning][.learning]") {
  // Data: `collect --env pendulum --kind medium --transitions 10000 --seed 0` (the scripted expert
  // mixed with uniform actions; 50 episodes), behaviour mean return -809.9.
  // Untrained networks (0 updates, the same 10-episode evaluation), seeds 0-11: -1325, -1202,
  // -1112, -1261, -1227, -1138, -1124, -1220, -1377, -1170, -1305, -1138 (mean -1217, best -1112).
  // Trained, 64-unit networks, one lane, score = mean of the evaluations after 3000 and 4000
  // updates; seeds 0-9: -308, -221, -205, -216, -261, -196, -249, -187, -170, -178.
  // Pass mark: behaviour + 300 = -510, which is 600 above the best untrained seed and 200 below
  // the worst trained one. About 7 s per seed in a Release build.
  CollectConfig cc;
  cc.kind = DatasetKind::Medium;
  cc.transitions = 10000;
  cc.seed = 0;
  const Dataset ds = collect_dataset([] { return make_env("pendulum"); }, "pendulum", cc);
  double behaviour = 0;
  for (const double r : ds.episode_returns()) behaviour += r;
  behaviour /= static_cast<double>(ds.episode_returns().size());
  REQUIRE(behaviour == Approx(-809.9).margin(0.1));
  const double pass = behaviour + 300.0;
  AnyEnv env = make_env("pendulum");
  for (const std::uint64_t seed : {0, 1}) {
    CqlConfig cfg;
    cfg.obs_dim = 3;
    cfg.act_dim = 1;
    cfg.critic_hidden = cfg.actor_hidden = {64, 64};
    cfg.seed = seed;
    cfg.threads = 1;
    const auto data = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
    CqlTrainer<float> tr(cfg, data);
    const double untrained = tr.evaluate(env, 10, 0);
    double score = 0;
    for (int u = 1; u <= 4000; ++u) {
      tr.step();
      if (u == 3000 || u == 4000) score += 0.5 * tr.evaluate(env, 10, u / 1000);
    }
    INFO("seed " << seed << ": untrained " << untrained << ", trained " << score << ", behaviour "
                 << behaviour);
    CHECK(untrained < pass);  // the pass mark is out of reach without learning
    CHECK(score > pass);
  }
}
