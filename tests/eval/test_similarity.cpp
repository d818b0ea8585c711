// eval/similarity.hpp against numpy (tools/gen_similarity_golden.py), plus its exactness and
// error contracts.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "synthrl/core/rng.hpp"
#include "synthrl/eval/similarity.hpp"

namespace {
using synthrl::Index;
using synthrl::Mat;

// Named arrays in file order: "<name> <rows> <cols>" then rows*cols values.
std::vector<std::pair<std::string, Mat<double>>> read_golden() {
  const std::string path = std::string(SYNTHRL_TEST_DATA_DIR) + "/eval/similarity_golden.txt";
  std::ifstream in(path);
  REQUIRE(in.good());
  std::vector<std::pair<std::string, Mat<double>>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream hs(line);
    std::string name;
    Index r = 0, c = 0;
    hs >> name >> r >> c;
    Mat<double> m(r, c);
    for (Index i = 0; i < r * c; ++i) in >> m.data()[i];
    REQUIRE(in.good());
    out.emplace_back(name, m);
  }
  return out;
}

const Mat<double>& get(const std::vector<std::pair<std::string, Mat<double>>>& g,
                       const std::string& name) {
  for (const auto& [n, m] : g)
    if (n == name) return m;
  FAIL("golden array missing: " << name);
  throw std::logic_error("unreachable");
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

// A parameter set of float tensors built from the arrays "<prefix><tensor name>".
struct ParamSet {
  std::vector<std::string> names;
  std::vector<Mat<float>> values, grads;
  std::vector<synthrl::ParamRef<float>> refs() {
    std::vector<synthrl::ParamRef<float>> out;
    for (std::size_t k = 0; k < names.size(); ++k)
      out.push_back(
          {names[k], values[k].data(), grads[k].data(), values[k].rows(), values[k].cols()});
    return out;
  }
};
ParamSet param_set(const std::vector<std::pair<std::string, Mat<double>>>& g,
                   const std::string& prefix) {
  ParamSet s;
  for (const auto& [n, m] : g)
    if (starts_with(n, prefix)) {
      s.names.push_back(n.substr(prefix.size()));
      s.values.push_back(m.cast<float>());
      s.grads.push_back(Mat<float>::Zero(m.rows(), m.cols()));
    }
  return s;
}
}  // namespace

TEST_CASE("cosine_similarity: matches numpy on random, parallel, orthogonal and zero vectors",
          "[eval]") {
  const auto g = read_golden();
  int cases = 0;
  for (int k = 0;; ++k) {
    const std::string p = "vec." + std::to_string(k) + ".";
    bool found = false;
    for (const auto& [n, m] : g) found = found || n == p + "u";
    if (!found) break;
    const double c = synthrl::cosine_similarity(get(g, p + "u"), get(g, p + "v"));
    const double want = get(g, p + "cos")(0, 0);
    INFO("case " << k);
    CHECK(c == Approx(want).margin(1e-13));
    CHECK(c >= -1.0);
    CHECK(c <= 1.0);
    ++cases;
  }
  CHECK(cases == 6);
}

TEST_CASE("weight_similarity: per tensor, per layer and overall cosines match numpy", "[eval]") {
  const auto g = read_golden();
  ParamSet before = param_set(g, "before."), after = param_set(g, "after.");
  const auto rb = before.refs(), ra = after.refs();

  const auto t = synthrl::weight_similarity(rb, ra, synthrl::SimilarityGroup::kTensor);
  std::size_t n_expect = 0;
  for (const auto& [n, m] : g) n_expect += starts_with(n, "expect.tensor.") ? 1 : 0;
  REQUIRE(t.rows.size() == n_expect);
  for (const auto& row : t.rows) {
    INFO(row.name);
    CHECK(row.cosine == Approx(get(g, "expect.tensor." + row.name)(0, 0)).margin(1e-12));
    CHECK(row.tensors == 1);
  }
  REQUIRE(t.only_before == std::vector<std::string>{"qf1.hidden_to_next_obs.weight"});
  REQUIRE(t.only_after == std::vector<std::string>{"policy.log_std_offset"});

  const auto l = synthrl::weight_similarity(rb, ra, synthrl::SimilarityGroup::kLayer);
  const std::vector<std::string> layers{"qf1.fc0", "qf1.fc1", "qf1.last_fc_layer"};
  REQUIRE(l.rows.size() == layers.size());
  for (std::size_t k = 0; k < layers.size(); ++k) {
    CHECK(l.rows[k].name == layers[k]);
    CHECK(l.rows[k].tensors == 2);
    CHECK(l.rows[k].cosine == Approx(get(g, "expect.layer." + layers[k])(0, 0)).margin(1e-12));
  }
  CHECK(l.rows[0].size == 8 * 5 + 8);

  const auto a = synthrl::weight_similarity(rb, ra, synthrl::SimilarityGroup::kAll);
  REQUIRE(a.rows.size() == 1);
  CHECK(a.rows[0].name == "all");
  CHECK(a.rows[0].cosine == Approx(get(g, "expect.all")(0, 0)).margin(1e-12));
}

TEST_CASE("weight_similarity: a parameter set compared with itself gives exactly 1", "[eval]") {
  synthrl::Rng rng(5, 0);
  ParamSet s;
  for (int k = 0; k < 6; ++k) {
    Mat<float> m(3 + k, 17 * k + 1);
    rng.fill_normal(m, 0.0, 0.05 + k);
    s.names.push_back("layer" + std::to_string(k) + ".weight");
    s.values.push_back(m);
    s.grads.push_back(Mat<float>::Zero(m.rows(), m.cols()));
  }
  ParamSet copy = s;
  for (auto grp : {synthrl::SimilarityGroup::kTensor, synthrl::SimilarityGroup::kLayer,
                   synthrl::SimilarityGroup::kAll}) {
    const auto r = synthrl::weight_similarity(s.refs(), copy.refs(), grp);
    for (const auto& row : r.rows) CHECK(row.cosine == 1.0);
  }
  copy.values[2] *= -3.0f;  // anti-parallel: exactly -1 only up to rounding, but in range
  const auto r =
      synthrl::weight_similarity(s.refs(), copy.refs(), synthrl::SimilarityGroup::kTensor);
  CHECK(r.rows[2].cosine == Approx(-1.0).margin(1e-12));
  CHECK(r.rows[2].cosine >= -1.0);
}

TEST_CASE("mean_row_cosine: feature similarity over rows matches numpy, also in batches",
          "[eval]") {
  const auto g = read_golden();
  const Mat<double>& X = get(g, "rows.X");
  const Mat<double>& Y = get(g, "rows.Y");
  const double want = get(g, "rows.mean")(0, 0);
  CHECK(synthrl::mean_row_cosine<double>(X, Y) == Approx(want).margin(1e-13));
  synthrl::FeatureSimilarity acc;
  acc.add<double>(X.topRows(4), Y.topRows(4));
  acc.add<double>(X.bottomRows(X.rows() - 4), Y.bottomRows(Y.rows() - 4));
  CHECK(acc.rows() == X.rows());
  CHECK(acc.dim() == X.cols());
  CHECK(acc.mean() == Approx(want).margin(1e-13));
  CHECK(synthrl::mean_row_cosine<double>(X, X) ==
        Approx(1.0 - 1.0 / static_cast<double>(X.rows())).margin(1e-15));
}

TEST_CASE("similarity: bad input throws with the contract's messages", "[eval]") {
  Mat<double> a = Mat<double>::Ones(2, 3), b = Mat<double>::Ones(3, 2);
  CHECK_THROWS_AS(synthrl::cosine_similarity(a, b), synthrl::InvalidArgument);
  CHECK_THROWS_WITH(synthrl::mean_row_cosine<double>(a, b),
                    Catch::Contains("mean_row_cosine: Y shape"));
  CHECK_THROWS_AS(synthrl::mean_row_cosine<double>(Mat<double>(0, 3), Mat<double>(0, 3)),
                  synthrl::InvalidArgument);
  synthrl::FeatureSimilarity f;
  CHECK_THROWS_AS(f.mean(), synthrl::LogicError);
  f.add<double>(a, a);
  CHECK_THROWS_WITH(f.add<double>(b, b), Catch::Contains("feature dimension"));

  Mat<float> w1 = Mat<float>::Ones(2, 3), w2 = Mat<float>::Ones(3, 2), gz = Mat<float>::Zero(3, 2);
  std::vector<synthrl::ParamRef<float>> p{{"fc0.weight", w1.data(), w1.data(), 2, 3}};
  std::vector<synthrl::ParamRef<float>> q{{"fc0.weight", w2.data(), gz.data(), 3, 2}};
  CHECK_THROWS_WITH(
      synthrl::weight_similarity(p, q),
      Catch::Contains("weight_similarity: shape of 'fc0.weight' (got (2, 3), expected (3, 2))"));
  std::vector<synthrl::ParamRef<float>> r{{"fc9.weight", w2.data(), gz.data(), 3, 2}};
  CHECK_THROWS_WITH(synthrl::weight_similarity(p, r), Catch::Contains("shared tensors"));
  CHECK(synthrl::similarity_group_name("transformer.h.0.attn.c_attn.weight",
                                       synthrl::SimilarityGroup::kLayer) ==
        "transformer.h.0.attn.c_attn");
  CHECK(synthrl::similarity_group_name("log_alpha", synthrl::SimilarityGroup::kLayer) ==
        "log_alpha");
}
