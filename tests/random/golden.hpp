#pragma once
// Reader for tests/data/random/golden.txt: lines "<key> <count> <v0> <v1> ...".
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace golden {

inline const std::map<std::string, std::vector<std::string>>& records() {
  static const std::map<std::string, std::vector<std::string>> recs = [] {
    std::map<std::string, std::vector<std::string>> m;
    std::ifstream in(std::string(SYNTHRL_TEST_DATA_DIR) + "/random/golden.txt");
    if (!in) throw std::runtime_error("cannot open random/golden.txt");
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string key;
      std::size_t n = 0;
      ls >> key >> n;
      std::vector<std::string> v(n);
      for (auto& s : v) ls >> s;
      if (!ls) throw std::runtime_error("short record " + key);
      m.emplace(key, std::move(v));
    }
    return m;
  }();
  return recs;
}

inline const std::vector<std::string>& raw(const std::string& key) {
  const auto it = records().find(key);
  if (it == records().end()) throw std::runtime_error("missing golden record " + key);
  return it->second;
}

inline std::vector<std::uint64_t> u64(const std::string& key) {
  std::vector<std::uint64_t> out;
  for (const auto& s : raw(key)) out.push_back(std::strtoull(s.c_str(), nullptr, 10));
  return out;
}

inline std::vector<std::int64_t> i64(const std::string& key) {
  std::vector<std::int64_t> out;
  for (const auto& s : raw(key)) out.push_back(std::strtoll(s.c_str(), nullptr, 10));
  return out;
}

inline std::vector<double> f64(const std::string& key) {
  std::vector<double> out;
  for (const auto& s : raw(key)) out.push_back(std::strtod(s.c_str(), nullptr));
  return out;
}

}  // namespace golden
