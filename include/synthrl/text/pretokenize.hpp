#pragma once
/// @file text/pretokenize.hpp
/// GPT-2's pre-tokenisation (openai/gpt-2 encoder.py), written out by hand over code points:
///
///   's|'t|'re|'ve|'m|'ll|'d| ?\p{L}+| ?\p{N}+| ?[^\s\p{L}\p{N}]+|\s+(?!\S)|\s+
///
/// At each position the alternatives are tried in order (leftmost-first, as a backtracking
/// regex engine does); the first that matches gives the next piece:
///   1. an apostrophe followed by s, t, re, ve, m, ll or d (lower case only);
///   2.-4. an optional space and a maximal run of letters / numbers / other characters
///      (neither whitespace, letter nor number); the space is kept only if the run follows it;
///   5. a whitespace run up to the end of the text, or up to (not including) the last
///      whitespace character before a non-whitespace one, if that leaves at least one;
///   6. a whitespace run of one character (what is left of case 5).
/// Classes come from text/detail/unicode_tables.hpp; bytes that are not UTF-8 decode to
/// U+DC80..U+DCFF (text/utf8.hpp) and count as "other". The pieces cover the input exactly.

#include <algorithm>
#include <cstddef>
#include <string_view>
#include <vector>

#include "synthrl/text/detail/unicode_tables.hpp"
#include "synthrl/text/utf8.hpp"

namespace synthrl {

/// Character class of the pre-tokenisation pattern.
enum class CharClass : unsigned char { kLetter, kNumber, kSpace, kOther };

namespace detail {
template <std::size_t N>
bool in_ranges(const CodeRange (&table)[N], char32_t cp) {
  const auto it =
      std::upper_bound(std::begin(table), std::end(table), static_cast<std::uint32_t>(cp),
                       [](std::uint32_t v, const CodeRange& r) { return v < r.lo; });
  return it != std::begin(table) && static_cast<std::uint32_t>(cp) <= std::prev(it)->hi;
}
}  // namespace detail

/// Class of a code point (\p{L}, \p{N}, \s or none of them).
inline CharClass char_class(char32_t cp) {
  if (cp < 0x80) {
    if ((cp | 0x20) >= 'a' && (cp | 0x20) <= 'z') return CharClass::kLetter;
    if (cp >= '0' && cp <= '9') return CharClass::kNumber;
    if (cp == ' ' || (cp >= 0x09 && cp <= 0x0D)) return CharClass::kSpace;
    return CharClass::kOther;
  }
  if (detail::in_ranges(detail::kLetterRanges, cp)) return CharClass::kLetter;
  if (detail::in_ranges(detail::kNumberRanges, cp)) return CharClass::kNumber;
  if (detail::in_ranges(detail::kWhitespaceRanges, cp)) return CharClass::kSpace;
  return CharClass::kOther;
}

/// Splits `text` into GPT-2 pre-tokens (views into `text`; see the file header).
inline std::vector<std::string_view> gpt2_pretokenize(std::string_view text) {
  // Decode once: start offsets and classes of the code points, plus the end offset.
  std::vector<std::size_t> off;  // (n + 1)
  std::vector<CharClass> cls;    // (n)
  std::vector<char32_t> cps;     // (n)
  for (std::size_t i = 0; i < text.size();) {
    const Utf8Char c = utf8_decode_at(text, i);
    off.push_back(i);
    cps.push_back(c.cp);
    cls.push_back(char_class(c.cp));
    i += c.size;
  }
  const std::size_t n = cps.size();
  off.push_back(text.size());
  const auto run_end = [&](std::size_t k, CharClass c) {
    while (k < n && cls[k] == c) ++k;
    return k;
  };
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < n) {
    std::size_t j = i;
    if (cps[i] == U'\'' && i + 1 < n) {
      const char32_t a = cps[i + 1], b = i + 2 < n ? cps[i + 2] : 0;
      if (a == U's' || a == U't' || a == U'm' || a == U'd')
        j = i + 2;
      else if ((a == U'r' || a == U'v') && b == U'e')
        j = i + 3;
      else if (a == U'l' && b == U'l')
        j = i + 3;
    }
    if (j == i) {
      const std::size_t s =
          (cps[i] == U' ' && i + 1 < n && cls[i + 1] != CharClass::kSpace) ? i + 1 : i;
      if (cls[s] != CharClass::kSpace) {
        j = run_end(s, cls[s]);  // cases 2-4
      } else {
        const std::size_t e = run_end(i, CharClass::kSpace);
        j = (e == n || e - i == 1) ? e : e - 1;  // case 5, else case 6 (one character)
      }
    }
    out.emplace_back(text.substr(off[i], off[j] - off[i]));
    i = j;
  }
  return out;
}

}  // namespace synthrl
