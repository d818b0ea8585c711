#pragma once
// Loader for the golden files written by tools/gen_nn_golden.py: per tensor a header line
// "<name> <rows> <cols>" followed by one line of rows*cols row-major values.

#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

#include "synthrl/core/types.hpp"

namespace synthrl::test {

inline std::map<std::string, Mat<double>> load_golden(const std::string& file) {
  const std::string path = std::string(SYNTHRL_TEST_DATA_DIR) + "/nn/" + file;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::map<std::string, Mat<double>> out;
  std::string name;
  Index r = 0, c = 0;
  while (in >> name >> r >> c) {
    Mat<double> m(r, c);
    for (Index i = 0; i < m.size(); ++i)
      if (!(in >> m.data()[i]))
        throw std::runtime_error("truncated tensor " + name + " in " + path);
    out.emplace(name, std::move(m));
  }
  return out;
}

// max |a - b| / max |b| (max-norm relative difference); shapes must agree.
template <class A, class B>
double max_rel_diff(const A& a, const B& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e300;
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

}  // namespace synthrl::test
