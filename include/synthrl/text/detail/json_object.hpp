#pragma once
/// @file text/detail/json_object.hpp
/// A small strict reader for one JSON object whose values are all integers, such as a
/// Hugging Face `vocab.json` ({"token": id, ...}). RFC 8259 strings (escapes \" \\ \/ \b \f
/// \n \r \t and \uXXXX, surrogate pairs joined, lone surrogates refused, raw bytes must be
/// UTF-8 and above U+001F), integer values in [0, 2^31), no duplicate keys, nothing but
/// whitespace after the object. Errors name the source, line and column of the problem.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/text/utf8.hpp"

namespace synthrl::detail {

class JsonObjectReader {
 public:
  JsonObjectReader(std::string_view text, std::string where, std::string source)
      : s_(text), where_(std::move(where)), source_(std::move(source)) {}

  /// (key as UTF-8, value) in file order.
  std::vector<std::pair<std::string, std::int64_t>> read() {
    std::vector<std::pair<std::string, std::int64_t>> out;
    std::unordered_set<std::string> seen;
    skip_ws();
    expect('{', "'{' opening the object");
    skip_ws();
    if (peek() == '}') {
      ++i_;
    } else {
      for (;;) {
        skip_ws();
        const std::size_t key_at = i_;
        std::string key = read_string();
        if (!seen.insert(key).second)
          error_at(key_at, "duplicate key", quoted(key), "each key once");
        skip_ws();
        expect(':', "':' after a key");
        skip_ws();
        out.emplace_back(std::move(key), read_int());
        skip_ws();
        if (peek() == ',') {
          ++i_;
          continue;
        }
        expect('}', "',' or '}' after a value");
        break;
      }
    }
    skip_ws();
    if (i_ < s_.size()) error_at(i_, "content after the object", describe(i_), "end of file");
    return out;
  }

 private:
  std::string_view s_;
  std::string where_, source_;
  std::size_t i_ = 0;

  int peek() const { return i_ < s_.size() ? static_cast<unsigned char>(s_[i_]) : -1; }
  void skip_ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r'))
      ++i_;
  }
  static std::string quoted(const std::string& v) { return "\"" + v + "\""; }
  std::string describe(std::size_t at) const {
    if (at >= s_.size()) return "end of file";
    const unsigned char c = static_cast<unsigned char>(s_[at]);
    if (c >= 0x20 && c < 0x7F) return std::string("'") + static_cast<char>(c) + "'";
    static const char* hex = "0123456789abcdef";
    return std::string("byte 0x") + hex[c >> 4] + hex[c & 15];
  }
  [[noreturn]] void error_at(std::size_t at, const std::string& what, const std::string& got,
                             const std::string& expected) const {
    std::size_t line = 1, col = 1;
    for (std::size_t k = 0; k < at && k < s_.size(); ++k) {
      if (s_[k] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    fail<DataError>(where_,
                    "'" + source_ + "' line " + std::to_string(line) + ", column " +
                        std::to_string(col) + ": " + what,
                    got, expected);
  }
  void expect(char c, const char* what) {
    if (peek() != static_cast<unsigned char>(c))
      error_at(i_, "expected " + std::string(what), describe(i_), std::string("'") + c + "'");
    ++i_;
  }
  unsigned hex4() {
    unsigned v = 0;
    for (int k = 0; k < 4; ++k) {
      const int c = peek();
      int d = -1;
      if (c >= '0' && c <= '9')
        d = c - '0';
      else if (c >= 'a' && c <= 'f')
        d = c - 'a' + 10;
      else if (c >= 'A' && c <= 'F')
        d = c - 'A' + 10;
      if (d < 0) error_at(i_, "bad \\u escape", describe(i_), "4 hex digits");
      v = v * 16 + static_cast<unsigned>(d);
      ++i_;
    }
    return v;
  }
  std::string read_string() {
    if (peek() != '"') error_at(i_, "expected a string key", describe(i_), "'\"'");
    ++i_;
    std::string out;
    for (;;) {
      if (i_ >= s_.size()) error_at(i_, "unterminated string", "end of file", "'\"'");
      const unsigned char c = static_cast<unsigned char>(s_[i_]);
      if (c == '"') {
        ++i_;
        return out;
      }
      if (c < 0x20)
        error_at(i_, "control character in a string", describe(i_), "an escape such as \\n");
      if (c == '\\') {
        const std::size_t at = i_++;
        const int e = peek();
        ++i_;
        switch (e) {
          case '"':
            out.push_back('"');
            break;
          case '\\':
            out.push_back('\\');
            break;
          case '/':
            out.push_back('/');
            break;
          case 'b':
            out.push_back('\b');
            break;
          case 'f':
            out.push_back('\f');
            break;
          case 'n':
            out.push_back('\n');
            break;
          case 'r':
            out.push_back('\r');
            break;
          case 't':
            out.push_back('\t');
            break;
          case 'u': {
            unsigned cp = hex4();
            if (cp >= 0xDC00 && cp <= 0xDFFF)
              error_at(at, "lone low surrogate", "\\u" + std::string(s_.substr(at + 2, 4)),
                       "a high surrogate first");
            if (cp >= 0xD800 && cp <= 0xDBFF) {
              if (peek() != '\\' || i_ + 1 >= s_.size() || s_[i_ + 1] != 'u')
                error_at(i_, "high surrogate without a low one", describe(i_), "\\uDC00..\\uDFFF");
              i_ += 2;
              const std::size_t lo_at = i_;
              const unsigned lo = hex4();
              if (lo < 0xDC00 || lo > 0xDFFF)
                error_at(lo_at, "high surrogate followed by",
                         "\\u" + std::string(s_.substr(lo_at, 4)), "\\uDC00..\\uDFFF");
              cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
            }
            utf8_append(out, static_cast<char32_t>(cp));
            break;
          }
          default:
            error_at(at, "bad escape", describe(at + 1), "one of \" \\ / b f n r t u");
        }
        continue;
      }
      const Utf8Char u = utf8_decode_at(s_, i_);
      if (u.cp >= 0xDC80 && u.cp <= 0xDCFF)
        error_at(i_, "invalid UTF-8 in a string", describe(i_), "UTF-8");
      out.append(s_.substr(i_, u.size));
      i_ += u.size;
    }
  }
  std::int64_t read_int() {
    const std::size_t at = i_;
    if (peek() == '-') error_at(at, "negative value", describe(at), "an id >= 0");
    if (peek() < '0' || peek() > '9')
      error_at(at, "expected an integer value", describe(at), "a digit");
    std::int64_t v = 0;
    while (peek() >= '0' && peek() <= '9') {
      v = v * 10 + (peek() - '0');
      ++i_;
      if (v > 2147483647)
        error_at(at, "value too large", std::string(s_.substr(at, i_ - at)), "< 2^31");
    }
    if (i_ - at > 1 && s_[at] == '0')
      error_at(at, "leading zero in a number", std::string(s_.substr(at, i_ - at)),
               "no leading zeros");
    if (peek() == '.' || peek() == 'e' || peek() == 'E')
      error_at(i_, "non-integer value", describe(i_), "an integer id");
    return v;
  }
};

/// Parses a JSON object of string keys and integer values (see the file header).
inline std::vector<std::pair<std::string, std::int64_t>> read_json_int_object(
    std::string_view text, const std::string& where, const std::string& source) {
  return JsonObjectReader(text, where, source).read();
}

}  // namespace synthrl::detail
