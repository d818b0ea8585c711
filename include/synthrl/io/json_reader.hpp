#pragma once
/// @file io/json_reader.hpp
/// JSON text (RFC 8259) read back: the config a run records (config.json, a checkpoint's
/// `config` attribute, both written by io/json_writer.hpp). Strict: one value with surrounding
/// whitespace; strings of well-formed UTF-8 without control characters, escapes \" \\ \/ \b \f
/// \n \r \t \uXXXX (surrogates in pairs); numbers -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?,
/// kept as written so that 64-bit seeds convert exactly; nesting at most 256 deep. In an object
/// with a repeated key the last value counts.

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/error.hpp"

namespace synthrl {

/// A parsed JSON value: null, true/false, a number (its literal), a string, an array or an
/// object (members in order).
class JsonValue {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  /// Parses `text`; DataError "<where>: <what> is not JSON" when it is not one JSON value.
  static JsonValue parse(std::string_view text, std::string_view where, std::string_view what) {
    Parser p{text, 0};
    JsonValue v;
    if (!p.value(v, 0) || (p.skip_ws(), p.i != text.size()))
      fail<DataError>(where, std::string(what) + " is not JSON");
    return v;
  }

  /// `{}`.
  static JsonValue object() {
    JsonValue v;
    v.type_ = Type::kObject;
    return v;
  }

  Type type() const { return type_; }
  bool is_object() const { return type_ == Type::kObject; }

  /// The member `key` of an object; nullptr when absent (or this is no object).
  const JsonValue* find(std::string_view key) const {
    for (auto it = members_.rbegin(); it != members_.rend(); ++it)
      if (it->first == key) return &it->second;
    return nullptr;
  }
  bool contains(std::string_view key) const { return find(key) != nullptr; }

  /// The value as V (std::string, bool, double, a signed or unsigned integer, or
  /// std::vector<double>); DataError "<where>: <what> is not <type>" otherwise.
  /// Integers take an integer literal in range, or a number with a fraction (truncated).
  template <class V>
  V get(std::string_view where, std::string_view what) const {
    if constexpr (std::is_same_v<V, std::string>) {
      if (type_ != Type::kString) mismatch(where, what, "a string");
      return text_;
    } else if constexpr (std::is_same_v<V, bool>) {
      if (type_ != Type::kBool) mismatch(where, what, "true or false");
      return bool_;
    } else if constexpr (std::is_floating_point_v<V>) {
      if (type_ != Type::kNumber) mismatch(where, what, "a number");
      return static_cast<V>(std::strtod(text_.c_str(), nullptr));
    } else if constexpr (std::is_integral_v<V>) {
      if (type_ != Type::kNumber) mismatch(where, what, "a number");
      return integer<V>(where, what);
    } else {
      static_assert(std::is_same_v<V, std::vector<double>>, "JsonValue::get: unsupported type");
      if (type_ != Type::kArray) mismatch(where, what, "an array of numbers");
      std::vector<double> out;
      for (const JsonValue& e : items_) out.push_back(e.get<double>(where, what));
      return out;
    }
  }

 private:
  [[noreturn]] static void mismatch(std::string_view where, std::string_view what,
                                    const char* expected) {
    fail<DataError>(where, std::string(what) + " is not " + expected);
  }

  template <class V>
  V integer(std::string_view where, std::string_view what) const {
    const bool whole = text_.find_first_of(".eE") == std::string::npos;
    char* end = nullptr;
    errno = 0;
    if (!whole) {
      const double d = std::strtod(text_.c_str(), nullptr);
      if (!(d >= static_cast<double>(std::numeric_limits<V>::min()) &&
            d < static_cast<double>(std::numeric_limits<V>::max())))
        mismatch(where, what, "an integer in range");
      return static_cast<V>(d);
    }
    if constexpr (std::is_unsigned_v<V>) {
      const unsigned long long u = std::strtoull(text_.c_str(), &end, 10);
      if (text_[0] == '-' || errno == ERANGE || u > std::numeric_limits<V>::max())
        mismatch(where, what, "an integer in range");
      return static_cast<V>(u);
    } else {
      const long long s = std::strtoll(text_.c_str(), &end, 10);
      if (errno == ERANGE || s < std::numeric_limits<V>::min() || s > std::numeric_limits<V>::max())
        mismatch(where, what, "an integer in range");
      return static_cast<V>(s);
    }
  }

  struct Parser {
    std::string_view s;
    std::size_t i;

    void skip_ws() {
      while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
    }
    bool literal(std::string_view word) {
      if (s.substr(i, word.size()) != word) return false;
      i += word.size();
      return true;
    }
    bool digits() {
      const std::size_t from = i;
      while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
      return i > from;
    }
    bool number(JsonValue& v) {
      const std::size_t from = i;
      if (i < s.size() && s[i] == '-') ++i;
      if (i < s.size() && s[i] == '0')
        ++i;
      else if (!(i < s.size() && s[i] >= '1' && s[i] <= '9') || !digits())
        return false;
      if (i < s.size() && s[i] == '.' && (++i, !digits())) return false;
      if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
        ++i;
        if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
        if (!digits()) return false;
      }
      v.type_ = Type::kNumber;
      v.text_ = std::string(s.substr(from, i - from));
      return true;
    }
    bool hex4(std::uint32_t& u) {
      if (i + 4 > s.size()) return false;
      u = 0;
      for (int k = 0; k < 4; ++k) {
        const char c = s[i++];
        const int d = c >= '0' && c <= '9'   ? c - '0'
                      : c >= 'a' && c <= 'f' ? c - 'a' + 10
                      : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                             : -1;
        if (d < 0) return false;
        u = u * 16 + static_cast<std::uint32_t>(d);
      }
      return true;
    }
    static void put_utf8(std::string& out, std::uint32_t u) {
      if (u < 0x80) {
        out += static_cast<char>(u);
      } else if (u < 0x800) {
        out += static_cast<char>(0xC0 | (u >> 6));
        out += static_cast<char>(0x80 | (u & 0x3F));
      } else if (u < 0x10000) {
        out += static_cast<char>(0xE0 | (u >> 12));
        out += static_cast<char>(0x80 | ((u >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (u & 0x3F));
      } else {
        out += static_cast<char>(0xF0 | (u >> 18));
        out += static_cast<char>(0x80 | ((u >> 12) & 0x3F));
        out += static_cast<char>(0x80 | ((u >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (u & 0x3F));
      }
    }
    // One well-formed UTF-8 sequence starting at s[i] >= 0x80 (no overlongs or surrogates).
    bool utf8(std::string& out) {
      const auto b0 = static_cast<unsigned char>(s[i]);
      int n = 0;
      std::uint32_t u = 0, lo = 0;
      if (b0 >= 0xC2 && b0 <= 0xDF)
        n = 1, u = b0 & 0x1F, lo = 0x80;
      else if (b0 >= 0xE0 && b0 <= 0xEF)
        n = 2, u = b0 & 0x0F, lo = 0x800;
      else if (b0 >= 0xF0 && b0 <= 0xF4)
        n = 3, u = b0 & 0x07, lo = 0x10000;
      else
        return false;
      if (i + static_cast<std::size_t>(n) >= s.size()) return false;
      for (int k = 1; k <= n; ++k) {
        const auto b = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
        if ((b & 0xC0) != 0x80) return false;
        u = (u << 6) | (b & 0x3F);
      }
      if (u < lo || u > 0x10FFFF || (u >= 0xD800 && u <= 0xDFFF)) return false;
      out.append(s.substr(i, static_cast<std::size_t>(n) + 1));
      i += static_cast<std::size_t>(n) + 1;
      return true;
    }
    bool string(std::string& out) {
      if (!(i < s.size() && s[i] == '"')) return false;
      ++i;
      while (i < s.size()) {
        const auto c = static_cast<unsigned char>(s[i]);
        if (c == '"') return ++i, true;
        if (c < 0x20) return false;
        if (c >= 0x80) {
          if (!utf8(out)) return false;
          continue;
        }
        ++i;
        if (c != '\\') {
          out += static_cast<char>(c);
          continue;
        }
        if (i >= s.size()) return false;
        const char e = s[i++];
        switch (e) {
          case '"':
            out += '"';
            break;
          case '\\':
            out += '\\';
            break;
          case '/':
            out += '/';
            break;
          case 'b':
            out += '\b';
            break;
          case 'f':
            out += '\f';
            break;
          case 'n':
            out += '\n';
            break;
          case 'r':
            out += '\r';
            break;
          case 't':
            out += '\t';
            break;
          case 'u': {
            std::uint32_t u = 0;
            if (!hex4(u)) return false;
            if (u >= 0xDC00 && u <= 0xDFFF) return false;
            if (u >= 0xD800 && u <= 0xDBFF) {
              std::uint32_t lo = 0;
              if (!literal("\\u") || !hex4(lo) || lo < 0xDC00 || lo > 0xDFFF) return false;
              u = 0x10000 + ((u - 0xD800) << 10) + (lo - 0xDC00);
            }
            put_utf8(out, u);
            break;
          }
          default:
            return false;
        }
      }
      return false;
    }
    bool value(JsonValue& v, int depth) {
      skip_ws();
      if (i >= s.size() || depth > 256) return false;
      const char c = s[i];
      if (c == '{') {
        ++i;
        v.type_ = Type::kObject;
        skip_ws();
        if (i < s.size() && s[i] == '}') return ++i, true;
        while (true) {
          skip_ws();
          std::string key;
          if (!string(key)) return false;
          skip_ws();
          if (!(i < s.size() && s[i] == ':')) return false;
          ++i;
          JsonValue member;
          if (!value(member, depth + 1)) return false;
          v.members_.emplace_back(std::move(key), std::move(member));
          skip_ws();
          if (i < s.size() && s[i] == ',') {
            ++i;
            continue;
          }
          if (i < s.size() && s[i] == '}') return ++i, true;
          return false;
        }
      }
      if (c == '[') {
        ++i;
        v.type_ = Type::kArray;
        skip_ws();
        if (i < s.size() && s[i] == ']') return ++i, true;
        while (true) {
          JsonValue item;
          if (!value(item, depth + 1)) return false;
          v.items_.push_back(std::move(item));
          skip_ws();
          if (i < s.size() && s[i] == ',') {
            ++i;
            continue;
          }
          if (i < s.size() && s[i] == ']') return ++i, true;
          return false;
        }
      }
      if (c == '"') {
        v.type_ = Type::kString;
        return string(v.text_);
      }
      if (literal("true")) return v.type_ = Type::kBool, v.bool_ = true, true;
      if (literal("false")) return v.type_ = Type::kBool, v.bool_ = false, true;
      if (literal("null")) return v.type_ = Type::kNull, true;
      return number(v);
    }
  };

  Type type_ = Type::kNull;
  bool bool_ = false;
  std::string text_;                                        ///< a string, or a number's literal
  std::vector<JsonValue> items_;                            ///< an array's elements
  std::vector<std::pair<std::string, JsonValue>> members_;  ///< an object's members, in order
};

}  // namespace synthrl
