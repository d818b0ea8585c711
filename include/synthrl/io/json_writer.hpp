#pragma once
/// @file io/json_writer.hpp
/// A tiny JSON object writer for run logs (config.json, summary.json) so the library itself needs
/// no JSON dependency. Keys keep insertion order; doubles are written with 17 significant digits
/// (round-trip exact); NaN and Inf become null.
///
///   JsonObject j; j.set("final", 71.2).set("seed", 42).set("env", "hopper");
///   std::string text = j.dump();

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace synthrl {

class JsonObject {
 public:
  JsonObject& set(std::string_view key, double v) { return raw(key, number(v)); }
  JsonObject& set(std::string_view key, float v) { return set(key, static_cast<double>(v)); }
  JsonObject& set(std::string_view key, std::int64_t v) { return raw(key, std::to_string(v)); }
  JsonObject& set(std::string_view key, int v) { return set(key, static_cast<std::int64_t>(v)); }
  JsonObject& set(std::string_view key, std::uint64_t v) { return raw(key, std::to_string(v)); }
  JsonObject& set(std::string_view key, bool v) { return raw(key, v ? "true" : "false"); }
  JsonObject& set(std::string_view key, std::string_view v) { return raw(key, quote(v)); }
  JsonObject& set(std::string_view key, const char* v) { return set(key, std::string_view(v)); }
  JsonObject& set(std::string_view key, const JsonObject& v) { return raw(key, v.dump()); }
  JsonObject& set(std::string_view key, const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + number(v[i]);
    return raw(key, s + "]");
  }
  /// Inserts already-serialised JSON text as the value of `key`.
  JsonObject& raw(std::string_view key, std::string value) {
    for (auto& [k, val] : items_)
      if (k == key) {
        val = std::move(value);
        return *this;
      }
    items_.emplace_back(std::string(key), std::move(value));
    return *this;
  }

  std::string dump(int indent = 0) const {
    std::string out = "{";
    const std::string nl = indent > 0 ? "\n" : "";
    const std::string pad(static_cast<std::size_t>(indent > 0 ? indent : 0), ' ');
    for (std::size_t i = 0; i < items_.size(); ++i) {
      out += (i ? "," : "") + nl + pad + quote(items_[i].first) + (indent > 0 ? ": " : ":") +
             items_[i].second;
    }
    return out + nl + "}";
  }

  static std::string number(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
  }
  static std::string quote(std::string_view s) {
    std::string out = "\"";
    for (char c : s) {
      switch (c) {
        case '"':
          out += "\\\"";
          break;
        case '\\':
          out += "\\\\";
          break;
        case '\n':
          out += "\\n";
          break;
        case '\t':
          out += "\\t";
          break;
        case '\r':
          out += "\\r";
          break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", c);
            out += buf;
          } else {
            out += c;
          }
      }
    }
    return out + "\"";
  }

 private:
  std::vector<std::pair<std::string, std::string>> items_;
};

}  // namespace synthrl
