#pragma once
// Reader for the oracle files written by tools/dt_oracle.py: per tensor one header line
// "<name> <rows> <cols>" and one line of rows*cols values (row-major).
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "synthrl/core/types.hpp"

namespace dt_test {

using synthrl::Index;
using synthrl::Mat;

class Golden {
 public:
  explicit Golden(const std::string& file) {
    const std::string path = std::string(SYNTHRL_TEST_DATA_DIR) + "/dt/" + file;
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::string header, values;
    while (std::getline(in, header) && std::getline(in, values)) {
      std::istringstream hs(header), vs(values);
      std::string name;
      Index r = 0, c = 0;
      hs >> name >> r >> c;
      Mat<double> m(r, c);
      for (Index i = 0; i < r * c; ++i) vs >> m.data()[i];
      if (!vs) throw std::runtime_error("bad values for " + name + " in " + path);
      t_[name] = m;
    }
  }
  const Mat<double>& operator[](const std::string& name) const {
    auto it = t_.find(name);
    if (it == t_.end()) throw std::runtime_error("golden tensor missing: " + name);
    return it->second;
  }
  bool has(const std::string& name) const { return t_.count(name) != 0; }
  double scalar(const std::string& name) const { return (*this)[name](0, 0); }

 private:
  std::map<std::string, Mat<double>> t_;
};

/// Max relative difference max|a-b| / max(1e-3 * max|b|, |b|) elementwise-style summary.
inline double rel_err(const Eigen::Ref<const Mat<double>>& a,
                      const Eigen::Ref<const Mat<double>>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e300;
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  double worst = 0;
  for (Index i = 0; i < a.size(); ++i) {
    const double d = std::abs(a.data()[i] - b.data()[i]);
    const double den = std::max(std::abs(b.data()[i]), 1e-3 * scale);
    worst = std::max(worst, d / den);
  }
  return worst;
}

}  // namespace dt_test
