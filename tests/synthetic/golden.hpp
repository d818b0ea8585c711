#pragma once
// Reader of tests/data/synthetic/*.txt (written by tools/gen_synthetic_golden.py): blocks of
// "key value..." lines between "begin <kind>" and "end".
#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace golden {

struct Block {
  std::string kind;
  std::map<std::string, std::string> values;               // key -> rest of the line
  std::vector<std::pair<std::string, std::string>> lines;  // every line in order
  std::vector<std::vector<std::int64_t>> rows;             // "row i ..." lines

  const std::string& at(const std::string& k) const {
    auto it = values.find(k);
    if (it == values.end()) throw std::runtime_error("golden: missing key " + k);
    return it->second;
  }
  bool has(const std::string& k) const { return values.count(k) != 0; }
  long long i(const std::string& k) const { return std::stoll(at(k)); }
  std::uint64_t u(const std::string& k) const { return std::stoull(at(k)); }
  double d(const std::string& k) const {
    const std::string& s = at(k);
    if (s == "inf") return HUGE_VAL;
    return std::stod(s);
  }
};

inline std::vector<Block> read(const std::string& name) {
  std::ifstream in(std::string(SYNTHRL_TEST_DATA_DIR) + "/synthetic/" + name);
  if (!in) throw std::runtime_error("golden: cannot open " + name);
  std::vector<Block> out;
  std::string line;
  Block* cur = nullptr;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto sp = line.find(' ');
    const std::string key = line.substr(0, sp);
    const std::string rest = sp == std::string::npos ? "" : line.substr(sp + 1);
    if (key == "begin") {
      out.push_back(Block{});
      cur = &out.back();
      cur->kind = rest;
    } else if (key == "end") {
      cur = nullptr;
    } else if (cur) {
      cur->lines.emplace_back(key, rest);
      if (key == "row") {
        std::istringstream is(rest);
        long long idx;
        is >> idx;
        std::vector<std::int64_t> r;
        long long v;
        while (is >> v) r.push_back(v);
        cur->rows.push_back(std::move(r));
      } else {
        cur->values[key] = rest;
      }
    }
  }
  return out;
}

template <class T>
std::vector<T> numbers(const std::string& s) {
  std::istringstream is(s);
  std::vector<T> v;
  T x;
  while (is >> x) v.push_back(x);
  return v;
}

inline std::uint64_t fnv1a_update(std::uint64_t h, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int b = 0; b < 4; ++b) h = (h ^ ((u >> (8 * b)) & 0xFFu)) * 0x100000001B3ULL;
  return h;
}
constexpr std::uint64_t kFnvOffset = 0xCBF29CE484222325ULL;

}  // namespace golden
