#pragma once
// Reader of the named-array text files written by tools/cql_oracle.py:
//   <name> <rows> <cols>\n<rows*cols values>\n   (lines starting with '#' are comments)
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "synthrl/core/types.hpp"

namespace cqltest {

class OracleFile {
 public:
  explicit OracleFile(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream hs(line);
      std::string name;
      long r = 0, c = 0;
      hs >> name >> r >> c;
      synthrl::Mat<double> m(r, c);
      for (long i = 0; i < r * c; ++i) in >> m.data()[i];
      if (!in) throw std::runtime_error("truncated array " + name + " in " + path);
      arrays_[name] = m;
    }
  }
  const synthrl::Mat<double>& get(const std::string& name) const {
    auto it = arrays_.find(name);
    if (it == arrays_.end()) throw std::runtime_error("oracle array missing: " + name);
    return it->second;
  }
  double scalar(const std::string& name) const { return get(name)(0, 0); }
  bool has(const std::string& name) const { return arrays_.count(name) != 0; }

 private:
  std::map<std::string, synthrl::Mat<double>> arrays_;
};

}  // namespace cqltest
