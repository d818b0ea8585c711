#pragma once
/// @file text/utf8.hpp
/// UTF-8 code points, decoded the way Python decodes bytes with errors="surrogateescape":
/// a well-formed sequence (Unicode table 3-7: no overlong forms, no surrogates, at most
/// U+10FFFF) gives its code point; any other byte b gives the lone surrogate U+DC00 + b and
/// advances by one byte. Every byte string therefore decodes, and re-encoding restores it.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace synthrl {

/// One decoded code point and the number of bytes it spans.
struct Utf8Char {
  char32_t cp;       ///< code point, or U+DC80..U+DCFF for an invalid byte
  std::size_t size;  ///< bytes consumed (1..4)
};

/// Decodes the code point at `s[i]` (`i < s.size()`), see the file header.
inline Utf8Char utf8_decode_at(std::string_view s, std::size_t i) {
  const auto at = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char b0 = at(i);
  const Utf8Char bad{static_cast<char32_t>(0xDC00u + b0), 1};
  if (b0 < 0x80) return {b0, 1};
  const std::size_t left = s.size() - i;
  const auto cont = [&](std::size_t k, unsigned lo = 0x80, unsigned hi = 0xBF) {
    return k < left && at(i + k) >= lo && at(i + k) <= hi;
  };
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    if (!cont(1)) return bad;
    return {static_cast<char32_t>(((b0 & 0x1Fu) << 6) | (at(i + 1) & 0x3Fu)), 2};
  }
  if (b0 >= 0xE0 && b0 <= 0xEF) {
    const unsigned lo = b0 == 0xE0 ? 0xA0 : 0x80, hi = b0 == 0xED ? 0x9F : 0xBF;
    if (!cont(1, lo, hi) || !cont(2)) return bad;
    return {static_cast<char32_t>(((b0 & 0x0Fu) << 12) | ((at(i + 1) & 0x3Fu) << 6) |
                                  (at(i + 2) & 0x3Fu)),
            3};
  }
  if (b0 >= 0xF0 && b0 <= 0xF4) {
    const unsigned lo = b0 == 0xF0 ? 0x90 : 0x80, hi = b0 == 0xF4 ? 0x8F : 0xBF;
    if (!cont(1, lo, hi) || !cont(2) || !cont(3)) return bad;
    return {static_cast<char32_t>(((b0 & 0x07u) << 18) | ((at(i + 1) & 0x3Fu) << 12) |
                                  ((at(i + 2) & 0x3Fu) << 6) | (at(i + 3) & 0x3Fu)),
            4};
  }
  return bad;
}

/// Appends the UTF-8 form of `cp` (< 0x110000, not a surrogate) to `out`.
inline void utf8_append(std::string& out, char32_t cp) {
  const auto put = [&](std::uint32_t v) {
    out.push_back(static_cast<char>(static_cast<unsigned char>(v)));
  };
  const std::uint32_t c = cp;
  if (c < 0x80) {
    put(c);
  } else if (c < 0x800) {
    put(0xC0 | (c >> 6));
    put(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    put(0xE0 | (c >> 12));
    put(0x80 | ((c >> 6) & 0x3F));
    put(0x80 | (c & 0x3F));
  } else {
    put(0xF0 | (c >> 18));
    put(0x80 | ((c >> 12) & 0x3F));
    put(0x80 | ((c >> 6) & 0x3F));
    put(0x80 | (c & 0x3F));
  }
}

/// True if `s` is well-formed UTF-8 throughout.
inline bool utf8_valid(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const Utf8Char c = utf8_decode_at(s, i);
    if (c.cp >= 0xDC80 && c.cp <= 0xDCFF) return false;
    i += c.size;
  }
  return true;
}

}  // namespace synthrl
