// Semantics of the optimisers, schedules and clipping that need no reference trajectory.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "optim_test_util.hpp"
#include "synthrl/core/detail/two_lane.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/optim/clip.hpp"
#include "synthrl/optim/schedule.hpp"

using namespace synthrl;
using optim_test::TinyModule;

static_assert(ParamModule<TinyModule<float>>);
static_assert(!ParamModule<std::vector<ParamRef<float>>>);

namespace {

template <class T>
bool same_bits(const Mat<T>& a, const Mat<T>& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(T) * static_cast<std::size_t>(a.size())) == 0;
}

template <class T>
void prepare(TinyModule<T>& m) {
  auto ps = collect_params<T>(m);
  optim_test::set_init(ps);
}

template <class Opt, class T>
void train(Opt& opt, TinyModule<T>& m, int from, int to) {
  auto ps = collect_params<T>(m);
  for (int k = from; k < to; ++k) {
    optim_test::set_grads(ps, k);
    opt.step();
  }
}

}  // namespace

TEST_CASE("Adam: constructor rejects bad hyper-parameters and parameter lists", "[optim]") {
  TinyModule<double> m;
  CHECK_THROWS_WITH((Adam<double>(m, AdamConfig{-1e-3})),
                    "Adam::Adam: lr (got -0.001, expected >= 0 and finite)");
  CHECK_THROWS_AS((Adam<double>(m, AdamConfig{1e-3, 1.0})), InvalidArgument);
  CHECK_THROWS_AS((Adam<double>(m, AdamConfig{1e-3, 0.9, -0.1})), InvalidArgument);
  CHECK_THROWS_AS((AdamW<double>(m, AdamWConfig{1e-3, 0.9, 0.999, -1.0})), InvalidArgument);
  CHECK_THROWS_WITH((AdamW<double>(m, AdamWConfig{1e-3, 0.9, 0.999, 1e-8, std::nan("")})),
                    Catch::Contains("AdamW::AdamW: weight_decay"));
  CHECK_THROWS_WITH((Adam<double>(std::vector<ParamRef<double>>{})),
                    "Adam::Adam: number of parameters (got 0, expected >= 1)");
  auto ps = collect_params<double>(m);
  auto bad = ps;
  bad.push_back(ps[0]);
  bad.back().cols = 2;  // same buffer, different shape
  CHECK_THROWS_WITH((Adam<double>(bad)), Catch::Contains("repeated parameter 'fc.weight'"));
  auto overlap = ps;
  overlap.push_back({"alias", ps[0].value + 1, ps[0].grad + 1, 1, 2});
  CHECK_THROWS_WITH((Adam<double>(overlap)), Catch::Contains("overlap in memory"));
  Adam<double> ok(m);
  CHECK_THROWS_AS(ok.set_lr(-1.0), InvalidArgument);
  CHECK_THROWS_AS(ok.set_lr(std::numeric_limits<double>::infinity()), InvalidArgument);
}

TEST_CASE("Adam: module and list constructors give identical updates; runs are bit-identical",
          "[optim]") {
  TinyModule<float> a, b;
  prepare(a);
  prepare(b);
  Adam<float> oa(a, AdamConfig{1e-2, 0.9, 0.999, 1e-8, 0.05});
  Adam<float> ob(collect_params<float>(b), AdamConfig{1e-2, 0.9, 0.999, 1e-8, 0.05});
  train(oa, a, 0, 15);
  train(ob, b, 0, 15);
  CHECK(same_bits(a.w, b.w));
  CHECK(same_bits<float>(a.b, b.b));
  CHECK(same_bits(a.e, b.e));
  CHECK_FALSE(same_bits(a.w, Mat<float>(Mat<float>::Zero(3, 4))));
}

TEST_CASE("AdamW: a repeated tensor shares one state and advances its step per occurrence",
          "[optim]") {
  TinyModule<double> m;
  prepare(m);
  auto ps = collect_params<double>(m);
  std::vector<ParamRef<double>> list = {ps[0], ps[2], ps[1], ps[2]};
  AdamW<double> opt(list, AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 1e-4});
  CHECK(opt.num_states() == 3);
  CHECK(opt.state_index(1) == opt.state_index(3));
  train(opt, m, 0, 7);
  CHECK(opt.steps() == 7);
  std::vector<std::int64_t> steps;
  opt.visit_state([&](std::string_view, auto&, auto&, std::int64_t& t) { steps.push_back(t); });
  CHECK(steps == std::vector<std::int64_t>{7, 14, 7});

  // Two occurrences per step() are two full updates with the same gradient: the same as
  // stepping an optimiser over that tensor alone twice per gradient.
  TinyModule<double> m2;
  prepare(m2);
  auto ps2 = collect_params<double>(m2);
  AdamW<double> single({ps2[2]}, AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 1e-4});
  for (int k = 0; k < 7; ++k) {
    optim_test::set_grads(ps2, k);
    single.step();  // first occurrence
    single.step();  // second occurrence, same gradient buffer
  }
  CHECK(same_bits(m.e, m2.e));
}

TEST_CASE("AdamW: the decay filter exempts parameters; zero gradients leave only the decay",
          "[optim]") {
  for (AdamWVariant var : {AdamWVariant::Torch, AdamWVariant::HuggingFace}) {
    TinyModule<double> m;
    prepare(m);
    const Mat<double> w0 = m.w;
    const RowVec<double> b0 = m.b;
    const double lr = 0.1, wd = 0.3;
    AdamW<double> opt(m, AdamWConfig{lr, 0.9, 0.999, 1e-8, wd, var},
                      [](std::string_view n) { return n != "fc.bias"; });
    CHECK(opt.decays(0));
    CHECK_FALSE(opt.decays(1));
    opt.zero_grad();
    opt.step();
    // m = v = 0, so the Adam part is exactly 0 and only the decay moves the weights.
    const Mat<double> want = var == AdamWVariant::Torch ? Mat<double>(w0 * (1.0 - lr * wd))
                                                        : Mat<double>(w0 + (-lr * wd) * w0);
    CHECK(same_bits(m.w, want));
    CHECK(same_bits<double>(m.b, b0));
  }
}

TEST_CASE("AdamW: zero_grad clears every gradient once", "[optim]") {
  TinyModule<float> m;
  m.dw.setConstant(2.f);
  m.db.setConstant(3.f);
  m.de.setConstant(4.f);
  auto ps = collect_params<float>(m);
  AdamW<float> opt({ps[2], ps[0], ps[1], ps[2]});
  opt.zero_grad();
  CHECK(m.dw.isZero(0));
  CHECK(m.db.isZero(0));
  CHECK(m.de.isZero(0));
}

TEST_CASE("Adam: state copied through visit_state resumes bit-identically", "[optim]") {
  TinyModule<float> a, b;
  prepare(a);
  Adam<float> oa(a, AdamConfig{1e-2, 0.9, 0.999, 1e-8, 0.1});
  train(oa, a, 0, 10);
  // Copy parameters and optimiser state into a fresh optimiser, then continue both.
  b.w = a.w;
  b.b = a.b;
  b.e = a.e;
  Adam<float> ob(b, AdamConfig{1e-2, 0.9, 0.999, 1e-8, 0.1});
  std::vector<Mat<float>> ms, vs;
  std::vector<std::int64_t> ts;
  oa.visit_state([&](std::string_view, auto& mm, auto& vv, std::int64_t& t) {
    ms.emplace_back(mm);
    vs.emplace_back(vv);
    ts.push_back(t);
  });
  std::size_t i = 0;
  ob.visit_state([&](std::string_view name, auto& mm, auto& vv, std::int64_t& t) {
    CHECK(name == oa.params()[i].name);
    mm = ms[i];
    vv = vs[i];
    t = ts[i];
    ++i;
  });
  ob.set_steps(oa.steps());
  train(oa, a, 10, 20);
  train(ob, b, 10, 20);
  CHECK(ob.steps() == 20);
  CHECK(same_bits(a.w, b.w));
  CHECK(same_bits(a.e, b.e));
  // A fresh state (no copy) diverges, so the check above is meaningful.
  ob.reset_state();
  CHECK(ob.steps() == 0);
  train(ob, b, 20, 21);
  train(oa, a, 20, 21);
  CHECK_FALSE(same_bits(a.w, b.w));
}

TEST_CASE("LrSchedule: factors follow LambdaLR and transformers' indexing", "[optim]") {
  const LrSchedule c = LrSchedule::constant();
  CHECK(c.factor(0) == 1.0);
  CHECK(c.factor(123456) == 1.0);

  const LrSchedule w = LrSchedule::warmup_constant(5000);
  CHECK(w.factor(0) == 1.0 / 5000.0);
  CHECK(w.factor(2499) == 0.5);
  CHECK(w.factor(4999) == 1.0);
  CHECK(w.factor(100000) == 1.0);

  const LrSchedule lin = LrSchedule::linear_warmup_decay(10000, 80000);
  CHECK(lin.factor(0) == 0.0);
  CHECK(lin.factor(5000) == 0.5);
  CHECK(lin.factor(10000) == 1.0);
  CHECK(lin.factor(45000) == 0.5);
  CHECK(lin.factor(80000) == 0.0);
  CHECK(lin.factor(90000) == 0.0);

  // accelerate on 2 processes: warm-up ends at 5000, zero from 40000 (reference DT pre-training).
  const LrSchedule acc = lin.stepped_per_update(2);
  CHECK(acc.steps_per_update() == 2);
  CHECK(acc.factor(5000) == 1.0);
  CHECK(acc.factor(2500) == 0.5);
  CHECK(acc.factor(20000) == 40000.0 / 70000.0);
  CHECK(acc.lr(3e-4, 20000) == Approx(1.714285714e-4).epsilon(1e-9));
  CHECK(acc.factor(40000) == 0.0);
  CHECK(acc.factor(79999) == 0.0);

  const LrSchedule cosine = LrSchedule::cosine_warmup(10, 110);
  CHECK(cosine.factor(5) == 0.5);
  CHECK(cosine.factor(10) == 1.0);
  CHECK(cosine.factor(60) == Approx(0.5).margin(1e-15));
  CHECK(cosine.factor(110) == Approx(0.0).margin(1e-15));
  CHECK(cosine.factor(200) >= 0.0);

  CHECK_THROWS_WITH(LrSchedule::warmup_constant(0),
                    "LrSchedule::warmup_constant: warmup (got 0, expected >= 1)");
  CHECK_THROWS_AS(LrSchedule::linear_warmup_decay(10, 5), InvalidArgument);
  CHECK_THROWS_AS(LrSchedule::cosine_warmup(-1, 5), InvalidArgument);
  CHECK_THROWS_AS(lin.stepped_per_update(0), InvalidArgument);
  CHECK_THROWS_AS(lin.factor(-1), OutOfRange);
}

TEST_CASE("clip_grad_norm: scales to max_norm only when above it and counts repeats once",
          "[optim]") {
  TinyModule<double> m;
  m.dw.setConstant(1.0);  // 12 entries
  m.db.setConstant(2.0);  // 4 entries
  m.de.setConstant(0.5);  // 10 entries
  const double total = std::sqrt(12.0 + 16.0 + 2.5);
  auto ps = collect_params<double>(m);
  std::vector<ParamRef<double>> with_repeat = {ps[0], ps[1], ps[2], ps[2]};

  CHECK(grad_norm(with_repeat) == Approx(total).epsilon(1e-15));
  const Mat<double> dw0 = m.dw;
  CHECK(clip_grad_norm(with_repeat, 100.0) == Approx(total).epsilon(1e-15));
  CHECK(same_bits(m.dw, dw0));  // coef >= 1: untouched

  const double got = clip_grad_norm(with_repeat, 0.25);
  CHECK(got == Approx(total).epsilon(1e-15));
  const double coef = 0.25 / (total + 1e-6);
  CHECK(m.dw(0, 0) == Approx(coef).epsilon(1e-15));
  CHECK(m.de(4, 1) == Approx(0.5 * coef).epsilon(1e-15));  // scaled once, not twice
  CHECK(grad_norm(ps) == Approx(0.25).epsilon(1e-5));

  CHECK(clip_grad_norm<double>(m, 1.0) == Approx(0.25).epsilon(1e-5));
  CHECK_THROWS_AS(clip_grad_norm(ps, 0.0), InvalidArgument);
}

TEST_CASE("clip_grad_norm: a non-finite norm throws NumericalError naming the tensor", "[optim]") {
  TinyModule<float> m;
  m.dw.setConstant(1.f);
  m.db(0, 2) = std::numeric_limits<float>::quiet_NaN();
  auto ps = collect_params<float>(m);
  const Mat<float> dw0 = m.dw;
  CHECK_THROWS_AS(clip_grad_norm(ps, 1.0), NumericalError);
  CHECK_THROWS_WITH(clip_grad_norm(ps, 1.0),
                    Catch::Contains("'fc.bias'") &&
                        Catch::Contains("clip_grad_norm: total gradient norm is not finite"));
  CHECK(same_bits(m.dw, dw0));
  m.db(0, 2) = 0.f;
  m.de(1, 1) = std::numeric_limits<float>::infinity();
  CHECK_THROWS_WITH(clip_grad_norm(ps, 1.0), Catch::Contains("'emb.weight'"));
}

namespace {
// One (1, n) tensor against n separate (1, 1) tensors holding the same numbers: the blocked,
// vectorised path must give exactly the per-element result.
template <class T, class Make>
void check_blocking(Make make) {
  const Index n = 1003;  // not a multiple of the block size or of any vector width
  Mat<T> big = Mat<T>::Zero(1, n), dbig = Mat<T>::Zero(1, n);
  std::vector<Mat<T>> one(static_cast<std::size_t>(n), Mat<T>::Zero(1, 1)), done = one;
  Rng rng(11);
  for (Index j = 0; j < n; ++j)
    big(0, j) = one[static_cast<std::size_t>(j)](0, 0) = static_cast<T>(rng.normal());
  std::vector<ParamRef<T>> lb = {{"big", big.data(), dbig.data(), 1, n}}, ls;
  for (Index j = 0; j < n; ++j)
    ls.push_back({"e" + std::to_string(j), one[static_cast<std::size_t>(j)].data(),
                  done[static_cast<std::size_t>(j)].data(), 1, 1});
  auto ob = make(lb);
  auto os = make(ls);
  for (int k = 0; k < 6; ++k) {
    for (Index j = 0; j < n; ++j) {
      const T gj = static_cast<T>(rng.normal() * (k % 2 ? 1e-3 : 1.0));
      dbig(0, j) = done[static_cast<std::size_t>(j)](0, 0) = gj;
    }
    ob.step();
    os.step();
  }
  bool same = true;
  for (Index j = 0; j < n; ++j)
    same = same && std::memcmp(&big(0, j), one[static_cast<std::size_t>(j)].data(), sizeof(T)) == 0;
  CHECK(same);
}
}  // namespace

TEMPLATE_TEST_CASE("Adam/AdamW: a long tensor updates exactly like its elements one by one",
                   "[optim]", float, double) {
  using T = TestType;
  check_blocking<T>([](std::vector<ParamRef<T>> ps) {
    return Adam<T>(std::move(ps), AdamConfig{1e-2, 0.9, 0.999, 1e-8, 0.1});
  });
  check_blocking<T>([](std::vector<ParamRef<T>> ps) {
    return AdamW<T>(std::move(ps), AdamWConfig{1e-2, 0.9, 0.999, 1e-8, 0.1});
  });
  check_blocking<T>([](std::vector<ParamRef<T>> ps) {
    return AdamW<T>(std::move(ps),
                    AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 0.1, AdamWVariant::HuggingFace});
  });
}

namespace {
// Runs the second task first: a split whose halves depended on each other would show.
struct ReversedLanes {
  int calls = 0;
  template <class F0, class F1>
  void run(F0&& f0, F1&& f1) {
    ++calls;
    f1();
    f0();
  }
};
}  // namespace

TEST_CASE("Adam/AdamW: step(lanes) splits the parameters and gives the bits of step()", "[optim]") {
  auto check = [](std::vector<int> order) {
    TinyModule<float> a, b, c;
    prepare(a);
    prepare(b);
    prepare(c);
    auto pa = collect_params<float>(a), pb = collect_params<float>(b);
    auto pc = collect_params<float>(c);
    auto pick = [&](std::vector<ParamRef<float>>& ps) {
      std::vector<ParamRef<float>> list;
      for (int i : order) list.push_back(ps[static_cast<std::size_t>(i)]);
      return list;
    };
    AdamW<float> serial(pick(pa), AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 1e-4});
    AdamW<float> reversed(pick(pb), AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 1e-4});
    AdamW<float> threaded(pick(pc), AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 1e-4});
    ReversedLanes rev;
    detail::TwoLane two(2);
    for (int k = 0; k < 6; ++k) {
      optim_test::set_grads(pa, k);
      optim_test::set_grads(pb, k);
      optim_test::set_grads(pc, k);
      serial.step();
      reversed.step(rev);
      threaded.step(two);
    }
    CHECK(rev.calls == 6);
    CHECK(reversed.steps() == 6);
    CHECK(threaded.steps() == 6);
    for (const auto* m : {&b, &c}) {
      CHECK(same_bits(m->w, a.w));
      CHECK(m->b == a.b);
      CHECK(same_bits(m->e, a.e));
    }
  };
  check({0, 1, 2});
  check({0, 2, 1, 2});  // a repeated tensor stays on one side of the split
  check({2, 0, 1, 2});
}
