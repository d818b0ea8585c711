#!/usr/bin/python3
"""Golden values for synthrl's synthetic pre-training data (tests/data/synthetic/*.txt).

An independent re-implementation of the generators described in the reference notes
(docs/reference.md sections 1 and 4), written with numpy's own `default_rng` / `SeedSequence` /
legacy `RandomState` and torch's float32 softmax, so that the C++ code is checked against numpy and
torch themselves. Run with Debian's python3 (numpy 1.24, torch 1.13):

    /usr/bin/python3 tools/gen_synthetic_golden.py [OUTDIR]

Output format (plain text, one block per case):
    begin <kind>
    <key> <value...>          parameters, `sum`, `fnv` (FNV-1a 64 of the int32 ids, little endian)
    row <i> <ids...>          the first few rows in full
    end
"""
import hashlib
import math
import os
import sys
import time

import numpy as np
import torch

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "synthetic")

FNV_OFFSET, FNV_PRIME, MASK = 0xCBF29CE484222325, 0x100000001B3, (1 << 64) - 1


def fnv1a(ids):
    """FNV-1a 64 over the ids as int32 little-endian bytes, row-major order."""
    h = FNV_OFFSET
    for b in np.ascontiguousarray(ids, dtype="<i4").tobytes():
        h = ((h ^ b) * FNV_PRIME) & MASK
    return h


def block(kind, params, ids=None, nrows=0, extra=()):
    lines = ["begin " + kind]
    for k, v in params.items():
        lines.append(f"{k} {v}")
    if ids is not None:
        ids = np.asarray(ids)
        lines.append(f"sum {int(ids.astype(np.int64).sum())}")
        lines.append(f"fnv {fnv1a(ids)}")
        for i in range(min(nrows, ids.shape[0])):
            lines.append(f"row {i} " + " ".join(str(int(x)) for x in ids[i]))
    lines.extend(extra)
    lines.append("end")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# DT data: n-step Markov chain (docs/reference.md section 1.1)
# ---------------------------------------------------------------------------------------------
def softmax_rows(x):
    """sklearn.utils.extmath.softmax: subtract the row max, exp, divide by the row sum (float64)."""
    x = np.array(x, dtype=np.float64, copy=True)
    x -= np.max(x, axis=1).reshape((-1, 1))
    np.exp(x, x)
    x /= np.sum(x, axis=1).reshape((-1, 1))
    return x


def mc_iteration(V, n, tau, L, B, W, itr, S0=666):
    """One iteration of B sequences, worker chunks in worker order."""
    Bw = B // W
    cache = {}

    def logits(ctx):
        if ctx not in cache:
            cache[ctx] = np.random.default_rng([c + 1 + S0 for c in ctx]).random(V)
        return cache[ctx]

    p0 = softmax_rows(np.random.default_rng(S0).random(V)[None, :] / tau)[0]
    out = np.empty((B, L), dtype=np.int64)
    for w in range(W):
        seqs = np.empty((Bw, L), dtype=np.int64)
        for i in range(L):
            g = np.random.default_rng(S0 + itr * L * W + W * i + w)
            if i == 0:
                seqs[:, 0] = g.choice(V, size=Bw, p=p0)
            else:
                k = min(i, n)
                U = np.stack([logits(tuple(int(c) for c in seqs[b, i - k:i])) for b in range(Bw)])
                P = softmax_rows(U / tau)
                seqs[:, i] = g.multinomial(1, P).argmax(axis=1)
        out[w * Bw:(w + 1) * Bw] = seqs
        if n > 1:
            cache.clear()
    return out


def mc_cases():
    text = []
    # The reference test file: seed 666, V=100, n=1, tau=1, L=1024, batch 256, 8 workers, iteration 0.
    t = time.time()
    ref = mc_iteration(100, 1, 1.0, 1024, 256, 8, 0)
    csv = "".join(",".join(str(int(x)) for x in r) + "\n" for r in ref)
    text.append(block("mc", dict(states=100, order=1, temperature=1.0, streams=8, batch=256,
                                 length=1024, first_iteration=0, iterations=1, seed=666), ref, 3,
                      extra=["csv_md5 " + hashlib.md5(csv.encode()).hexdigest()]))
    print(f"mc reference config: {time.time() - t:.1f}s", file=sys.stderr)
    # The grid: n in {1,2,5}, V in {10,100,1000}, tau in {0.1,1,10}, W in {1,8}; two iterations
    # (0 and 1) of 16 sequences of 128 tokens each.
    for n in (1, 2, 5):
        for V in (10, 100, 1000):
            for tau in (0.1, 1.0, 10.0):
                for W in (1, 8):
                    t = time.time()
                    ids = np.concatenate([mc_iteration(V, n, tau, 128, 16, W, it) for it in (0, 1)])
                    text.append(block("mc", dict(states=V, order=n, temperature=tau, streams=W,
                                                 batch=16, length=128, first_iteration=0,
                                                 iterations=2, seed=666), ids, 2))
    # A later iteration on its own (seeking), and small temperatures.
    ids = mc_iteration(100, 1, 1.0, 64, 16, 8, 7)
    text.append(block("mc", dict(states=100, order=1, temperature=1.0, streams=8, batch=16,
                                 length=64, first_iteration=7, iterations=1, seed=666), ids, 2))
    for tau in (0.01, 0.001):
        ids = mc_iteration(100, 1, tau, 64, 16, 8, 0)
        text.append(block("mc", dict(states=100, order=1, temperature=tau, streams=8, batch=16,
                                     length=64, first_iteration=0, iterations=1, seed=666), ids, 2))
    # Row probabilities (float64) of the n=1 chain, to check the softmax itself.
    rows = softmax_rows(np.stack([np.random.default_rng(x + 667).random(100) for x in range(3)]))
    p0 = softmax_rows(np.random.default_rng(666).random(100)[None, :])[0]
    extra = [f"prob {x} " + " ".join(repr(float(v)) for v in rows[x]) for x in range(3)]
    extra.append("prob0 " + " ".join(repr(float(v)) for v in p0))
    text.append(block("mc_rows", dict(states=100, temperature=1.0, seed=666), extra=extra))
    return text


# ---------------------------------------------------------------------------------------------
# DT data: IID tokens (docs/reference.md section 1.2)
# ---------------------------------------------------------------------------------------------
def iid_iteration(V, L, B, W, itr, S0=666, p=None):
    Bw = B // W
    out = np.empty((B, L), dtype=np.int64)
    pv = [1.0 / V] * V if p is None else p
    for w in range(W):
        g = np.random.default_rng(S0 + itr * W + w)
        out[w * Bw:(w + 1) * Bw] = g.multinomial(1, pv, size=(Bw, L)).argmax(axis=-1)
    return out


def iid_cases():
    text = []
    for V in (10, 100, 3500):
        for W in (1, 8):
            ids = np.concatenate([iid_iteration(V, 128, 16, W, it) for it in (0, 1)])
            text.append(block("iid", dict(states=V, streams=W, batch=16, length=128,
                                          first_iteration=0, iterations=2, seed=666,
                                          distribution="uniform"), ids, 2))
    # The reference size of one iteration (V=100, W=32, batch 1024) is large; check 2 of its 32
    # workers' worth via batch 64 / W=32 instead (same seeds for workers 0..31).
    ids = iid_iteration(100, 1024, 64, 32, 0)
    text.append(block("iid", dict(states=100, streams=32, batch=64, length=1024,
                                  first_iteration=0, iterations=1, seed=666,
                                  distribution="uniform"), ids, 2))
    # IID draws from the seeded random softmax distribution softmax(default_rng(S0).random(V)/tau).
    for tau in (0.1, 1.0):
        p = softmax_rows(np.random.default_rng(666).random(100)[None, :] / tau)[0]
        ids = np.concatenate([iid_iteration(100, 128, 16, 8, it, p=p) for it in (0, 1)])
        text.append(block("iid", dict(states=100, streams=8, batch=16, length=128,
                                      first_iteration=0, iterations=2, seed=666,
                                      distribution="softmax", temperature=tau), ids, 2))
    # Token mapping: the first V entries of RandomState(seed).permutation(V2).
    for V, V2 in ((100, 100), (100, 3500), (10, 17)):
        m = np.random.RandomState(666).permutation(V2)[:V]
        text.append(block("mapping", dict(states=V, target_states=V2, seed=666),
                          extra=["map " + " ".join(str(int(x)) for x in m)]))
    return text


# ---------------------------------------------------------------------------------------------
# CQL data: synthetic MDP (docs/reference.md section 4)
# ---------------------------------------------------------------------------------------------
def softmax32(u, tau):
    """torch: float64 values / tau, cast to float32, softmax in float32 (CPU kernel)."""
    return torch.softmax(torch.from_numpy(np.asarray(u, dtype=np.float64) / tau).float(),
                         dim=0).numpy()


def mdp_literal(nS, nA, J, T, pt, tt, start):
    """Word for word: reseed the legacy global RNG before every draw."""
    S = np.empty((J, T), np.int64)
    A = np.empty((J, T), np.int64)
    S2 = np.empty((J, T), np.int64)
    for j in range(J):
        np.random.seed(J if start == "fixed" else j)
        s = np.random.randint(nS)
        for t in range(T):
            np.random.seed(s)
            pi = softmax32(np.random.rand(nA), pt) if math.isfinite(pt) else None
            np.random.seed(42 + 1000 * j + 333 * t)
            a = np.random.choice(nA, p=pi)
            np.random.seed(888 * s + 777 * a)
            P = softmax32(np.random.rand(nS), tt) if math.isfinite(tt) else None
            np.random.seed(666 + 1000 * j + 333 * t)
            s2 = np.random.choice(nS, p=P)
            S[j, t], A[j, t], S2[j, t] = s, a, s2
            s = s2
    return S, A, S2


def mdp_vectorised(nS, nA, J, T, pt, tt, start):
    """Same data, all trajectories in lock-step (finite temperatures only)."""
    assert math.isfinite(pt) and math.isfinite(tt)
    pol = np.empty((nS, nA))
    for s in range(nS):
        np.random.seed(s)
        pol[s] = np.cumsum(softmax32(np.random.rand(nA), pt).astype(np.float64))
    pol /= pol[:, -1:]
    tra = np.empty((nS, nA, nS))
    for s in range(nS):
        for a in range(nA):
            np.random.seed(888 * s + 777 * a)
            tra[s, a] = np.cumsum(softmax32(np.random.rand(nS), tt).astype(np.float64))
    tra /= tra[:, :, -1:]
    rs = np.random.RandomState()
    ua = np.empty((J, T))
    un = np.empty((J, T))
    for j in range(J):
        for t in range(T):
            rs.seed(42 + 1000 * j + 333 * t)
            ua[j, t] = rs.random_sample()
            rs.seed(666 + 1000 * j + 333 * t)
            un[j, t] = rs.random_sample()
    s = np.empty(J, np.int64)
    for j in range(J):
        rs.seed(J if start == "fixed" else j)
        s[j] = rs.randint(nS)
    S = np.empty((J, T), np.int64)
    A = np.empty((J, T), np.int64)
    S2 = np.empty((J, T), np.int64)
    for t in range(T):
        a = (pol[s] <= ua[:, t:t + 1]).sum(axis=1)        # searchsorted(side='right')
        s2 = (tra[s, a] <= un[:, t:t + 1]).sum(axis=1)
        S[:, t], A[:, t], S2[:, t] = s, a, s2
        s = s2
    return S, A, S2


def mdp_block(nS, nA, J, T, pt, tt, start, S, A, S2, nrows):
    trip = np.stack([S.reshape(-1), A.reshape(-1), S2.reshape(-1)], axis=1)  # (J*T, 3)
    fmt = lambda x: "inf" if math.isinf(x) else repr(float(x))
    return block("mdp", dict(states=nS, actions=nA, trajectories=J, length=T,
                             policy_temperature=fmt(pt), transition_temperature=fmt(tt),
                             start=start), trip, nrows)


def mdp_cases():
    text = []
    for nS in (10, 100):
        for tau in (0.1, 1.0):
            for start in ("fixed", "random"):
                S, A, S2 = mdp_literal(nS, nS, 8, 50, tau, tau, start)
                text.append(mdp_block(nS, nS, 8, 50, tau, tau, start, S, A, S2, 60))
    # Separate temperatures, uniform (tau = inf) choices, nA != nS.
    for (nS, nA, pt, tt) in ((100, 100, math.inf, 1.0), (100, 100, 1.0, math.inf),
                             (100, 100, math.inf, math.inf), (30, 7, 0.5, 2.0)):
        S, A, S2 = mdp_literal(nS, nA, 4, 50, pt, tt, "fixed")
        text.append(mdp_block(nS, nA, 4, 50, pt, tt, "fixed", S, A, S2, 20))
    # The lock-step version agrees with the literal one ...
    lit = mdp_literal(100, 100, 6, 120, 1.0, 1.0, "random")
    vec = mdp_vectorised(100, 100, 6, 120, 1.0, 1.0, "random")
    assert all(np.array_equal(x, y) for x, y in zip(lit, vec))
    # ... and gives the paper's whole data set: 1000 x 1000, nS = nA = 100, tau = 1, fixed start.
    t = time.time()
    S, A, S2 = mdp_vectorised(100, 100, 1000, 1000, 1.0, 1.0, "fixed")
    text.append(mdp_block(100, 100, 1000, 1000, 1.0, 1.0, "fixed", S, A, S2, 20))
    print(f"mdp 1000x1000: {time.time() - t:.1f}s", file=sys.stderr)
    S, A, S2 = mdp_vectorised(10, 10, 200, 1000, 0.1, 0.1, "random")
    text.append(mdp_block(10, 10, 200, 1000, 0.1, 0.1, "random", S, A, S2, 5))
    # float32 softmax rows exactly as torch computes them (bit patterns).
    extra = []
    for n, tau in ((100, 1.0), (100, 0.1), (10, 1.0), (10, 0.1), (7, 1.0), (1000, 1.0)):
        for seed in (0, 1, 51, 888 * 51 + 777 * 3):
            np.random.seed(seed)
            row = softmax32(np.random.rand(n), tau)
            extra.append(f"softmax {n} {tau!r} {seed} " +
                         " ".join(str(int(b)) for b in row.view(np.uint32)))
    text.append(block("torch_softmax", {}, extra=extra))
    # torch's float32 exp on a spread of inputs (bit patterns in, bit patterns out).
    xs = np.concatenate([np.linspace(-110, 0, 2000), -np.logspace(-8, 1, 500)]).astype(np.float32)
    ex = torch.exp(torch.from_numpy(xs)).numpy()
    text.append(block("torch_exp", {}, extra=["exp " + " ".join(
        f"{int(a)}:{int(b)}" for a, b in zip(xs.view(np.uint32), ex.view(np.uint32)))]))
    # IID transitions: RandomState(seed): states (N), one extra state, actions (N).
    for seed in (0, 5):
        rs = np.random.RandomState(seed)
        N = 1000
        st = rs.randint(100, size=N)
        last = rs.randint(100)
        ac = rs.randint(100, size=N)
        nx = np.append(st[1:], last)
        trip = np.stack([st, ac, nx], axis=1)
        text.append(block("iid_transitions", dict(states=100, actions=100, count=N, seed=seed),
                          trip, 10))
    # Index-to-vector tables: np.random.seed(0); states first, then actions; float32.
    for (nS, nA, dS, dA) in ((100, 100, 11, 3), (100, 100, 17, 6), (10, 10, 111, 8)):
        np.random.seed(0)
        st = (2 * np.random.rand(nS, dS) - 1).astype(np.float32)
        at = (2 * np.random.rand(nA, dA) - 1).astype(np.float32)
        extra = [f"state_row {i} " + " ".join(str(int(b)) for b in st[i].view(np.uint32))
                 for i in (0, 1, nS - 1)]
        extra += [f"action_row {i} " + " ".join(str(int(b)) for b in at[i].view(np.uint32))
                  for i in (0, 1, nA - 1)]
        extra.append(f"state_sum {float(st.astype(np.float64).sum())!r}")
        extra.append(f"action_sum {float(at.astype(np.float64).sum())!r}")
        text.append(block("tables", dict(states=nS, actions=nA, state_dim=dS, action_dim=dA,
                                         seed=0), extra=extra))
    # Pair mapping: first nS*nA entries of RandomState(seed).permutation(nS*nA).
    m = np.random.RandomState(666).permutation(10 * 7)
    text.append(block("pair_mapping", dict(states=10, actions=7, seed=666),
                      extra=["map " + " ".join(str(int(x)) for x in m)]))
    return text


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, fn in (("mc.txt", mc_cases), ("iid.txt", iid_cases), ("mdp.txt", mdp_cases)):
        t = time.time()
        body = "".join(fn())
        with open(os.path.join(OUT, name), "w") as f:
            f.write("# Generated by tools/gen_synthetic_golden.py (numpy %s, torch %s). Do not edit.\n"
                    % (np.__version__, torch.__version__))
            f.write(body)
        print(f"{name}: {time.time() - t:.1f}s", file=sys.stderr)


if __name__ == "__main__":
    main()
