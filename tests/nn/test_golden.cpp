// Layers against PyTorch float64 autograd (tools/gen_nn_golden.py, tests/data/nn/*.txt).
// Tolerance: max-norm relative difference < 1e-10 for every output and gradient tensor
// (double precision; the two sides differ only in summation order).
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "golden.hpp"
#include "synthrl/nn/activations.hpp"
#include "synthrl/nn/gpt.hpp"
#include "synthrl/nn/layer_norm.hpp"
#include "synthrl/nn/losses.hpp"
#include "synthrl/nn/mlp.hpp"
#include "synthrl/nn/tanh_gaussian.hpp"

using namespace synthrl;
using synthrl::test::load_golden;
using synthrl::test::max_rel_diff;

namespace {
constexpr double kTol = 1e-10;
using Golden = std::map<std::string, Mat<double>>;

const Mat<double>& get(const Golden& g, const std::string& name) {
  const auto it = g.find(name);
  if (it == g.end()) FAIL("missing golden tensor " << name);
  return it->second;
}

// Copies golden tensors into a module's parameters by name; returns how many were set.
template <class M>
int load_params(M& m, const Golden& g, const std::string& prefix = "") {
  int n = 0;
  m.visit_params([&](std::string_view name, auto& value, auto&) {
    const Mat<double>& src = get(g, prefix + std::string(name));
    REQUIRE(src.size() == value.size());
    for (Index i = 0; i < src.size(); ++i) value.data()[i] = src.data()[i];
    ++n;
  });
  return n;
}

template <class M>
void check_grads(M& m, const Golden& g, const std::string& prefix) {
  m.visit_params([&](std::string_view name, auto&, auto& grad) {
    const Mat<double>& want = get(g, prefix + std::string(name));
    const Mat<double> got = Eigen::Map<const Mat<double>>(grad.data(), want.rows(), want.cols());
    INFO("gradient " << prefix << name);
    CHECK(max_rel_diff(got, want) < kTol);
  });
}
}  // namespace

TEST_CASE("Mlp: forward, MSE loss and all gradients match PyTorch", "[nn][golden]") {
  // PyTorch's nn.Sequential(Linear, ReLU, Linear, ReLU, Linear, Tanh): the Mlp, then a Tanh.
  // Its names "0.", "2.", "4." are the Mlp's "fc0.", "fc1.", "fc2.".
  const Golden g = load_golden("mlp.txt");
  Rng rng(0);
  Mlp<double> mlp(5, {7, 6}, 3, rng);
  Tanh<double> out;
  const auto torch_name = [](std::string_view name) {
    return std::to_string(2 * (name[2] - '0')) + std::string(name.substr(3));
  };
  int loaded = 0;
  mlp.visit_params([&](std::string_view name, auto& value, auto&) {
    const Mat<double>& src = get(g, torch_name(name));
    REQUIRE(src.size() == value.size());
    for (Index i = 0; i < src.size(); ++i) value.data()[i] = src.data()[i];
    ++loaded;
  });
  CHECK(loaded == 6);
  mlp.zero_grad();
  const Mat<double>& y = out.forward(mlp.forward(get(g, "x")));
  CHECK(max_rel_diff(y, get(g, "y")) < kTol);
  Mat<double> dy;
  const double loss = mse_loss<double>(y, get(g, "target"), dy);
  CHECK(loss == Approx(get(g, "loss")(0, 0)).epsilon(kTol));
  CHECK(max_rel_diff(mlp.backward(out.backward(dy)), get(g, "dx")) < kTol);
  mlp.visit_params([&](std::string_view name, auto&, auto& grad) {
    const Mat<double>& want = get(g, "grad." + torch_name(name));
    const Mat<double> got = Eigen::Map<const Mat<double>>(grad.data(), want.rows(), want.cols());
    INFO("gradient " << name);
    CHECK(max_rel_diff(got, want) < kTol);
  });
}

TEST_CASE("GptStack: 2-layer, 2-head stack matches PyTorch with and without padding",
          "[nn][golden][gpt]") {
  const Golden g = load_golden("gpt.txt");
  const Mat<double>& cfgv = get(g, "config");  // C, NH, NI, NL, B, T
  GptConfig cfg;
  cfg.n_embd = static_cast<Index>(cfgv(0, 0));
  cfg.n_head = static_cast<Index>(cfgv(0, 1));
  cfg.n_inner = static_cast<Index>(cfgv(0, 2));
  cfg.n_layer = static_cast<Index>(cfgv(0, 3));
  cfg.attn_pdrop = cfg.resid_pdrop = 0.0;
  const Index B = static_cast<Index>(cfgv(0, 4)), T = static_cast<Index>(cfgv(0, 5));
  GptStack<double> gpt(cfg);
  CHECK(load_params(gpt, g) == 26);
  const Mat<double>& x = get(g, "x");  // (B*T, C)
  const Mat<double>& R = get(g, "R");
  const Mat<double>& km = get(g, "key_mask");
  TokenMat mask(B, T);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < T; ++t) mask(b, t) = static_cast<std::int32_t>(km(b, t));

  SECTION("no mask: every output row") {
    gpt.zero_grad();
    const Mat<double>& y = gpt.forward(x, B, T);
    CHECK(max_rel_diff(y, get(g, "plain.y")) < kTol);
    CHECK((y.array() * R.array()).sum() == Approx(get(g, "plain.loss")(0, 0)).epsilon(kTol));
    CHECK(max_rel_diff(gpt.backward(R), get(g, "plain.dx")) < kTol);
    check_grads(gpt, g, "plain.grad.");
  }
  SECTION("left padding: unpadded rows and every gradient") {
    gpt.zero_grad();
    const Mat<double> y = gpt.forward(x, B, T, mask);
    const Mat<double>& want = get(g, "padded.y");
    Mat<double> dy = R;
    Index checked = 0;
    for (Index r = 0; r < B * T; ++r) {
      if (mask(r / T, r % T) == 0) {
        dy.row(r).setZero();
        continue;
      }
      INFO("row " << r);
      CHECK(max_rel_diff(y.row(r), want.row(r)) < kTol);
      ++checked;
    }
    CHECK(checked == 8);
    CHECK(max_rel_diff(gpt.backward(dy), get(g, "padded.dx")) < kTol);
    check_grads(gpt, g, "padded.grad.");
  }
}

TEST_CASE("Gelu, LayerNorm, cross_entropy, TanhGaussian match PyTorch", "[nn][golden]") {
  const Golden g = load_golden("misc.txt");
  Gelu<double> ge;
  CHECK(max_rel_diff(ge.forward(get(g, "gelu.x")), get(g, "gelu.y")) < kTol);
  CHECK(max_rel_diff(ge.backward(get(g, "gelu.R")), get(g, "gelu.dx")) < kTol);

  LayerNorm<double> ln(6, 1e-5);
  ln.weight() = get(g, "ln.weight");
  ln.bias() = get(g, "ln.bias");
  CHECK(max_rel_diff(ln.forward(get(g, "ln.x")), get(g, "ln.y")) < kTol);
  CHECK(max_rel_diff(ln.backward(get(g, "ln.R")), get(g, "ln.dx")) < kTol);
  Mat<double> dgam = Mat<double>(ln.weight()), dbet = Mat<double>(ln.bias());
  ln.visit_params(
      [&](std::string_view n, auto&, auto& grad) { (n == "weight" ? dgam : dbet) = grad; });
  CHECK(max_rel_diff(dgam, get(g, "ln.dweight")) < kTol);
  CHECK(max_rel_diff(dbet, get(g, "ln.dbias")) < kTol);

  const Mat<double>& tz = get(g, "ce.targets");
  std::vector<std::int32_t> targets;
  for (Index i = 0; i < tz.size(); ++i) targets.push_back(static_cast<std::int32_t>(tz.data()[i]));
  Mat<double> dz;
  const double ce = cross_entropy<double>(get(g, "ce.logits"), targets, dz, -100);
  CHECK(ce == Approx(get(g, "ce.loss")(0, 0)).epsilon(kTol));
  CHECK(max_rel_diff(dz, get(g, "ce.dlogits")) < kTol);

  TanhGaussian<double> tg;
  const Mat<double>& a = tg.forward(get(g, "tg.mean"), get(g, "tg.log_std"), get(g, "tg.eps"));
  CHECK(max_rel_diff(a, get(g, "tg.action")) < kTol);
  CHECK(max_rel_diff(tg.log_prob().transpose(), get(g, "tg.log_prob")) < kTol);
  const Vec<double> dlogp = get(g, "tg.Rlogp").transpose();
  tg.backward(get(g, "tg.Ra"), dlogp);
  CHECK(max_rel_diff(tg.mean_grad(), get(g, "tg.dmean")) < kTol);
  CHECK(max_rel_diff(tg.log_std_grad(), get(g, "tg.dlog_std")) < kTol);
}
