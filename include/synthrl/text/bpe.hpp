#pragma once
/// @file text/bpe.hpp
/// GPT-2's byte-level byte-pair encoding (openai/gpt-2 encoder.py; Hugging Face GPT2Tokenizer)
/// from the standard `vocab.json` + `merges.txt` files.
///
///   bytes_to_unicode   byte b -> code point: b itself for the 188 printable bytes
///                      ('!'..'~', U+00A1..U+00AC, U+00AE..U+00FF), else 256 + n for the n-th
///                      other byte in increasing order. Vocabulary keys and merge pieces are
///                      spelt in this alphabet; here they are mapped back to raw bytes once.
///   encode(text)       pieces = gpt2_pretokenize(text) (text/pretokenize.hpp); each piece
///                      starts as its bytes; repeatedly the adjacent pair with the lowest merge
///                      rank (line order in merges.txt) is merged at all its non-overlapping
///                      occurrences, left to right, until no adjacent pair has a rank; the
///                      symbols' ids are appended. Pieces are cached.
///   decode(ids)        concatenation of the tokens' raw bytes, so decode(encode(x)) == x for
///                      every byte string x (GPT-2 then decodes UTF-8 with errors="replace";
///                      here that is left to the caller).
/// Bytes that are not UTF-8 are pre-tokenised as "other" characters (Python's
/// errors="surrogateescape"), so every byte string encodes.

#include <array>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/text/detail/json_object.hpp"
#include "synthrl/text/pretokenize.hpp"
#include "synthrl/text/utf8.hpp"

namespace synthrl {

/// GPT-2's byte -> code point table (bytes_to_unicode in encoder.py).
inline const std::array<char32_t, 256>& gpt2_byte_to_unicode() {
  static const std::array<char32_t, 256> table = [] {
    std::array<char32_t, 256> t{};
    char32_t next = 256;
    for (unsigned b = 0; b < 256; ++b) {
      const bool printable = (b >= 0x21 && b <= 0x7E) || (b >= 0xA1 && b <= 0xAC) || (b >= 0xAE);
      t[b] = printable ? static_cast<char32_t>(b) : next++;
    }
    return t;
  }();
  return table;
}

/// Inverse of gpt2_byte_to_unicode: the byte spelt by `cp`, or -1.
inline int gpt2_unicode_to_byte(char32_t cp) {
  static const std::array<std::int16_t, 256 + 68> table = [] {
    std::array<std::int16_t, 256 + 68> t{};
    t.fill(-1);
    for (unsigned b = 0; b < 256; ++b) t[gpt2_byte_to_unicode()[b]] = static_cast<std::int16_t>(b);
    return t;
  }();
  return cp < table.size() ? table[cp] : -1;
}

/// GPT-2 byte-level BPE tokeniser; see the file header. `encode` fills a cache, so one object
/// must not be used by two threads at once.
class Gpt2Bpe {
 public:
  /// Reads a Hugging Face GPT-2 `vocab.json` and `merges.txt`. Throws IoError if a file cannot
  /// be read and DataError (naming file, line and column) if it is malformed, if a byte has no
  /// token, or if a merge's result is not in the vocabulary.
  static Gpt2Bpe from_files(const std::string& vocab_json, const std::string& merges_txt) {
    return from_strings(read_file(vocab_json), read_file(merges_txt), vocab_json, merges_txt);
  }

  /// As from_files, from the files' contents (`vocab_name`, `merges_name` appear in errors).
  static Gpt2Bpe from_strings(std::string_view vocab_text, std::string_view merges_text,
                              const std::string& vocab_name = "vocab.json",
                              const std::string& merges_name = "merges.txt") {
    Gpt2Bpe b;
    b.load_vocab(vocab_text, vocab_name);
    b.load_merges(merges_text, merges_name);
    return b;
  }

  /// Bytes pre-tokenised at a time by `encode`: a long text is split into blocks, and only the
  /// pieces ending at least 8 bytes before a block's end are kept (the pattern looks at most
  /// one code point past a piece), so the ids equal those of the whole text at once.
  static constexpr std::size_t kBlockBytes = std::size_t{1} << 20;

  /// Token ids of `text` (any bytes).
  std::vector<std::int32_t> encode(std::string_view text) {
    std::vector<std::int32_t> out;
    std::size_t start = 0, block = kBlockBytes;
    while (start < text.size()) {
      const bool last = text.size() - start <= block;
      const std::string_view chunk = text.substr(start, last ? std::string_view::npos : block);
      const std::vector<std::string_view> pieces = gpt2_pretokenize(chunk);
      std::size_t used = 0;
      for (const std::string_view piece : pieces) {
        const std::size_t end =
            static_cast<std::size_t>(piece.data() - chunk.data()) + piece.size();
        if (!last && end + 8 > chunk.size()) break;
        append_piece(piece, out);
        used = end;
      }
      if (used == 0 && !last) {
        block *= 2;  // one piece longer than the block
        continue;
      }
      start += used;
      block = kBlockBytes;
    }
    return out;
  }

  /// Raw bytes of `ids`. Throws OutOfRange for an id that is not in the vocabulary and
  /// DataError for a token whose spelling is outside GPT-2's byte alphabet.
  std::string decode(std::span<const std::int32_t> ids) const {
    std::string out;
    for (const std::int32_t id : ids) {
      if (id < 0 || static_cast<std::size_t>(id) >= state_.size() ||
          state_[static_cast<std::size_t>(id)] == kMissing)
        fail<OutOfRange>("Gpt2Bpe::decode", "token id", id,
                         "an id of the vocabulary (< " + std::to_string(vocab_size()) + ")");
      if (state_[static_cast<std::size_t>(id)] == kUnmappable)
        fail<DataError>("Gpt2Bpe::decode", "token " + std::to_string(id) + " ('" +
                                               bytes_[static_cast<std::size_t>(id)] +
                                               "') is not spelt in GPT-2's byte alphabet");
      out += bytes_[static_cast<std::size_t>(id)];
    }
    return out;
  }

  /// Largest id + 1 (the LM vocabulary size V).
  [[nodiscard]] Index vocab_size() const { return static_cast<Index>(state_.size()); }
  /// Number of tokens in vocab.json.
  [[nodiscard]] std::size_t tokens() const { return tokens_; }
  /// Number of merge lines in merges.txt.
  [[nodiscard]] std::size_t merges() const { return merges_; }
  /// Id of the token spelt by the raw bytes `bytes`, or -1.
  [[nodiscard]] std::int32_t token_id(std::string_view bytes) const {
    const auto it = by_bytes_.find(std::string(bytes));
    return it == by_bytes_.end() ? -1 : it->second;
  }

 private:
  static constexpr unsigned char kMissing = 0, kMapped = 1, kUnmappable = 2;
  static constexpr std::size_t kCacheLimit = std::size_t{1} << 16;
  struct Merge {
    std::int32_t rank, id;
  };

  std::vector<std::string> bytes_;                          // (V) raw bytes of each id
  std::vector<unsigned char> state_;                        // (V) kMissing / kMapped / kUnmappable
  std::unordered_map<std::string, std::int32_t> by_bytes_;  // raw bytes -> id
  std::array<std::int32_t, 256> byte_id_{};                 // id of each single byte
  std::unordered_map<std::uint64_t, Merge> ranks_;          // (left id, right id) -> rank, result
  std::unordered_map<std::string, std::vector<std::int32_t>> cache_;
  std::size_t tokens_ = 0, merges_ = 0;

  static std::uint64_t pair_key(std::int32_t a, std::int32_t b) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
           static_cast<std::uint32_t>(b);
  }

  static std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail<IoError>("Gpt2Bpe::from_files", "cannot open '" + path + "'");
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) fail<IoError>("Gpt2Bpe::from_files", "cannot read '" + path + "'");
    return s;
  }

  // Raw bytes spelt by `s` in GPT-2's alphabet; false if a character is outside it.
  static bool unspell(std::string_view s, std::string& out) {
    out.clear();
    for (std::size_t i = 0; i < s.size();) {
      const Utf8Char c = utf8_decode_at(s, i);
      i += c.size;
      const int b = gpt2_unicode_to_byte(c.cp);
      if (b < 0) return false;
      out.push_back(static_cast<char>(static_cast<unsigned char>(b)));
    }
    return true;
  }

  void load_vocab(std::string_view text, const std::string& name) {
    constexpr const char* kWhere = "Gpt2Bpe::from_files";
    const auto entries = detail::read_json_int_object(text, kWhere, name);
    if (entries.empty()) fail<DataError>(kWhere, "'" + name + "' has no tokens");
    std::int64_t max_id = 0;
    for (const auto& e : entries) max_id = std::max(max_id, e.second);
    bytes_.assign(static_cast<std::size_t>(max_id) + 1, std::string());
    state_.assign(static_cast<std::size_t>(max_id) + 1, kMissing);
    std::vector<const std::string*> key_of(static_cast<std::size_t>(max_id) + 1, nullptr);
    std::string raw;
    for (const auto& [key, id64] : entries) {
      const auto id = static_cast<std::size_t>(id64);
      if (key_of[id])
        fail<DataError>(kWhere,
                        "'" + name + "': id " + std::to_string(id) + " of token \"" + key + "\"",
                        "also the id of \"" + *key_of[id] + "\"", "one token per id");
      key_of[id] = &key;
      if (unspell(key, raw)) {
        state_[id] = kMapped;
        bytes_[id] = raw;
        by_bytes_.emplace(raw, static_cast<std::int32_t>(id));
      } else {
        state_[id] = kUnmappable;
        bytes_[id] = key;
      }
    }
    tokens_ = entries.size();
    for (unsigned b = 0; b < 256; ++b) {
      const auto it =
          by_bytes_.find(std::string(1, static_cast<char>(static_cast<unsigned char>(b))));
      if (it == by_bytes_.end()) {
        std::string spelt;
        utf8_append(spelt, gpt2_byte_to_unicode()[b]);
        fail<DataError>(kWhere, "'" + name + "' has no token for byte " + std::to_string(b),
                        "nothing", "the token \"" + spelt + "\"");
      }
      byte_id_[b] = it->second;
    }
  }

  void load_merges(std::string_view text, const std::string& name) {
    constexpr const char* kWhere = "Gpt2Bpe::from_files";
    std::size_t pos = 0, line_no = 0;
    std::vector<std::string_view> lines;
    while (pos <= text.size()) {
      const std::size_t nl = std::min(text.find('\n', pos), text.size());
      lines.push_back(text.substr(pos, nl - pos));
      pos = nl + 1;
    }
    while (!lines.empty() && (lines.back().empty() || lines.back() == "\r")) lines.pop_back();
    std::string a, b;
    std::int32_t rank = 0;
    for (std::string_view line : lines) {
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (line_no == 1 && line.starts_with("#version")) continue;
      const std::string where = "'" + name + "' line " + std::to_string(line_no);
      const std::size_t sp = line.find(' ');
      if (line.empty() || sp == std::string_view::npos || sp == 0 || sp + 1 == line.size() ||
          line.find(' ', sp + 1) != std::string_view::npos)
        fail<DataError>(kWhere, where, "\"" + std::string(line) + "\"",
                        "two tokens separated by one space");
      if (!unspell(line.substr(0, sp), a) || !unspell(line.substr(sp + 1), b))
        fail<DataError>(kWhere, where + ": a piece is not spelt in GPT-2's byte alphabet",
                        "\"" + std::string(line) + "\"", "characters of bytes_to_unicode");
      const auto merged = by_bytes_.find(a + b);
      if (merged == by_bytes_.end())
        fail<DataError>(kWhere, where + ": the merged token is not in the vocabulary",
                        "\"" + std::string(line) + "\"", "a token for the concatenation");
      const auto ia = by_bytes_.find(a), ib = by_bytes_.find(b);
      if (ia != by_bytes_.end() && ib != by_bytes_.end())  // else the pair can never occur
        ranks_.insert_or_assign(pair_key(ia->second, ib->second), Merge{rank, merged->second});
      ++rank;
    }
    merges_ = static_cast<std::size_t>(rank);
  }

  void append_piece(std::string_view piece, std::vector<std::int32_t>& out) {
    auto it = cache_.find(std::string(piece));
    if (it == cache_.end()) {
      if (cache_.size() >= kCacheLimit) cache_.clear();
      it = cache_.emplace(std::string(piece), encode_piece(piece)).first;
    }
    out.insert(out.end(), it->second.begin(), it->second.end());
  }

  std::vector<std::int32_t> encode_piece(std::string_view piece) const {
    std::vector<std::int32_t> word, next;  // (symbols)
    word.reserve(piece.size());
    for (const char c : piece) word.push_back(byte_id_[static_cast<unsigned char>(c)]);
    while (word.size() > 1) {
      const Merge* best = nullptr;
      std::int32_t left = 0, right = 0;
      for (std::size_t k = 0; k + 1 < word.size(); ++k) {
        const auto it = ranks_.find(pair_key(word[k], word[k + 1]));
        if (it != ranks_.end() && (!best || it->second.rank < best->rank)) {
          best = &it->second;
          left = word[k];
          right = word[k + 1];
        }
      }
      if (!best) break;
      next.clear();
      for (std::size_t k = 0; k < word.size();) {
        if (k + 1 < word.size() && word[k] == left && word[k + 1] == right) {
          next.push_back(best->id);
          k += 2;
        } else {
          next.push_back(word[k++]);
        }
      }
      word.swap(next);
    }
    return word;
  }
};

}  // namespace synthrl
