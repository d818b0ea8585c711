// The Decision Transformer's action-head seam (algo/dt/heads.hpp, `DtActionHead`): heads written
// outside the library plug into DecisionTransformer and DtTrainer. One reproduces the library's
// LinearActionHead bit for bit; one with a hidden layer learns a window.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/trainer.hpp"
#include "synthrl/algo/dt/trajectories.hpp"
#include "synthrl/nn/activations.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/params.hpp"

using namespace synthrl;

namespace {

// p = tanh(h W^T + b), written here from nn::Linear: the math of LinearActionHead.
template <class T>
class UserLinearHead {
 public:
  static constexpr bool kTied = false;
  UserLinearHead(Index C, Index A, Rng& rng) : fc_(C, A, rng) {}
  template <class Tokens>
  const Mat<T>& forward(Tokens&, Eigen::Ref<const Mat<T>> h) {
    return tanh_.forward(fc_.forward(h));
  }
  template <class Tokens>
  const Mat<T>& backward(Tokens&, Eigen::Ref<const Mat<T>> dp) {
    return fc_.backward(tanh_.backward(dp));
  }
  void zero_grad() { fc_.zero_grad(); }
  template <class F>
  void visit_params(F&& f) {
    fc_.visit_params(prefixed(f, "predict_action."));
  }

 private:
  Linear<T> fc_;
  Tanh<T> tanh_;
};

// p = tanh(W2 relu(W1 h + b1) + b2): a head with a hidden layer of C units.
template <class T>
class MlpHead {
 public:
  static constexpr bool kTied = false;
  MlpHead(Index C, Index A, Rng& rng) : fc1_(C, C, rng), fc2_(C, A, rng) {}
  template <class Tokens>
  const Mat<T>& forward(Tokens&, Eigen::Ref<const Mat<T>> h) {
    return tanh_.forward(fc2_.forward(relu_.forward(fc1_.forward(h))));
  }
  template <class Tokens>
  const Mat<T>& backward(Tokens&, Eigen::Ref<const Mat<T>> dp) {
    return fc1_.backward(relu_.backward(fc2_.backward(tanh_.backward(dp))));
  }
  void zero_grad() {
    fc1_.zero_grad();
    fc2_.zero_grad();
  }
  template <class F>
  void visit_params(F&& f) {
    fc1_.visit_params(prefixed(f, "head.fc1."));
    fc2_.visit_params(prefixed(f, "head.fc2."));
  }

 private:
  Linear<T> fc1_, fc2_;
  ReLU<T> relu_;
  Tanh<T> tanh_;
};

static_assert(DtActionHead<UserLinearHead, double> && DtActionHead<MlpHead, double>);

// Four trajectories, S = 2, A = 1, actions a smooth function of the state.
DtTrajectories<double> toy_data() {
  const Index N = 24;
  Mat<double> obs(N, 2), act(N, 1);
  std::vector<double> rew;
  std::vector<std::uint8_t> term(N, 0), tout(N, 0);
  for (Index i = 0; i < N; ++i) {
    obs(i, 0) = 0.1 * static_cast<double>(i % 6);
    obs(i, 1) = static_cast<double>(i / 6) - 1.5;
    act(i, 0) = 0.6 * std::sin(2.0 * obs(i, 0) + obs(i, 1));
    rew.push_back(1.0 + 0.1 * static_cast<double>(i % 6));
  }
  for (Index e = 0; e < 4; ++e) tout[static_cast<std::size_t>(6 * e + 5)] = 1;
  return DtTrajectories<double>(obs, act, rew, term, tout, 10.0);
}

DtModelConfig tiny_model() {
  DtModelConfig mc;
  mc.state_dim = 2;
  mc.act_dim = 1;
  mc.max_timestep = 8;
  mc.gpt.n_embd = 8;
  mc.gpt.n_layer = 1;
  mc.gpt.n_head = 2;
  return mc;
}

DtTrainConfig train_config() {
  DtTrainConfig tc;
  tc.batch = 8;
  tc.context = 3;
  tc.warmup = 1;
  tc.lr = 3e-3;
  tc.clip_norm = 1.0;
  tc.seed = 9;
  return tc;
}

template <template <class> class Head>
std::vector<double> losses(int updates) {
  const auto data = toy_data();
  Rng rng(4);
  DecisionTransformer<double, LnThenTimestep, Head> m(tiny_model(), rng);
  const DtTrainConfig tc = train_config();
  AdamW<double> opt = make_dt_optimizer(m, tc);
  DtTrainer<DecisionTransformer<double, LnThenTimestep, Head>> t(m, opt, tc);
  std::vector<double> out;
  for (int k = 0; k < updates; ++k) out.push_back(t.step(data));
  return out;
}

}  // namespace

TEST_CASE("A user head with LinearActionHead's math trains bit for bit like it", "[dt][head]") {
  const std::vector<double> user = losses<UserLinearHead>(25),
                            builtin = losses<LinearActionHead>(25);
  REQUIRE(user.size() == builtin.size());
  for (std::size_t k = 0; k < user.size(); ++k) {
    CAPTURE(k);
    CHECK(user[k] == builtin[k]);
  }
  CHECK(user.back() < user.front());
}

TEST_CASE("A user head with a hidden layer learns the windows", "[dt][head]") {
  const std::vector<double> l = losses<MlpHead>(300);
  INFO("first " << l.front() << " last " << l.back());
  CHECK(l.back() < 0.2 * l.front());
  // Not the linear head in disguise: its course differs from the first update on.
  CHECK(l[1] != losses<LinearActionHead>(2)[1]);
}
