#pragma once
// Finite-difference gradient checks for nn modules (double precision).
// L = sum(R o f(x)) with a seeded normal R; central differences with step h; the error of one
// coordinate is |num - ana| / max(1, |num|, |ana|); the worst error per tensor is reported.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl::test {

inline Mat<double> randn(Index rows, Index cols, std::uint64_t seed, double scale = 1.0) {
  Rng rng(seed, 99);
  Mat<double> m(rows, cols);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = scale * rng.normal();
  return m;
}

struct GradReport {
  std::vector<std::pair<std::string, double>> worst;  // (tensor name, worst rel. error)
  double max() const {
    double w = 0;
    for (const auto& p : worst) w = std::max(w, p.second);
    return w;
  }
};

inline double rel_err(double num, double ana) {
  return std::abs(num - ana) / std::max({1.0, std::abs(num), std::abs(ana)});
}

// Coordinates to test: all of them when n <= max_coords, otherwise max_coords random ones.
inline std::vector<Index> coords(Index n, Index max_coords, std::uint64_t seed) {
  std::vector<Index> out;
  if (max_coords < 0 || n <= max_coords) {
    for (Index i = 0; i < n; ++i) out.push_back(i);
  } else {
    Rng rng(seed, 7);
    for (Index k = 0; k < max_coords; ++k)
      out.push_back(static_cast<Index>(rng.below(static_cast<std::uint64_t>(n))));
  }
  return out;
}

// fwd(x) -> const Mat<double>& output; bwd(R) -> Mat<double> dx (empty if the module has no
// input gradient). Checks dx (when check_dx) and every parameter gradient of `module`.
template <class Module, class Fwd, class Bwd>
GradReport gradcheck(Module& module, Mat<double> x, Fwd&& fwd, Bwd&& bwd, std::uint64_t seed,
                     Index max_coords = -1, bool check_dx = true, double h = 1e-6) {
  GradReport rep;
  const Mat<double> R = [&] {
    const Mat<double>& y = fwd(x);
    return randn(y.rows(), y.cols(), seed);
  }();
  auto L = [&](const Mat<double>& in) { return (fwd(in).array() * R.array()).sum(); };

  zero_grads(module);
  fwd(x);
  const Mat<double> dx = bwd(R);
  auto params = collect_params<double>(module);
  std::vector<Mat<double>> grads;
  for (const auto& p : params)
    grads.push_back(Eigen::Map<const Mat<double>>(p.grad, p.rows, p.cols));

  if (check_dx) {
    double worst = 0;
    for (Index i : coords(x.size(), max_coords, seed + 1)) {
      const double keep = x.data()[i];
      x.data()[i] = keep + h;
      const double up = L(x);
      x.data()[i] = keep - h;
      const double dn = L(x);
      x.data()[i] = keep;
      worst = std::max(worst, rel_err((up - dn) / (2 * h), dx.data()[i]));
    }
    rep.worst.emplace_back("x", worst);
  }
  for (std::size_t k = 0; k < params.size(); ++k) {
    double worst = 0;
    double* v = params[k].value;
    for (Index i : coords(params[k].size(), max_coords, seed + 2 + k)) {
      const double keep = v[i];
      v[i] = keep + h;
      const double up = L(x);
      v[i] = keep - h;
      const double dn = L(x);
      v[i] = keep;
      worst = std::max(worst, rel_err((up - dn) / (2 * h), grads[k].data()[i]));
    }
    rep.worst.emplace_back(params[k].name, worst);
  }
  return rep;
}

// Two backward passes after one forward: parameter grads double, dx is overwritten (equal).
// Returns the worst relative deviation.
template <class Module, class Fwd, class Bwd>
double double_backward_error(Module& module, const Mat<double>& x, Fwd&& fwd, Bwd&& bwd,
                             std::uint64_t seed) {
  const Mat<double>& y = fwd(x);
  const Mat<double> R = randn(y.rows(), y.cols(), seed);
  zero_grads(module);
  const Mat<double> dx1 = bwd(R);
  auto params = collect_params<double>(module);
  std::vector<Mat<double>> g1;
  for (const auto& p : params) g1.push_back(Eigen::Map<const Mat<double>>(p.grad, p.rows, p.cols));
  const Mat<double> dx2 = bwd(R);
  double worst = 0;
  if (dx1.size() > 0) worst = (dx1 - dx2).cwiseAbs().maxCoeff();
  for (std::size_t k = 0; k < params.size(); ++k) {
    const Eigen::Map<const Mat<double>> g2(params[k].grad, params[k].rows, params[k].cols);
    const double scale = std::max(1.0, g1[k].cwiseAbs().maxCoeff());
    worst = std::max(worst, (g2 - 2.0 * g1[k]).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

}  // namespace synthrl::test
