#!/usr/bin/python3
"""Golden values for the numpy-compatible generators (tests/random).

Uses numpy's own RandomState, default_rng and SeedSequence and writes
tests/data/random/golden.txt, one record per line:

    <key> <count> <v0> <v1> ...

Integers are decimal, doubles are Python repr (shortest round-trip form).
Run with a Python whose numpy is 1.24 (the version the reference code used).
With --check, nothing is written: exits 1 if the committed file differs from numpy's output.
"""
import glob
import math
import os
import sys

import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "random")
SEEDS = [0, 42, 666, 1000, 2**32 - 1]
lines = []


def put(key, values):
    vals = [repr(float(v)) if isinstance(v, (float, np.floating)) else str(int(v)) for v in values]
    lines.append(f"{key} {len(vals)} " + " ".join(vals))


def probs():
    """Probability vectors shared by the choice and multinomial records."""
    g = np.random.RandomState(12345)
    u = g.rand(100)
    soft = np.exp(u) / np.exp(u).sum()
    zeros = g.rand(12)
    zeros[[0, 3, 4, 11]] = 0.0
    zeros /= zeros.sum()
    skewed = np.array([0.7, 0.2, 0.05, 0.05])
    near = soft * (1.0 + 3e-9)                      # sum(p) != 1 within choice's tolerance
    short = np.full(10, 0.0999999)                  # sums to 0.999999: multinomial's last cell
    return {"uniform100": np.full(100, 0.01), "soft100": soft, "zeros12": zeros,
            "skewed4": skewed, "near100": near, "short10": short,
            "single1": np.array([1.0]), "head1": np.array([1.0, 0.0, 0.0])}


def legacy():
    for s in SEEDS:
        put(f"mt_raw_{s}", np.random.RandomState(s)._bit_generator.random_raw(640))
        rs = np.random.RandomState(s)
        put(f"rs_rand_{s}", rs.rand(40))
        for high in [1, 2, 3, 7, 100, 1000, 2**31, 2**32 - 1, 2**32, 2**32 + 1, 2**40, 2**62]:
            rs = np.random.RandomState(s)
            put(f"rs_randint_{s}_{high}", rs.randint(high, size=25))
        rs = np.random.RandomState(s)
        put(f"rs_randint_scalar_{s}", [rs.randint(100) for _ in range(10)] + [rs.randint(2**40)])
        rs = np.random.RandomState(s)
        put(f"rs_perm_{s}", np.concatenate([rs.permutation(10), rs.permutation(300)]))
        rs = np.random.RandomState(s)
        x = np.arange(2**33, 2**33 + 57, dtype=np.int64)
        rs.shuffle(x)
        put(f"rs_shuffle_{s}", x)
        rs = np.random.RandomState(s)
        put(f"rs_normal_{s}", [rs.standard_normal() for _ in range(41)])
        rs = np.random.RandomState(s)
        put(f"rs_choice_nop_{s}", [rs.choice(1000) for _ in range(20)])
        for name, p in probs().items():
            if name in ("near100", "short10"):
                continue
            rs = np.random.RandomState(s)
            put(f"rs_choice_{name}_{s}", [rs.choice(len(p), p=p) for _ in range(30)])
        # float32 p from a float32 softmax, as the MDP generator passes it (tolerance sqrt(eps32)).
        p32 = (np.exp(np.random.RandomState(7).rand(100)) /
               np.exp(np.random.RandomState(7).rand(100)).sum()).astype(np.float32)
        p32[0] += np.float32(1e-5)
        rs = np.random.RandomState(s)
        put(f"rs_choice_f32_{s}", [rs.choice(100, p=p32) for _ in range(30)])
    put("rs_choice_f32_p", p32)
    # The MDP start state: seed(1000) then randint(100).
    np.random.seed(1000)
    put("mdp_start_1000_100", [np.random.randint(100)])
    # Lazy reseeding pattern: seed, a few draws, reseed.
    vals = []
    for s in range(200):
        np.random.seed(888 * s + 777 * (s % 7))
        vals.extend(np.random.rand(3))
        np.random.seed(42 + 1000 * s + 333)
        vals.append(np.random.choice(5, p=[0.1, 0.2, 0.3, 0.2, 0.2]))
    put("rs_reseed_pattern", vals)


def seed_sequences():
    ints = [0, 1, 667, 2**32 - 1, 2**32, 2**32 + 1, 2**63 + 5, 2**64 - 1]
    for e in ints:
        ss = np.random.SeedSequence(e)
        put(f"ss_int_{e}", list(ss.generate_state(9)) + list(ss.generate_state(4, np.uint64)))
    arrays = {"667": [667], "5_3_1": [5, 3, 1], "1_3_5": [1, 3, 5], "big": [2**33, 7, 2**64 - 1],
              "empty": [], "zeros6": [0] * 6, "ten": list(range(100, 110))}
    for name, e in arrays.items():
        ss = np.random.SeedSequence(e)
        put(f"ss_arr_{name}", list(ss.generate_state(9)) + list(ss.generate_state(4, np.uint64)))
        put(f"ss_pool_{name}", ss.pool)


def generators():
    seeds = SEEDS + [2**64 - 1]
    for s in seeds:
        put(f"pcg_raw_{s}", np.random.default_rng(s).bit_generator.random_raw(16))
        put(f"gen_random_{s}", np.random.default_rng(s).random(30))
    put("pcg_raw_arr_5_3_1", np.random.default_rng([5, 3, 1]).bit_generator.random_raw(16))
    put("pcg_raw_arr_667", np.random.default_rng([667]).bit_generator.random_raw(16))
    ranges = [(0, 1), (0, 2), (0, 100), (-7, 993), (0, 2**32 - 1), (0, 2**32), (0, 2**32 + 1),
              (-5, 2**40), (0, 2**62 + 3), (-2**63, 2**63 - 1)]
    for s in [0, 42, 666]:
        for lo, hi in ranges:
            g = np.random.default_rng(s)
            put(f"gen_integers_{s}_{lo}_{hi}", g.integers(lo, hi, size=25))
        # 32-bit draws are buffered in PCG64: interleave them with doubles.
        g = np.random.default_rng(s)
        mix = []
        for _ in range(10):
            mix.append(g.integers(0, 100))
            mix.append(g.random())
            mix.append(g.integers(0, 2**40))
        put(f"gen_integers_mix_{s}", mix)
        for name, p in probs().items():
            if name != "short10":
                g = np.random.default_rng(s)
                put(f"gen_choice_{name}_{s}", g.choice(len(p), size=40, p=p))
            g = np.random.default_rng(s)
            put(f"gen_mn1_{name}_{s}", np.argmax(g.multinomial(1, p, size=40), axis=-1))
        g = np.random.default_rng(s)
        put(f"gen_choice_nop_{s}", g.choice(1000, size=20))
        P = np.random.RandomState(99).rand(50, 7)
        P[::5, 2] = 0.0
        P /= P.sum(axis=1, keepdims=True)
        g = np.random.default_rng(s)
        put(f"gen_mn2d_{s}", np.argmax(g.multinomial(1, P), axis=-1))
        g = np.random.default_rng(s)
        put(f"gen_normal_{s}", g.standard_normal(400))
        g = np.random.default_rng(s)
        put(f"gen_normal_ls_{s}", [g.normal(3.0, 0.5) for _ in range(20)])
    put("gen_mn2d_P", P.ravel())
    # A long stream (tail and wedge paths included) as a hash of its float64 bytes.
    z = np.random.default_rng(7).standard_normal(200000)
    put("gen_normal_long_7", [fnv1a64(z.astype("<f8").tobytes()), np.sum(np.abs(z) > 3.6541528853610088)])
    for name, p in probs().items():
        put(f"p_{name}", p)


def fnv1a64(data):
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def ziggurat_tables():
    """Fingerprints of numpy's compiled ziggurat tables ki/wi/fi (256 entries each).

    The tables are not exposed to Python, so they are located in the compiled _generator
    module: the windows of 256 8-byte words that agree, to 1e-9, with an approximate
    Marsaglia-Tsang construction. Only FNV-1a hashes of their little-endian bytes are stored.
    """
    r, v = 3.6541528853610087963519472518, 0.0049286732339746519
    f = lambda t: math.exp(-0.5 * t * t)
    x = [0.0] * 256
    x[255] = r
    for i in range(254, 0, -1):
        x[i] = math.sqrt(-2.0 * math.log(f(x[i + 1]) + v / x[i + 1]))
    wi = np.array([v / f(r)] + x[1:]) / 2.0**52
    fi = np.array([f(t) for t in x])
    ki = np.array([r * f(r) / v * 2.0**52] + [x[i - 1] / x[i] * 2.0**52 for i in range(1, 256)])
    so = glob.glob(os.path.join(os.path.dirname(np.random.__file__), "_generator*.so"))[0]
    raw = open(so, "rb").read()
    found = {}
    for off in range(8):
        n = (len(raw) - off) // 8
        as_f = np.frombuffer(raw, dtype="<f8", count=n, offset=off)
        as_u = np.frombuffer(raw, dtype="<u8", count=n, offset=off).astype(np.float64)
        for name, approx, words in (("wi", wi, as_f), ("fi", fi, as_f), ("ki", ki, as_u)):
            with np.errstate(all="ignore"):
                hits = np.nonzero(np.abs(words - approx[2]) <= 1e-9 * abs(approx[2]))[0]
            for h in hits:
                k = h - 2
                if k < 0 or k + 256 > n:
                    continue
                w = words[k:k + 256]
                with np.errstate(all="ignore"):
                    if np.all(np.abs(w - approx) <= 1e-9 * np.abs(approx)):
                        found[name] = raw[off + 8 * k: off + 8 * k + 2048]
    for name in ("ki", "wi", "fi"):
        if name not in found:
            sys.exit(f"ziggurat table {name} not found in {so}")
        put(f"zig_fnv_{name}", [fnv1a64(found[name])])
    put("zig_ki_head", np.frombuffer(found["ki"], dtype="<u8")[:4])


def main():
    if not np.__version__.startswith("1.24"):
        print(f"warning: numpy {np.__version__}, the golden values assume 1.24", file=sys.stderr)
    legacy()
    seed_sequences()
    generators()
    ziggurat_tables()
    path = os.path.join(OUT, "golden.txt")
    text = "\n".join(lines) + "\n"
    if "--check" in sys.argv[1:]:
        with open(path) as f:
            same = f.read() == text
        print("golden.txt " + ("matches numpy" if same else "differs from numpy"))
        sys.exit(0 if same else 1)
    os.makedirs(OUT, exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)
    print(f"wrote {len(lines)} records to {os.path.normpath(path)}")


if __name__ == "__main__":
    main()
