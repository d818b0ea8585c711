// Learning checks with a known answer: a short pre-training run reaches the analytic floor of
// its objective (synthetic/next_token_floor.hpp, synthetic/forward_dynamics_floor.hpp) and ends
// clearly below the no-learning reference. Hidden from the unit run ([.learning]); ctest runs
// them as pretrain.floor_learning_*. Fixed seeds, one lane: deterministic.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "synthrl/algo/cql/critic.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"
#include "synthrl/algo/pretrain/next_token.hpp"
#include "synthrl/nn/gpt_lm.hpp"
#include "synthrl/nn/params.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/synthetic/forward_dynamics_floor.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/next_token_floor.hpp"
#include "synthrl/synthetic/transitions.hpp"

using namespace synthrl;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

TEST_CASE("GPT next-token pre-training reaches the Markov chain's floor",
          "[learning][next_token][.learning]") {
  // V = 8, n = 2, tau = 0.1, L = 32: floor L* = 1.0551 nats (entropy rate 1.0432; the first
  // positions have shorter contexts), unigram loss 2.0567 (gap 1.00). 1-layer GPT, C = 32.
  // Measured (Release, 2 shared cores): first loss 2.0867, held-out cross-entropy 1.0655 after
  // 2,000 updates of 16 sequences, 0.010 above the floor (allowed 0.03); 1.2-1.7 s.
  MarkovChainConfig mc;
  mc.states = 8;
  mc.order = 2;
  mc.temperature = 0.1;
  mc.length = 32;
  mc.batch = 32;
  mc.streams = 8;
  MarkovChain<ExactSampling> chain(mc);
  const NextTokenFloor floor = next_token_floor(chain);
  const double gap = floor.unigram_loss - floor.loss;
  INFO("floor " << floor.loss << ", unigram loss " << floor.unigram_loss);
  const double rate = stationary_entropy(chain).entropy_rate;
  REQUIRE(gap > 0.5);  // peaky rows: the context is worth more than half a nat

  GptLmConfig lc;
  lc.vocab = mc.states;
  lc.positions = mc.length;
  lc.gpt.n_embd = 32;
  lc.gpt.n_layer = 1;
  lc.gpt.n_head = 2;
  lc.gpt.attn_pdrop = lc.gpt.resid_pdrop = lc.embd_pdrop = 0.0;
  Rng rng(5);
  GptLm<float> lm(lc, rng);
  NextTokenConfig nc;
  nc.lr = 3e-3;
  AdamW<float> opt = make_pretrain_optimizer(lm, nc);
  const std::int64_t updates = 2000;
  NextTokenTrainer<float> trainer(lm, opt, nc, LrSchedule::linear_warmup_decay(100, updates));
  StreamBatches<MarkovChain<ExactSampling>> train(chain, 16, mc.length);
  const auto t0 = std::chrono::steady_clock::now();
  double first = 0;
  for (std::int64_t k = 0; k < updates; ++k) {
    const double l = trainer.step(train);
    if (k == 0) first = l;
  }
  // Held-out sequences far from the training stream: 2,048 x 31 predicted tokens.
  MarkovChain<ExactSampling> held(mc);
  held.seek(1'000'000);
  StreamBatches<MarkovChain<ExactSampling>> test(held, 32, mc.length);
  const double ce = trainer.evaluate(test, 64);
  const double secs = seconds_since(t0);
  std::printf(
      "next-token: floor %.4f (entropy rate %.4f) unigram %.4f first %.4f held-out %.4f "
      "(%.1f s)\n",
      floor.loss, rate, floor.unigram_loss, first, ce, secs);
  INFO("first loss " << first << ", held-out cross-entropy " << ce << " (" << secs << " s)");
  CHECK(first > floor.unigram_loss);           // starts above both references
  CHECK(ce < floor.loss + 0.03);               // within 0.03 nats of the floor,
  CHECK(floor.unigram_loss - ce > 0.9 * gap);  // far below the context-free loss,
  CHECK(ce > floor.loss - 0.02);               // and not below the floor (SE ~0.003)
}

TEST_CASE("Forward-dynamics pre-training reaches the MDP's floor",
          "[learning][forward_dynamics][.learning]") {
  // S = 8, A = 4, tau_T = 0.05, dS = 6, 8,000 transitions: per-critic floor 0.0991 (the data
  // set's own 0.1012), constant predictor 0.2449 (gap 0.146). Two 64x64 critics, Adam 3e-3.
  // Measured (Release, 2 shared cores): first loss 0.3096 per critic, data-set MSE 0.1029 and
  // 0.1026 after 3,000 updates of 128, 0.004 above the floor (allowed 0.05 gap = 0.0073),
  // mean reported loss of the last 100 updates 0.1041; 0.2-0.4 s.
  MdpConfig mc;
  mc.states = 8;
  mc.actions = 4;
  mc.transition_temperature = 0.05;
  mc.trajectories = 20;
  mc.length = 400;
  SyntheticMdp<ExactSampling> mdp(mc);
  const auto N = static_cast<std::size_t>(mdp.size());
  std::vector<std::int32_t> s(N), a(N), s2(N);
  mdp.generate(0, mc.trajectories, s, a, s2);
  const Index dS = 6, dA = 3;
  const IndexTables tables(mc.states, mc.actions, dS, dA);
  const DynamicsFloor floor = forward_dynamics_floor(mdp, tables.states(), s, a);
  const DynamicsFloor data_floor =
      empirical_forward_dynamics_floor(tables.states(), mc.actions, s, a, s2);
  const double gap = floor.constant_loss - floor.floor;
  INFO("floor " << floor.floor << " (data " << data_floor.floor << "), constant "
                << floor.constant_loss);
  REQUIRE(gap > 0.5 * floor.constant_loss);  // peaky rows: (s, a) explains most of phi(s')

  Rng rng(3);
  CqlCritic<float> q1(dS, dA, {64, 64}, rng), q2(dS, dA, {64, 64}, rng);
  std::vector<ParamRef<float>> params = collect_params<float>(q1);
  for (auto& p : collect_params<float>(q2)) params.push_back(p);
  AdamConfig ac;
  ac.lr = 3e-3;
  Adam<float> opt(std::move(params), ac);
  ForwardDynamicsConfig fc;
  fc.batch = 128;
  fc.threads = 1;
  fc.seed = 7;
  const IndexedTransitions data{s, a, s2, &tables.states(), &tables.actions()};
  ForwardDynamicsPretrainer<float> pre(q1, q2, opt, data, fc);
  const int updates = 3000;
  const auto t0 = std::chrono::steady_clock::now();
  double first = 0, tail = 0;
  for (int k = 0; k < updates; ++k) {
    const double l = pre.step();  // the sum over the two critics
    if (k == 0) first = l;
    if (k >= updates - 100) tail += l / 100;
  }
  // Every transition of the data set, per critic (the trainer's loss without batch noise).
  Mat<float> x;
  tables.pair_vectors(s, a, x);
  Mat<float> y;
  tables.state_vectors(s2, y);
  double mse[2];
  CqlCritic<float>* critics[2] = {&q1, &q2};
  for (int c = 0; c < 2; ++c)
    mse[c] = static_cast<double>((critics[c]->forward_next_obs(x) - y).squaredNorm()) /
             static_cast<double>(y.size());
  const double secs = seconds_since(t0);
  std::printf(
      "forward dynamics: floor %.4f (data %.4f) constant %.4f first %.4f last-100 %.4f "
      "data MSE %.4f %.4f (%.1f s)\n",
      floor.floor, data_floor.floor, floor.constant_loss, first / 2, tail / 2, mse[0], mse[1],
      secs);
  INFO("first loss " << first / 2 << ", mean of the last 100 " << tail / 2 << ", data MSE "
                     << mse[0] << " " << mse[1] << " (" << secs << " s)");
  CHECK(first / 2 > floor.constant_loss);  // starts above both references
  for (double m : mse) {
    CHECK(m < floor.floor + 0.05 * gap);  // near the floor, far below the constant predictor
    CHECK(m >= data_floor.floor);         // no function of (s, a) beats the data's own floor
  }
  CHECK(std::abs(tail / 2 - floor.floor) < 0.1 * gap);  // what the trainer reports agrees
}
