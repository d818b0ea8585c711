#pragma once
// Test-only helpers: a tiny module with three parameter tensors, the synthetic gradients of
// tools/gen_optim_golden.py, and a reader for its golden trajectory files.

#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "synthrl/core/types.hpp"
#include "synthrl/nn/params.hpp"

namespace optim_test {

using synthrl::Index;
using synthrl::Mat;
using synthrl::RowVec;

/// Three parameters: fc.weight (3, 4), fc.bias (1, 4), emb.weight (5, 2).
template <class T>
struct TinyModule {
  Mat<T> w = Mat<T>::Zero(3, 4), dw = Mat<T>::Zero(3, 4);
  RowVec<T> b = RowVec<T>::Zero(4), db = RowVec<T>::Zero(4);
  Mat<T> e = Mat<T>::Zero(5, 2), de = Mat<T>::Zero(5, 2);

  template <class F>
  void visit_params(F&& f) {
    f("fc.weight", w, dw);
    f("fc.bias", b, db);
    f("emb.weight", e, de);
  }
};

/// init[q][j] = ((3 j + 11 q) % 13 - 6) / 10, as in the generator script.
template <class T>
void set_init(std::vector<synthrl::ParamRef<T>>& ps) {
  for (std::size_t q = 0; q < ps.size(); ++q)
    for (Index j = 0; j < ps[q].size(); ++j)
      ps[q].value[j] =
          static_cast<T>(static_cast<double>((3 * j + 11 * static_cast<Index>(q)) % 13 - 6) / 10.0);
}

/// grad = 0.5 (p - target) + s_k noise, every operation as in the generator script.
template <class T>
void set_grads(std::vector<synthrl::ParamRef<T>>& ps, std::int64_t k) {
  const double s = (k % 2 == 0) ? 1.0 : 0.125;
  for (std::size_t qi = 0; qi < ps.size(); ++qi) {
    const Index q = static_cast<Index>(qi);
    for (Index j = 0; j < ps[qi].size(); ++j) {
      const T tg = static_cast<T>(static_cast<double>((5 * j + 3 * q) % 7 - 3) / 4.0);
      const T nz =
          static_cast<T>(s * (static_cast<double>((7 * j + 13 * k + 5 * q) % 17 - 8) / 16.0));
      ps[qi].grad[j] = (ps[qi].value[j] - tg) * static_cast<T>(0.5) + nz;
    }
  }
}

struct GoldenParam {
  std::string name;
  Index rows = 0, cols = 0;
  std::vector<double> init;
};

/// One tests/data/optim/<case>_<dtype>.txt file.
struct Golden {
  std::string name, dtype, optimizer, decay, sched_kind;
  double lr = 0, beta1 = 0, beta2 = 0, eps = 0, wd = 0;
  std::vector<std::size_t> order;
  std::vector<double> sched_args;
  std::int64_t per_update = 1;
  bool has_clip = false;
  double clip = 0;
  int steps = 0;
  std::vector<GoldenParam> params;
  std::vector<double> lrs, norms;
  std::vector<std::vector<std::vector<double>>> after;  // [k][q][j]
};

inline Golden read_golden(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open golden file " + path);
  Golden g;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    std::string key;
    is >> key;
    if (key == "case") {
      is >> g.name;
    } else if (key == "dtype") {
      is >> g.dtype;
    } else if (key == "optimizer") {
      is >> g.optimizer;
    } else if (key == "hyper") {
      is >> g.lr >> g.beta1 >> g.beta2 >> g.eps >> g.wd;
    } else if (key == "decay") {
      is >> g.decay;
    } else if (key == "order") {
      std::size_t q;
      while (is >> q) g.order.push_back(q);
    } else if (key == "schedule") {
      is >> g.sched_kind;
      std::string tok;
      while (is >> tok) {
        if (tok == "per_update") {
          is >> g.per_update;
          break;
        }
        g.sched_args.push_back(std::stod(tok));
      }
    } else if (key == "clip") {
      std::string tok;
      is >> tok;
      g.has_clip = tok != "none";
      if (g.has_clip) g.clip = std::stod(tok);
    } else if (key == "steps") {
      is >> g.steps;
      g.lrs.assign(static_cast<std::size_t>(g.steps), -1.0);
      g.norms.assign(static_cast<std::size_t>(g.steps), -1.0);
      g.after.resize(static_cast<std::size_t>(g.steps));
    } else if (key == "param") {
      std::size_t q;
      GoldenParam p;
      is >> q >> p.name >> p.rows >> p.cols;
      double v;
      while (is >> v) p.init.push_back(v);
      if (q != g.params.size()) throw std::runtime_error("param records out of order in " + path);
      g.params.push_back(p);
    } else if (key == "lr" || key == "norm") {
      std::size_t k;
      double v;
      is >> k >> v;
      (key == "lr" ? g.lrs : g.norms).at(k) = v;
    } else if (key == "after") {
      std::size_t k, q;
      is >> k >> q;
      auto& row = g.after.at(k);
      if (row.size() <= q) row.resize(q + 1);
      double v;
      while (is >> v) row[q].push_back(v);
    } else {
      throw std::runtime_error("unknown record '" + key + "' in " + path);
    }
  }
  return g;
}

}  // namespace optim_test
