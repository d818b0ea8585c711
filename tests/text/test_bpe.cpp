// GPT-2 byte-level BPE: ids token for token against tools/bpe_oracle.py (an independent
// implementation of openai/gpt-2's encoder.py with the `regex` module), round trips, the
// pieces (UTF-8 decoding, Unicode classes, pre-tokenisation, the vocab.json reader) and errors.
#include <catch2/catch.hpp>

#include <cstdint>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "synthrl/text/bpe.hpp"

using namespace synthrl;

namespace {

const std::string kDir = std::string(SYNTHRL_TEST_DATA_DIR) + "/text/";

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string unhex(const std::string& h) {
  REQUIRE(h.size() % 2 == 0);
  std::string out;
  for (std::size_t i = 0; i < h.size(); i += 2)
    out.push_back(static_cast<char>(std::stoi(h.substr(i, 2), nullptr, 16)));
  return out;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t k = s.find(sep, pos);
    out.push_back(s.substr(pos, k == std::string::npos ? std::string::npos : k - pos));
    if (k == std::string::npos) return out;
    pos = k + 1;
  }
}

std::vector<std::int32_t> ints(const std::string& s) {
  std::vector<std::int32_t> out;
  std::istringstream is(s);
  for (long v; is >> v;) out.push_back(static_cast<std::int32_t>(v));
  return out;
}

Gpt2Bpe oracle_bpe() { return Gpt2Bpe::from_files(kDir + "vocab.json", kDir + "merges.txt"); }

std::string what_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEST_CASE("Gpt2Bpe: ids match the oracle on the sample text", "[text]") {
  Gpt2Bpe bpe = oracle_bpe();
  CHECK(bpe.merges() == 282);
  CHECK(bpe.tokens() == static_cast<std::size_t>(bpe.vocab_size()));
  CHECK(bpe.token_id("<|endoftext|>") == bpe.vocab_size() - 1);
  const std::string sample = slurp(kDir + "sample.txt");
  const std::vector<std::int32_t> expected = ints(slurp(kDir + "sample_ids.txt"));
  REQUIRE(expected.size() > 1000);
  const std::vector<std::int32_t> ids = bpe.encode(sample);
  REQUIRE(ids.size() == expected.size());
  for (std::size_t k = 0; k < ids.size(); ++k) {
    INFO("token " << k);
    CHECK(ids[k] == expected[k]);
  }
  CHECK(ids.size() < sample.size() * 3 / 5);  // the merges compress
  CHECK(bpe.decode(ids) == sample);
  CHECK(bpe.encode(sample) == ids);  // warm cache, same ids
}

TEST_CASE("Gpt2Bpe: a text longer than a block gives the ids of its pieces", "[text]") {
  Gpt2Bpe bpe = oracle_bpe();
  const std::string sample = slurp(kDir + "sample.txt");
  const std::vector<std::int32_t> one = ints(slurp(kDir + "sample_ids.txt"));
  // The sample ends with "\n" and starts with a letter, so copies split into the same pieces.
  std::string text;
  std::vector<std::int32_t> expected;
  while (text.size() <= 2 * Gpt2Bpe::kBlockBytes + 5000) {
    text += sample;
    expected.insert(expected.end(), one.begin(), one.end());
  }
  CHECK(bpe.encode(text) == expected);
  // One piece longer than a block (a run of letters) stays one piece.
  const std::string run(Gpt2Bpe::kBlockBytes + 3, 'q');
  const std::vector<std::int32_t> ids = bpe.encode(" " + run + "!");
  CHECK(bpe.decode(ids) == " " + run + "!");
  CHECK(ids.back() == bpe.token_id("!"));
}

TEST_CASE("Gpt2Bpe: pieces and ids match the oracle on edge cases", "[text]") {
  Gpt2Bpe bpe = oracle_bpe();
  std::istringstream cases(slurp(kDir + "cases.txt"));
  int n = 0;
  for (std::string line; std::getline(cases, line);) {
    const std::vector<std::string> cols = split(line, '\t');
    REQUIRE(cols.size() == 3);
    const std::string input = unhex(cols[0]);
    INFO("case " << n << ": hex " << cols[0]);
    std::vector<std::string> pieces;
    for (const std::string_view p : gpt2_pretokenize(input)) pieces.emplace_back(p);
    std::vector<std::string> want;
    if (!cols[1].empty())
      for (const std::string& h : split(cols[1], ',')) want.push_back(unhex(h));
    CHECK(pieces == want);
    const std::vector<std::int32_t> ids = bpe.encode(input);
    CHECK(ids == ints(cols[2]));
    CHECK(bpe.decode(ids) == input);
    ++n;
  }
  CHECK(n >= 40);
}

TEST_CASE("Gpt2Bpe: every byte string round-trips", "[text]") {
  Gpt2Bpe bpe = oracle_bpe();
  std::mt19937 gen(7);  // raw engine output is the same on every standard library
  const std::string alphabet =
      "aet 's\n\t.,0"
      "\xc3\xa9"
      "\xe4\xb8\xad"
      "\xf0\x9f\x91\x8d"
      "\xff\x80";
  for (int trial = 0; trial < 300; ++trial) {
    std::string x;
    const unsigned len = gen() % 40;
    for (unsigned k = 0; k < len; ++k)
      x.push_back(trial % 2 ? static_cast<char>(gen() & 0xFF) : alphabet[gen() % alphabet.size()]);
    std::size_t covered = 0;
    for (const std::string_view p : gpt2_pretokenize(x)) {
      CHECK(!p.empty());
      CHECK(p.data() == x.data() + covered);
      covered += p.size();
    }
    CHECK(covered == x.size());
    const std::vector<std::int32_t> ids = bpe.encode(x);
    CHECK(bpe.decode(ids) == x);
    for (const std::int32_t id : ids) CHECK((id >= 0 && id < bpe.vocab_size()));
  }
}

TEST_CASE("gpt2_byte_to_unicode: GPT-2's table and its inverse", "[text]") {
  const auto& t = gpt2_byte_to_unicode();
  CHECK(t[' '] == 0x120);   // 'Ġ'
  CHECK(t['\n'] == 0x10A);  // 'Ċ'
  CHECK(t[0] == 0x100);
  CHECK(t[0xAD] == 0x143);
  CHECK(t['A'] == 'A');
  CHECK(t[0xFF] == 0xFF);
  for (unsigned b = 0; b < 256; ++b) CHECK(gpt2_unicode_to_byte(t[b]) == static_cast<int>(b));
  CHECK(gpt2_unicode_to_byte(' ') == -1);
  CHECK(gpt2_unicode_to_byte(0x144) == -1);
}

TEST_CASE("utf8_decode_at: strict decoding, invalid bytes escape one at a time", "[text]") {
  const auto dec = [](const std::string& s) {
    std::vector<char32_t> out;
    for (std::size_t i = 0; i < s.size();) {
      const Utf8Char c = utf8_decode_at(s, i);
      out.push_back(c.cp);
      i += c.size;
    }
    return out;
  };
  CHECK(dec("a\xc3\xa9") == std::vector<char32_t>{U'a', 0xE9});
  CHECK(dec("\xf0\x9f\x91\x8d") == std::vector<char32_t>{0x1F44D});
  CHECK(dec("\xe2\x82x") == std::vector<char32_t>{0xDCE2, 0xDC82, U'x'});
  CHECK(dec("\xed\xa0\x80") == std::vector<char32_t>{0xDCED, 0xDCA0, 0xDC80});  // encoded surrogate
  CHECK(dec("\xc0\xaf") == std::vector<char32_t>{0xDCC0, 0xDCAF});              // overlong
  CHECK(dec("\xf4\x90\x80\x80") == std::vector<char32_t>{0xDCF4, 0xDC90, 0xDC80, 0xDC80});
  CHECK(dec("\xef\xbf\xbf") == std::vector<char32_t>{0xFFFF});
  CHECK(utf8_valid("caf\xc3\xa9"));
  CHECK_FALSE(utf8_valid("caf\xc3"));
  std::string s;
  for (char32_t cp : {U'a', char32_t{0xE9}, char32_t{0x4E2D}, char32_t{0x10FFFF}})
    utf8_append(s, cp);
  CHECK(dec(s) == std::vector<char32_t>{U'a', 0xE9, 0x4E2D, 0x10FFFF});
}

TEST_CASE("char_class: letters, numbers and whitespace from the Unicode tables", "[text]") {
  CHECK(char_class(U'z') == CharClass::kLetter);
  CHECK(char_class(0xE9) == CharClass::kLetter);     // é
  CHECK(char_class(0x3B1) == CharClass::kLetter);    // α
  CHECK(char_class(0x4E2D) == CharClass::kLetter);   // 中
  CHECK(char_class(0x2F800) == CharClass::kLetter);  // CJK compatibility ideograph
  CHECK(char_class(U'7') == CharClass::kNumber);
  CHECK(char_class(0x663) == CharClass::kNumber);   // Arabic-Indic 3
  CHECK(char_class(0x216B) == CharClass::kNumber);  // Ⅻ (Nl)
  CHECK(char_class(0xBD) == CharClass::kNumber);    // ½ (No)
  CHECK(char_class(0x3000) == CharClass::kSpace);
  CHECK(char_class(0x85) == CharClass::kSpace);
  CHECK(char_class(0xA0) == CharClass::kSpace);
  CHECK(char_class(0x1C) == CharClass::kOther);     // isspace() in Python, not White_Space
  CHECK(char_class(0x301) == CharClass::kOther);    // combining acute (Mn)
  CHECK(char_class(0x1F44D) == CharClass::kOther);  // emoji
  CHECK(char_class(0xDCFF) == CharClass::kOther);   // escaped invalid byte
  CHECK(char_class(0x10FFFF) == CharClass::kOther);
  const auto sorted = [](const auto& table) {
    for (std::size_t k = 0; k < std::size(table); ++k) {
      if (table[k].lo > table[k].hi) return false;
      if (k && table[k].lo <= table[k - 1].hi + 1) return false;  // disjoint, not adjacent
    }
    return true;
  };
  CHECK(sorted(detail::kLetterRanges));
  CHECK(sorted(detail::kNumberRanges));
  CHECK(sorted(detail::kWhitespaceRanges));
  CHECK(std::string(detail::kUnicodeTablesVersion).size() >= 5);
}

TEST_CASE("read_json_int_object: escapes, surrogate pairs, raw UTF-8 and strict errors", "[text]") {
  const auto parse = [](const std::string& s) {
    return detail::read_json_int_object(s, "T::f", "v.json");
  };
  const auto r = parse(
      " {\"a\\u00e9\\ud83d\\ude00\\n\": 3, \"\\\"\\\\\\/\\b\\f\\r\\t\": 0,\n "
      "\"\xc3\xa9\xe4\xb8\xad\" : 2147483647 } \n");
  REQUIRE(r.size() == 3);
  CHECK(r[0].first == "a\xc3\xa9\xf0\x9f\x98\x80\n");
  CHECK(r[0].second == 3);
  CHECK(r[1].first == "\"\\/\b\f\r\t");
  CHECK(r[2].first == "\xc3\xa9\xe4\xb8\xad");
  CHECK(r[2].second == 2147483647);
  CHECK(parse("{}").empty());
  CHECK_THAT(what_of([&] { parse("{\"a\": 1,\n \"b\" 2}"); }),
             Catch::Contains("'v.json' line 2, column 6: expected ':' after a key") &&
                 Catch::StartsWith("T::f: "));
  CHECK_THAT(what_of([&] { parse("{\"a\": 1, \"a\": 2}"); }), Catch::Contains("duplicate key"));
  CHECK_THAT(what_of([&] { parse("{\"\\ud83d\": 1}"); }),
             Catch::Contains("high surrogate without a low one"));
  CHECK_THAT(what_of([&] { parse("{\"\\ude00\": 1}"); }), Catch::Contains("lone low surrogate"));
  CHECK_THAT(what_of([&] { parse("{\"\\ud83dx\\u0041\": 1}"); }),
             Catch::Contains("high surrogate"));
  CHECK_THAT(what_of([&] { parse("{\"\\ud83d\\u0041\": 1}"); }),
             Catch::Contains("high surrogate followed by"));
  CHECK_THAT(what_of([&] { parse("{\"\\u12g4\": 1}"); }), Catch::Contains("bad \\u escape"));
  CHECK_THAT(what_of([&] { parse("{\"\\q\": 1}"); }), Catch::Contains("bad escape"));
  CHECK_THAT(what_of([&] { parse("{\"a\": 1,}"); }), Catch::Contains("expected a string key"));
  CHECK_THAT(what_of([&] { parse("{\"a\": 01}"); }), Catch::Contains("leading zero"));
  CHECK_THAT(what_of([&] { parse("{\"a\": -1}"); }), Catch::Contains("negative"));
  CHECK_THAT(what_of([&] { parse("{\"a\": 1.5}"); }), Catch::Contains("non-integer"));
  CHECK_THAT(what_of([&] { parse("{\"a\": 2147483648}"); }), Catch::Contains("too large"));
  CHECK_THAT(what_of([&] { parse("{\"a\": \"1\"}"); }),
             Catch::Contains("expected an integer value"));
  CHECK_THAT(what_of([&] { parse("{\"a\": 1} x"); }), Catch::Contains("content after the object"));
  CHECK_THAT(what_of([&] { parse("{\"a\tb\": 1}"); }), Catch::Contains("control character"));
  CHECK_THAT(what_of([&] { parse("{\"a\xff\": 1}"); }), Catch::Contains("invalid UTF-8"));
  CHECK_THAT(what_of([&] { parse("{\"a\": 1"); }), Catch::Contains("(got end of file"));
  CHECK_THAT(what_of([&] { parse("[1]"); }), Catch::Contains("expected '{'"));
  CHECK_THROWS_AS(parse("{\"abc"), DataError);
}

TEST_CASE("Gpt2Bpe: malformed files and unknown ids are refused with clear errors", "[text]") {
  // A complete byte alphabet, spelt as GPT-2 spells it, plus extra tokens.
  const auto vocab = [](const std::string& extra, int skip_byte = -1) {
    std::string j = "{";
    int id = 0;
    for (unsigned b = 0; b < 256; ++b) {
      if (static_cast<int>(b) == skip_byte) continue;
      std::string key;
      utf8_append(key, gpt2_byte_to_unicode()[b]);
      if (key == "\"" || key == "\\") key = "\\" + key;
      j += (id ? ", \"" : "\"") + key + "\": " + std::to_string(id);
      ++id;
    }
    return j + extra + "}";
  };
  const std::string ok = vocab(
      ", \"\xc4\xa0"
      "a\": 256, \"\xc4\xa0"
      "ab\": 257, \"\xf0\x9f\x98\x80\": 300");
  Gpt2Bpe b = Gpt2Bpe::from_strings(ok,
                                    "#version: 0.2\n\xc4\xa0 a\n\xc4\xa0"
                                    "a b\r\n\n");
  CHECK(b.vocab_size() == 301);
  CHECK(b.tokens() == 259);
  CHECK(b.merges() == 2);
  CHECK(b.encode(" ab a") == std::vector<std::int32_t>{257, 256});
  CHECK(b.encode("ab") == std::vector<std::int32_t>{b.token_id("a"), b.token_id("b")});
  const std::vector<std::int32_t> gap{258}, neg{-1}, big{301}, emoji{300};
  CHECK_THROWS_AS(b.decode(gap), OutOfRange);  // no token has id 258
  CHECK_THROWS_AS(b.decode(neg), OutOfRange);
  CHECK_THROWS_AS(b.decode(big), OutOfRange);
  CHECK_THAT(what_of([&] { b.decode(emoji); }),
             Catch::Contains("not spelt in GPT-2's byte alphabet"));
  // Merges without a header line are all used.
  CHECK(Gpt2Bpe::from_strings(ok, "\xc4\xa0 a").encode(" a") == std::vector<std::int32_t>{256});

  CHECK_THAT(what_of([&] { Gpt2Bpe::from_strings(vocab("", 'Q'), ""); }),
             Catch::Contains("has no token for byte 81"));
  CHECK_THAT(what_of([&] { Gpt2Bpe::from_strings(ok, "#version: 0.2\na b\n"); }),
             Catch::Contains("'merges.txt' line 2: the merged token is not in the vocabulary"));
  CHECK_THAT(what_of([&] { Gpt2Bpe::from_strings(ok, "#version: 0.2\n\nx y\n"); }),
             Catch::Contains("'merges.txt' line 2"));
  CHECK_THAT(what_of([&] { Gpt2Bpe::from_strings(ok, "a  b\n"); }),
             Catch::Contains("two tokens separated by one space"));
  CHECK_THAT(what_of([&] { Gpt2Bpe::from_strings(ok, "a b c\n"); }), Catch::Contains("line 1"));
  CHECK_THAT(what_of([&] { Gpt2Bpe::from_strings(ok, "\xf0\x9f\x98\x80 a\n"); }),
             Catch::Contains("byte alphabet"));
  CHECK_THAT(what_of([&] { Gpt2Bpe::from_strings(vocab(", \"xyz\": 5"), ""); }),
             Catch::Contains("one token per id"));
  CHECK_THAT(what_of([&] { Gpt2Bpe::from_strings("{}", ""); }), Catch::Contains("no tokens"));
  CHECK_THROWS_AS(Gpt2Bpe::from_files(kDir + "no-such-vocab.json", kDir + "merges.txt"), IoError);
  CHECK_THAT(what_of([&] { Gpt2Bpe::from_files(kDir + "merges.txt", kDir + "merges.txt"); }),
             Catch::Contains("merges.txt' line 1, column 1: expected '{'"));
}
