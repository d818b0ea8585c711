// detail::gemm against a double-precision reference: every operand layout the layers use
// (plain, transposed, blocks with an outer stride), edges of the 12 x 32 tile, several K, N and
// M blocks, accumulate and alpha. On AVX-512 machines this exercises synthrl's float kernel.
#include <catch2/catch.hpp>

#include <vector>

#include <synthrl/core/rng.hpp>
#include <synthrl/nn/detail/gemm.hpp>

using synthrl::Index;
using synthrl::Mat;

namespace {

Mat<float> random_mat(Index r, Index c, synthrl::Rng& rng) {
  Mat<float> m(r, c);
  rng.fill_uniform(m, -1.0, 1.0);
  return m;
}

// max |got - want| / (sum_k |a_ik| |b_kj| + |c0|): the float rounding bound is ~K eps.
template <class Lhs, class Rhs>
double rel_error(const Mat<float>& got, const Lhs& a, const Rhs& b, const Mat<float>& c0,
                 float alpha, bool accumulate) {
  const Mat<double> ad = a.template cast<double>(), bd = b.template cast<double>();
  Mat<double> want = static_cast<double>(alpha) * (ad * bd);
  Mat<double> scale = std::abs(static_cast<double>(alpha)) * (ad.cwiseAbs() * bd.cwiseAbs());
  if (accumulate) {
    want += c0.cast<double>();
    scale += c0.cast<double>().cwiseAbs();
  }
  return ((got.cast<double>() - want).cwiseAbs().array() / (scale.array() + 1e-30)).maxCoeff();
}

}  // namespace

TEST_CASE("gemm matches a double reference for every layout, edge and block count", "[gemm]") {
  synthrl::Rng rng(7);
  synthrl::detail::GemmWorkspace<float> ws;
  // (M, N, K): below/at/above the 12-row and 32-column tiles, K and N and M blocks (256, 512, 480).
  const Index shapes[][3] = {{1, 40, 30},    {13, 1, 30},    {5, 7, 9},       {12, 32, 17},
                             {13, 33, 23},   {25, 70, 64},   {256, 256, 256}, {100, 513, 300},
                             {481, 40, 600}, {37, 1030, 20}, {2816, 23, 6},   {256, 23, 2560},
                             {256, 6, 256},  {300, 17, 700}};  // narrow C
  for (const auto& s : shapes) {
    const Index M = s[0], N = s[1], K = s[2];
    for (int layout = 0; layout < 4; ++layout) {
      for (int acc = 0; acc < 2; ++acc) {
        const float alpha = acc ? 0.5f : 1.0f;
        const bool accumulate = acc == 1;
        CAPTURE(M, N, K, layout, accumulate);
        const Mat<float> a = (layout & 1) ? random_mat(K, M, rng) : random_mat(M, K, rng);
        const Mat<float> b = (layout & 2) ? random_mat(N, K, rng) : random_mat(K, N, rng);
        // Destination: a block with an outer stride wider than N.
        Mat<float> big = random_mat(M + 2, N + 5, rng);
        auto dst = big.block(1, 3, M, N);
        const Mat<float> c0 = dst;
        double err = 0;
        if (layout == 0) {
          synthrl::detail::gemm(ws, dst, a, b, alpha, accumulate);
          err = rel_error(Mat<float>(dst), a, b, c0, alpha, accumulate);
        } else if (layout == 1) {
          synthrl::detail::gemm(ws, dst, a.transpose(), b, alpha, accumulate);
          err = rel_error(Mat<float>(dst), a.transpose(), b, c0, alpha, accumulate);
        } else if (layout == 2) {
          synthrl::detail::gemm(ws, dst, a, b.transpose(), alpha, accumulate);
          err = rel_error(Mat<float>(dst), a, b.transpose(), c0, alpha, accumulate);
        } else {
          synthrl::detail::gemm(ws, dst, a.transpose(), b.transpose(), alpha, accumulate);
          err = rel_error(Mat<float>(dst), a.transpose(), b.transpose(), c0, alpha, accumulate);
        }
        CHECK(err < 1e-6 * static_cast<double>(K + 4));
      }
    }
  }
}

TEST_CASE("gemm leaves the memory around a strided destination untouched", "[gemm]") {
  synthrl::Rng rng(3);
  synthrl::detail::GemmWorkspace<float> ws;
  for (Index N : {1, 17, 31, 33, 64}) {
    const Index M = 29, K = 40;
    const Mat<float> a = random_mat(M, K, rng), b = random_mat(K, N, rng);
    Mat<float> big = random_mat(M + 2, N + 5, rng);
    const Mat<float> before = big;
    synthrl::detail::gemm(ws, big.block(1, 3, M, N), a, b, 1.0f, false);
    Mat<float> diff = big - before;
    diff.block(1, 3, M, N).setZero();
    CAPTURE(N);
    CHECK(diff.cwiseAbs().maxCoeff() == 0.0f);
    CHECK(big.block(1, 3, M, N).isApprox(a * b, 1e-5f));
  }
}

TEST_CASE("gemm result does not depend on how rows are split between calls", "[gemm]") {
  // Callers (attention blocks, training lanes) split rows; every row must come out the same.
  synthrl::Rng rng(11);
  synthrl::detail::GemmWorkspace<float> ws;
  const Index M = 100, N = 70, K = 300;
  const Mat<float> a = random_mat(M, K, rng), b = random_mat(N, K, rng);
  Mat<float> whole(M, N), parts(M, N);
  synthrl::detail::gemm(ws, whole, a, b.transpose(), 1.0f, false);
  for (Index r0 = 0; r0 < M; r0 += 37) {
    const Index n = std::min<Index>(37, M - r0);
    synthrl::detail::gemm(ws, parts.middleRows(r0, n), a.middleRows(r0, n), b.transpose(), 1.0f,
                          false);
  }
  CHECK(whole == parts);
}

TEST_CASE("a narrow product (computed through its transpose) equals the direct product", "[gemm]") {
  // C (M, N < 32) as C^T = B^T A^T must give the bits of the same columns of a product wide
  // enough (N = 32) to run directly: the same products, added in the same k order.
  synthrl::Rng rng(13);
  synthrl::detail::GemmWorkspace<float> ws;
  for (const Index N : {6, 17, 23}) {
    for (const Index K : {256, 700, 2560}) {
      for (int acc = 0; acc < 2; ++acc) {
        const Index M = 256, W = 32;
        CAPTURE(N, K, acc);
        const Mat<float> at = random_mat(K, M, rng), bw = random_mat(K, W, rng);  // A = at^T
        const Mat<float> c0 = random_mat(M, W, rng);
        Mat<float> wide = c0, narrow = c0.leftCols(N);
        synthrl::detail::gemm(ws, wide, at.transpose(), bw, 0.5f, acc == 1);
        synthrl::detail::gemm(ws, narrow, at.transpose(), bw.leftCols(N), 0.5f, acc == 1);
        CHECK(narrow == wide.leftCols(N));
      }
    }
  }
}

TEST_CASE("gemm rejects operands whose shapes do not chain", "[gemm]") {
  synthrl::detail::GemmWorkspace<float> ws;
  Mat<float> a = Mat<float>::Zero(30, 40), b = Mat<float>::Zero(40, 50), c(30, 49);
  CHECK_THROWS_AS(synthrl::detail::gemm(ws, c, a, b, 1.0f, false), synthrl::LogicError);
  CHECK_THROWS_WITH(synthrl::detail::gemm(ws, c, a, b, 1.0f, false),
                    Catch::Contains("(30, 49), (30, 40), (40, 50)"));
}

TEST_CASE("gemm epilogues equal the separate element-wise passes bit for bit", "[gemm]") {
  synthrl::Rng rng(5);
  synthrl::detail::GemmWorkspace<float> ws;
  for (Index K : {7, 300}) {  // one K block and two (the epilogue runs once, after the last)
    const Index M = 37, N = 45;
    const Mat<float> a = random_mat(M, K, rng), b = random_mat(N, K, rng);
    Mat<float> plain(M, N);
    synthrl::detail::gemm(ws, plain, a, b.transpose(), 1.0f, false);
    CAPTURE(K);

    Mat<float> bias = random_mat(1, N, rng), fused(M, N);
    synthrl::detail::gemm(ws, fused, a, b.transpose(), 1.0f, false,
                          synthrl::detail::BiasAdd<float>{bias.data()});
    CHECK(fused == Mat<float>(plain.rowwise() + bias.row(0)));
    synthrl::detail::gemm(ws, fused, a, b.transpose(), 1.0f, false,
                          synthrl::detail::BiasRelu<float>{bias.data()});
    const Mat<float> want = (plain.array().rowwise() + bias.row(0).array()).cwiseMax(0.0f);
    CHECK(fused == want);

    const Mat<float> h = random_mat(M, N, rng);
    Mat<float> gated = random_mat(M, N, rng);
    const Mat<float> before = gated;
    std::vector<float> acc(N, 0.5f), acc_want(N, 0.5f);
    const Index g = 30;
    synthrl::detail::gemm(ws, gated, a, b.transpose(), 1.0f, true,
                          synthrl::detail::ReluGateSum<float>{{h.data(), N}, acc.data(), g});
    const Mat<float> sum = before + plain;  // equal up to the order of the K-block additions
    const Mat<float> gate_want = (h.array() > 0.0f).select(sum.array(), 0.0f);
    CHECK((gated - gate_want).cwiseAbs().maxCoeff() <= 1e-5f);
    for (Index r = 0; r < g; ++r)
      for (Index j = 0; j < N; ++j) acc_want[j] += gated(r, j);
    for (Index j = 0; j < N; ++j) CHECK(acc[j] == acc_want[j]);
  }
}
