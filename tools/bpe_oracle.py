#!/usr/bin/python3
"""Oracle for synthrl's GPT-2 byte-level BPE (include/synthrl/text/bpe.hpp).

An independent re-implementation of openai/gpt-2's encoder.py (bytes_to_unicode, the
pre-tokenisation pattern through the `regex` module, the rank-ordered merge loop), plus a
small BPE trainer that builds a realistic vocab.json / merges.txt from the committed sample
text. Writes into --out:
  sample.txt       copy of the input sample (so the whole directory can be diffed)
  vocab.json       256 byte tokens in GPT-2's order, the merged tokens, then <|endoftext|>
                   (ASCII with \\uXXXX escapes, like GPT-2's file)
  merges.txt       "#version: 0.2" and one merge per line, in rank order
  sample_ids.txt   ids of the whole sample, one per line
  cases.txt        one edge case per line: hex(input bytes) TAB hex(piece),... TAB ids
Bytes that are not UTF-8 are decoded with errors="surrogateescape" (so they are "other"
characters for the pattern) and re-encoded the same way before byte-level BPE.

Usage: /usr/bin/python3 tools/bpe_oracle.py [--sample FILE] [--out DIR] [--merges N]
"""
import argparse
import collections
import json
import os
import shutil

import regex

PAT = regex.compile(r"""'s|'t|'re|'ve|'m|'ll|'d| ?\p{L}+| ?\p{N}+| ?[^\s\p{L}\p{N}]+|\s+(?!\S)|\s+""")


def bytes_to_unicode():
    bs = list(range(ord("!"), ord("~") + 1)) + list(range(ord("¡"), ord("¬") + 1)) + \
        list(range(ord("®"), ord("ÿ") + 1))
    cs = bs[:]
    n = 0
    for b in range(256):
        if b not in bs:
            bs.append(b)
            cs.append(256 + n)
            n += 1
    return bs, dict(zip(bs, map(chr, cs)))


BYTE_ORDER, BYTE_ENCODER = bytes_to_unicode()


def pieces(data: bytes):
    text = data.decode("utf-8", "surrogateescape")
    return [p.encode("utf-8", "surrogateescape") for p in PAT.findall(text)]


def spell(piece: bytes) -> str:
    return "".join(BYTE_ENCODER[b] for b in piece)


def get_pairs(word):
    return {(word[i], word[i + 1]) for i in range(len(word) - 1)}


class Encoder:
    """encoder.py's Encoder, on bytes."""

    def __init__(self, encoder, merges):
        self.encoder = encoder
        self.bpe_ranks = dict(zip(merges, range(len(merges))))
        self.cache = {}

    def bpe(self, token):
        if token in self.cache:
            return self.cache[token]
        word = tuple(token)
        pairs = get_pairs(word)
        if not pairs:
            return token
        while True:
            bigram = min(pairs, key=lambda pair: self.bpe_ranks.get(pair, float("inf")))
            if bigram not in self.bpe_ranks:
                break
            first, second = bigram
            new_word = []
            i = 0
            while i < len(word):
                try:
                    j = word.index(first, i)
                except ValueError:
                    new_word.extend(word[i:])
                    break
                new_word.extend(word[i:j])
                i = j
                if word[i] == first and i < len(word) - 1 and word[i + 1] == second:
                    new_word.append(first + second)
                    i += 2
                else:
                    new_word.append(word[i])
                    i += 1
            word = tuple(new_word)
            if len(word) == 1:
                break
            pairs = get_pairs(word)
        word = " ".join(word)
        self.cache[token] = word
        return word

    def encode(self, data: bytes):
        ids = []
        for p in pieces(data):
            ids.extend(self.encoder[t] for t in self.bpe(spell(p)).split(" "))
        return ids


def train(data: bytes, n_merges: int):
    """Plain BPE training over the pre-tokens: most frequent adjacent pair, ties by the pair."""
    words = collections.Counter(tuple(spell(p)) for p in pieces(data))
    merges = []
    for _ in range(n_merges):
        counts = collections.Counter()
        for w, c in words.items():
            for i in range(len(w) - 1):
                counts[(w[i], w[i + 1])] += c
        if not counts:
            break
        best = max(counts.items(), key=lambda kv: (kv[1], tuple(-ord(ch) for ch in kv[0][0] + "\0" + kv[0][1])))
        if best[1] < 2:
            break
        a, b = best[0]
        merges.append((a, b))
        new = collections.Counter()
        for w, c in words.items():
            out, i = [], 0
            while i < len(w):
                if i + 1 < len(w) and w[i] == a and w[i + 1] == b:
                    out.append(a + b)
                    i += 2
                else:
                    out.append(w[i])
                    i += 1
            new[tuple(out)] += c
        words = new
    return merges


CASES = [
    b"", b"a", b" ", b"  ", b"   ", b"   a", b" a", b"a ", b"hello world", b"Hello  world\n\n",
    b"don't you're we've I'm they'll she'd it's", b"'S 'RE 'Ll", b"''s", b"x'sy", b"'", b"'r", b"'l",
    b"a\tb\r\nc", b"trailing spaces   ", b"\n\n\nx", b" \n x", b"\t\t \tz", b"12345 67.89 3,000",
    b" 42 ", b"!!! ?? ...", b" !x", b"a  !", "café naïve".encode(), "Ελληνικά κόσμε".encode(),
    "中文，强化学习。".encode(), "👍🏽 🎉🎉 👨‍👩‍👧".encode(), "a\u00a0b \u00a0c".encode(), "x\u3000 y".encode(),
    "a\u0085b".encode(), b"\x1c\x1d x\x1f", b"\xff\xfe invalid", b"\xe2\x82 truncated", b"\xed\xa0\x80 surrogate",
    b"\xc0\xaf overlong", b"\xf4\x90\x80\x80 too big", b"x\xf0\x9f\x98", b" \xff", b"a\x80\x80b",
    "Ⅻ ½ ² ١٢٣ ४५".encode(), "<|endoftext|>".encode(), b"ab12cd", b" 'll", "e\u0301 n\u0303".encode(),
    b"\x00\x01\x7f", "The the learning, training; tokens".encode(), "It’S It's".encode(),
]


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    data_dir = os.path.join(here, "..", "tests", "data", "text")
    ap = argparse.ArgumentParser()
    ap.add_argument("--sample", default=os.path.join(data_dir, "sample.txt"))
    ap.add_argument("--out", default=data_dir)
    ap.add_argument("--merges", type=int, default=300)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    with open(args.sample, "rb") as f:
        sample = f.read()
    merges = train(sample, args.merges)
    vocab = {}
    for b in BYTE_ORDER:
        vocab[BYTE_ENCODER[b]] = len(vocab)
    for a, b in merges:
        vocab.setdefault(a + b, len(vocab))
    vocab["<|endoftext|>"] = len(vocab)
    enc = Encoder(vocab, merges)

    def write(name, text):
        with open(os.path.join(args.out, name), "w", encoding="utf-8", newline="\n") as f:
            f.write(text)

    if os.path.abspath(args.sample) != os.path.abspath(os.path.join(args.out, "sample.txt")):
        shutil.copyfile(args.sample, os.path.join(args.out, "sample.txt"))
    write("vocab.json", json.dumps(vocab, ensure_ascii=True) + "\n")
    write("merges.txt", "#version: 0.2\n" + "".join(f"{a} {b}\n" for a, b in merges))
    write("sample_ids.txt", "".join(f"{i}\n" for i in enc.encode(sample)))
    rows = []
    for c in CASES:
        ps = ",".join(p.hex() for p in pieces(c))
        rows.append(f"{c.hex()}\t{ps}\t{' '.join(map(str, enc.encode(c)))}\n")
    write("cases.txt", "".join(rows))


if __name__ == "__main__":
    main()
