// Checkpoint round trips (bit-exact, float and double) and the errors for bad files.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "optim/optim_test_util.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/optim/adam.hpp"

using namespace synthrl;
using optim_test::TinyModule;
namespace fs = std::filesystem;

namespace {

/// A fresh empty directory under the system temp dir, removed at scope exit.
struct TempDir {
  fs::path path;
  TempDir() {
    static std::atomic<int> n{0};
    path = fs::temp_directory_path() /
           ("synthrl-ckpt-test-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
  std::size_t entries() const {
    return static_cast<std::size_t>(
        std::distance(fs::directory_iterator(path), fs::directory_iterator()));
  }
};

template <class A, class B>
bool same_bits(const A& a, const B& b) {
  using T = typename A::Scalar;
  static_assert(std::is_same_v<T, typename B::Scalar>);
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(T) * static_cast<std::size_t>(a.size())) == 0;
}

template <class T>
void randomise(TinyModule<T>& m, std::uint64_t seed) {
  Rng rng(seed);
  m.visit_params([&](std::string_view, auto& v, auto&) {
    for (Index i = 0; i < v.size(); ++i) v.data()[i] = static_cast<T>(rng.normal());
  });
}

// A module with one more parameter and one with a wider fc.weight, for mismatch tests.
template <class T>
struct WiderModule {
  Mat<T> w = Mat<T>::Zero(3, 5), dw = Mat<T>::Zero(3, 5);
  RowVec<T> b = RowVec<T>::Zero(4), db = RowVec<T>::Zero(4);
  Mat<T> e = Mat<T>::Zero(5, 2), de = Mat<T>::Zero(5, 2);
  template <class F>
  void visit_params(F&& f) {
    f("fc.weight", w, dw);
    f("fc.bias", b, db);
    f("emb.weight", e, de);
  }
};
template <class T>
struct BiggerModule : TinyModule<T> {
  Mat<T> x = Mat<T>::Ones(2, 2), dx = Mat<T>::Zero(2, 2);
  template <class F>
  void visit_params(F&& f) {
    TinyModule<T>::visit_params(f);
    f("extra.weight", x, dx);
  }
};

struct SmallerModule {
  Mat<float> w = Mat<float>::Zero(3, 4), dw = Mat<float>::Zero(3, 4);
  template <class F>
  void visit_params(F&& f) {
    f("fc.weight", w, dw);
  }
};

template <class T, class Opt>
void train(Opt& opt, TinyModule<T>& m, int from, int to) {
  auto ps = collect_params<T>(m);
  for (int k = from; k < to; ++k) {
    optim_test::set_grads(ps, k);
    opt.step();
  }
}

std::vector<ParamRef<float>> repeated(TinyModule<float>& m) {
  auto ps = collect_params<float>(m);
  return {ps[0], ps[1], ps[2], ps[2]};
}

}  // namespace

TEMPLATE_TEST_CASE(
    "Checkpoint: modules, optimiser, rng, counters and attributes round-trip bit-exactly",
    "[io][checkpoint]", float, double) {
  using T = TestType;
  TempDir dir;
  const std::string path = dir.file("ckpt.h5");

  TinyModule<T> actor, critic;
  randomise(actor, 1);
  randomise(critic, 2);
  auto ps = collect_params<T>(actor);
  AdamW<T> opt({ps[0], ps[1], ps[2], ps[2]}, AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 1e-2});
  train(opt, actor, 0, 5);
  opt.set_lr(3.25e-3);
  Rng rng(7, 3);
  rng.normal();  // leaves a spare value in the state
  Mat<T> stats = Mat<T>::Random(2, 3);
  const std::string json = R"({"seed": 7, "lr": 0.01, "name": "dt \u00e9"})";

  {
    CheckpointWriter w(path);
    w.add_module("actor", actor);
    w.add_module("critic", critic);
    w.add_optimizer("actor_opt", opt);
    w.add_rng("rng", rng);
    w.add_tensor("state_mean", stats);
    w.set_counter("update", 1234);
    w.set_counter("negative", -5);
    w.set_attr("config", json);
    CHECK_FALSE(fs::exists(path));  // nothing visible before commit
    w.commit();
  }
  REQUIRE(fs::exists(path));
  CHECK(dir.entries() == 1);  // the temporary file is gone

  TinyModule<T> actor2, critic2;
  auto ps2 = collect_params<T>(actor2);
  AdamW<T> opt2({ps2[0], ps2[1], ps2[2], ps2[2]}, AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 1e-2});
  Rng rng2;
  CheckpointReader r(path);
  CHECK(r.names() == std::vector<std::string>{"actor", "actor_opt", "critic", "rng", "state_mean"});
  CHECK(r.has("actor"));
  CHECK_FALSE(r.has("counters"));
  r.load_module("actor", actor2);
  r.load_module("critic", critic2);
  r.load_optimizer("actor_opt", opt2);
  r.load_rng("rng", rng2);
  CHECK(same_bits(actor.w, actor2.w));
  CHECK(same_bits(actor.b, actor2.b));
  CHECK(same_bits(actor.e, actor2.e));
  CHECK(same_bits(critic.w, critic2.w));
  CHECK(same_bits(stats, r.tensor<T>("state_mean")));
  CHECK(r.counter("update") == 1234);
  CHECK(r.counter("negative") == -5);
  CHECK(r.has_counter("update"));
  CHECK_FALSE(r.has_counter("epoch"));
  CHECK(r.attr("config") == json);
  CHECK(opt2.steps() == 5);
  CHECK(opt2.lr() == 3.25e-3);

  std::vector<std::int64_t> s1, s2;
  std::vector<Mat<T>> m1, v1;
  opt.visit_state([&](std::string_view, auto& m, auto& v, std::int64_t& t) {
    s1.push_back(t);
    m1.emplace_back(m);
    v1.emplace_back(v);
  });
  std::size_t i = 0;
  opt2.visit_state([&](std::string_view, auto& m, auto& v, std::int64_t& t) {
    s2.push_back(t);
    CHECK(same_bits(m, m1[i]));
    CHECK(same_bits(v, v1[i]));
    ++i;
  });
  CHECK(s1 == s2);
  CHECK(s2 == std::vector<std::int64_t>{5, 5, 10});

  // Resumed training and random draws continue bit-identically.
  CHECK(rng.bits() == rng2.bits());
  CHECK(rng.normal() == rng2.normal());
  opt.set_lr(1e-2);
  opt2.set_lr(1e-2);
  train(opt, actor, 5, 9);
  train(opt2, actor2, 5, 9);
  CHECK(same_bits(actor.w, actor2.w));
  CHECK(same_bits(actor.e, actor2.e));
}

TEST_CASE("Checkpoint: an uncommitted writer leaves no file behind", "[io][checkpoint]") {
  TempDir dir;
  TinyModule<float> m;
  {
    CheckpointWriter w(dir.file("never.h5"));
    w.add_module("m", m);
  }
  CHECK(dir.entries() == 0);
  CHECK_THROWS_AS(CheckpointWriter((dir.path / "no-such-dir" / "x.h5").string()), IoError);
}

TEST_CASE("Checkpoint: missing, mis-shaped, extra or wrongly typed tensors throw DataError",
          "[io][checkpoint]") {
  TempDir dir;
  const std::string path = dir.file("c.h5");
  TinyModule<float> m;
  randomise(m, 3);
  AdamW<float> opt(repeated(m));
  train(opt, m, 0, 2);
  {
    CheckpointWriter w(path);
    w.add_module("actor", m);
    w.add_optimizer("opt", opt);
    w.commit();
  }
  CheckpointReader r(path);

  WiderModule<float> wide;
  wide.b.setConstant(9.f);
  CHECK_THROWS_WITH(r.load_module("actor", wide),
                    "CheckpointReader::load_module: tensor 'actor/fc.weight' shape (got (3, 4), "
                    "expected (3, 5))");
  CHECK(wide.b.isConstant(9.f));  // nothing loaded after a failed check

  BiggerModule<float> bigger;
  CHECK_THROWS_AS(r.load_module("actor", bigger), DataError);
  CHECK_THROWS_WITH(r.load_module("actor", bigger),
                    Catch::Contains("missing tensor 'actor/extra.weight'"));

  SmallerModule smaller;
  CHECK_THROWS_WITH(r.load_module("actor", smaller), Catch::Contains("tensor 'actor/emb.weight'") &&
                                                         Catch::Contains("has no counterpart"));

  TinyModule<double> as_double;
  CHECK_THROWS_WITH(
      r.load_module("actor", as_double),
      Catch::Contains("tensor 'actor/fc.weight' dtype (got float32, expected float64)"));

  CHECK_THROWS_WITH(r.load_module("critic", m), Catch::Contains("missing module 'critic'"));
  CHECK_THROWS_WITH(r.load_module("opt", m),
                    Catch::Contains("object 'opt' kind (got optimizer, expected module)"));
  CHECK_THROWS_AS(r.counter("update"), DataError);
  CHECK_THROWS_AS(r.attr("config"), DataError);
  CHECK_THROWS_AS(r.load_rng("actor", *std::make_unique<Rng>()), DataError);

  // Optimiser mismatches: other class, other variant, other tensor list.
  TinyModule<float> m2;
  Adam<float> adam(repeated(m2));
  CHECK_THROWS_WITH(r.load_optimizer("opt", adam),
                    Catch::Contains("optimiser 'opt' type (got AdamW/torch, expected Adam/none)"));
  AdamW<float> hf(repeated(m2),
                  AdamWConfig{1e-3, 0.9, 0.999, 1e-6, 0.0, AdamWVariant::HuggingFace});
  CHECK_THROWS_AS(r.load_optimizer("opt", hf), DataError);
  AdamW<float> fewer(collect_params<float>(m2));  // same tensors, listed once each: fine
  CHECK_NOTHROW(r.load_optimizer("opt", fewer));
  auto ps = collect_params<float>(m2);
  AdamW<float> other_order({ps[2], ps[0], ps[1]});
  CHECK_THROWS_WITH(r.load_optimizer("opt", other_order), Catch::Contains("state order"));
}

TEST_CASE("Checkpoint: files that are not checkpoints and bad names", "[io][checkpoint]") {
  TempDir dir;
  CHECK_THROWS_AS(CheckpointReader(dir.file("absent.h5")), IoError);
  {
    std::ofstream os(dir.file("text.h5"));
    os << "definitely not HDF5\n";
  }
  CHECK_THROWS_AS(CheckpointReader(dir.file("text.h5")), IoError);
  {
    auto f = h5::File::create(dir.file("plain.h5"));
    f.root().write_scalar("x", 1.0);
    f.commit();
  }
  CHECK_THROWS_WITH(CheckpointReader(dir.file("plain.h5")),
                    Catch::Contains("not a synthrl checkpoint"));

  TinyModule<float> m;
  CheckpointWriter w(dir.file("names.h5"));
  w.add_module("m", m);
  CHECK_THROWS_AS(w.add_module("m", m), InvalidArgument);
  CHECK_THROWS_AS(w.add_module("a/b", m), InvalidArgument);
  CHECK_THROWS_AS(w.add_module("", m), InvalidArgument);
  CHECK_THROWS_AS(w.add_module("counters", m), InvalidArgument);
  CHECK_THROWS_AS(w.add_rng("m", Rng(1)), InvalidArgument);
  w.set_counter("k", 1);
  CHECK_THROWS_AS(w.set_counter("k", 2), InvalidArgument);
  CHECK_THROWS_AS(w.set_attr("synthrl_checkpoint", "x"), InvalidArgument);
}

namespace {
// Flips one byte of the first occurrence of `bytes` in the file; false if absent.
bool flip_byte_of(const std::string& path, const void* bytes, std::size_t n) {
  std::string content;
  {
    std::ifstream in(path, std::ios::binary);
    content.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const auto at = content.find(std::string(static_cast<const char*>(bytes), n));
  if (at == std::string::npos) return false;
  content[at + n / 2] = static_cast<char>(content[at + n / 2] ^ 0x10);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
  return true;
}
}  // namespace

TEST_CASE("Checkpoint: a flipped byte in tensor data is refused (checksum)", "[io][checkpoint]") {
  TempDir dir;
  const std::string path = dir.file("c.h5");
  TinyModule<float> m;
  randomise(m, 11);
  Rng rng(5);
  {
    CheckpointWriter w(path);
    w.add_module("actor", m);
    w.add_rng("rng", rng);
    w.set_counter("update", 40);
    w.commit();
  }
  TinyModule<float> loaded;
  CheckpointReader(path).load_module("actor", loaded);
  CHECK(same_bits(loaded.w, m.w));
  CHECK(CheckpointReader(path).version() == 2);
  REQUIRE(flip_byte_of(path, m.w.data(), sizeof(float) * static_cast<std::size_t>(m.w.size())));
  CHECK_THROWS_WITH(CheckpointReader(path).load_module("actor", loaded),
                    Catch::Contains("checksum of 'actor/fc.weight'") && Catch::Contains("damaged"));
  CHECK_NOTHROW(CheckpointReader(path).load_rng("rng", rng));  // the other objects are intact
  const Rng::State s = Rng(5).save();
  REQUIRE(flip_byte_of(path, s.words, sizeof s.words));
  CHECK_THROWS_AS(CheckpointReader(path).load_rng("rng", rng), DataError);
}

TEST_CASE("Checkpoint: counters out of range are refused", "[io][checkpoint]") {
  TempDir dir;
  const std::string path = dir.file("c.h5");
  {
    CheckpointWriter w(path);
    w.set_counter("update", -5);
    w.set_counter("big", std::int64_t{1} << 62);
    w.commit();
  }
  CheckpointReader r(path);
  CHECK(r.counter("update") == -5);
  CHECK_THROWS_WITH(r.counter("update", 0, kMaxCheckpointUpdates),
                    Catch::Contains("counter 'update'") && Catch::Contains("got -5"));
  CHECK_THROWS_AS(r.counter("big", 0, kMaxCheckpointUpdates), DataError);
}

TEST_CASE("Checkpoint: version 1 files (no checksums) are read unverified", "[io][checkpoint]") {
  TempDir dir;
  const std::string path = dir.file("v1.h5");
  TinyModule<float> m;
  randomise(m, 12);
  {
    CheckpointWriter w(path);
    w.add_module("actor", m);
    w.commit();
  }
  {
    auto f = h5::File::open(path, true);
    f.root().write_attr("synthrl_checkpoint", std::int64_t{1});
  }
  CHECK(CheckpointReader(path).version() == 1);
  TinyModule<float> loaded;
  CheckpointReader(path).load_module("actor", loaded);
  CHECK(same_bits(loaded.w, m.w));
  {
    auto f = h5::File::open(path, true);
    f.root().write_attr("synthrl_checkpoint", std::int64_t{3});
  }
  CHECK_THROWS_WITH(CheckpointReader(path), Catch::Contains("format version"));
}
