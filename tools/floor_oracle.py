#!/usr/bin/python3
"""Golden loss floors of synthrl's two pre-training objectives (tests/data/synthetic/floors.txt).

An independent numpy implementation of what synthetic/next_token_floor.hpp and
synthetic/forward_dynamics_floor.hpp compute, from the generators' definitions in
docs/reference.md (section 1.1 Markov chain, section 4 MDP, section 5 forward dynamics):

  Markov chain (float64): row of context c = softmax(default_rng([c_j + 1 + S0]).random(V) / tau),
    P0 = softmax(default_rng(S0).random(V) / tau). The law of the context at each position is
    carried as a (V,)*k array (summed over the oldest token), the stationary law of the V^n
    contexts comes from a least-squares solve of [T^T - I; 1] pi = [0; 1].
  MDP (legacy numpy, float32 softmax in numpy):
    pi(.|s) = softmax32(RandomState(s).rand(A) / tau_pi),
    P(.|s, a) = softmax32(RandomState(888 s + 777 a).rand(S) / tau_T), tau = inf: uniform;
    data: seed(J) randint(S) start, then seed(42 + 1000 j + 333 t) choice(A, p=pi) and
    seed(666 + 1000 j + 333 t) choice(S, p=P); phi = float32(2 rand(S, dS) - 1) after seed(0).
    Floors with E||phi - mu||^2 = E||phi||^2 - ||mu||^2 (the C++ code uses two passes).

Run with Debian's python3 (numpy only):  /usr/bin/python3 tools/floor_oracle.py [OUTDIR]

Output format (the block format of tools/gen_synthetic_golden.py):
    begin <kind>
    <key> <value...>
    end
"""
import math
import os
import sys

import numpy as np

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "synthetic")


def fmt(x):
    return "inf" if isinstance(x, float) and math.isinf(x) else repr(float(x))


def block(kind, params):
    lines = ["begin " + kind]
    for k, v in params.items():
        if isinstance(v, (list, tuple, np.ndarray)):
            v = " ".join(fmt(x) if isinstance(x, (float, np.floating)) else str(int(x)) for x in v)
        elif isinstance(v, float):
            v = fmt(v)
        lines.append(f"{k} {v}")
    lines.append("end")
    return "\n".join(lines) + "\n"


def entropy(p, axis=-1):
    """-sum p log p over `axis`, 0 log 0 = 0 (nats)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(p > 0, -p * np.log(p), 0.0)
    return t.sum(axis=axis)


# ---------------------------------------------------------------------------------------------
# Markov chain next-token floor (docs/reference.md 1.1)
# ---------------------------------------------------------------------------------------------
def chain_row(ctx, V, tau, S0):
    u = np.random.default_rng([int(c) + 1 + S0 for c in ctx]).random(V)
    x = u / tau
    e = np.exp(x - x.max())
    return e / e.sum()


def chain_rows(k, V, tau, S0):
    """Rows of every k-token context as an array (V,)*k + (V,)."""
    R = np.empty((V,) * k + (V,))
    for ctx in np.ndindex(*(V,) * k):
        R[ctx] = chain_row(ctx, V, tau, S0)
    return R


def mc_floor(V, n, tau, S0, L):
    u0 = np.random.default_rng(S0).random(V) / tau
    p0 = np.exp(u0 - u0.max())
    p0 /= p0.sum()
    rows = {k: chain_rows(k, V, tau, S0) for k in range(1, n + 1)}
    # Expected floor: joint law of the context of the token at position i = 1..L-1.
    joint = p0.copy()  # (V,) law of c_1 = (x_0)
    per_position, marginals = [], []
    for i in range(1, L):
        k = min(i, n)
        R = rows[k]
        per_position.append(float((joint * entropy(R)).sum()))
        pair = joint[..., None] * R  # (V,)*k + (V,): law of (c_i, x_i)
        marginals.append(pair.reshape(-1, V).sum(axis=0))
        joint = pair if k < n else pair.sum(axis=0)
    q = np.mean(marginals, axis=0)
    # Stationary law of the V^n contexts: T[c, c'] with c' = (c_2..c_n, x).
    m = V ** n
    R = rows[n].reshape(m, V)
    T = np.zeros((m, m))
    for c in range(m):
        T[c, (c % (m // V)) * V + np.arange(V)] = R[c]
    A = np.vstack([T.T - np.eye(m), np.ones((1, m))])
    b = np.zeros(m + 1)
    b[-1] = 1.0
    pi = np.linalg.lstsq(A, b, rcond=None)[0]
    rate = float(pi @ entropy(R))
    unigram = pi.reshape(m // V, V).sum(axis=0)
    return dict(states=V, order=n, temperature=tau, seed=S0, length=L,
                entropy_rate=rate, marginal_entropy=float(entropy(unigram)),
                loss=float(np.mean(per_position)), unigram_loss=float(entropy(q)),
                position_entropy=per_position)


def mc_cases():
    text = []
    for (V, n, L) in ((6, 1, 12), (5, 2, 12), (4, 3, 10)):
        for tau in (0.3, 1.0):
            text.append(block("mc_floor", mc_floor(V, n, tau, 666, L)))
    text.append(block("mc_floor", mc_floor(10, 1, 0.1, 666, 32)))
    text.append(block("mc_floor", mc_floor(7, 2, 0.5, 3, 20)))
    return text


# ---------------------------------------------------------------------------------------------
# Forward-dynamics floor on the synthetic MDP (docs/reference.md 4 and 5)
# ---------------------------------------------------------------------------------------------
def softmax32(u, tau):
    """float32(u / tau), then a float32 softmax with numpy's own exp and sum."""
    x = (np.asarray(u, dtype=np.float64) / tau).astype(np.float32)
    e = np.exp(x - x.max())
    return e / e.sum()


def mdp_row(seed, n, tau):
    """The row as the generator's choice(p) sees it: None for uniform (tau = inf)."""
    if math.isinf(tau):
        return None
    np.random.seed(seed)
    return softmax32(np.random.rand(n), tau)


def mdp_data(nS, nA, J, T, pt, tt):
    """Fixed start, every draw after reseeding the legacy global generator."""
    S, A, S2 = [], [], []
    for j in range(J):
        np.random.seed(J)
        s = np.random.randint(nS)
        for t in range(T):
            pi = mdp_row(s, nA, pt)
            np.random.seed(42 + 1000 * j + 333 * t)
            a = np.random.choice(nA, p=pi)
            P = mdp_row(888 * s + 777 * a, nS, tt)
            np.random.seed(666 + 1000 * j + 333 * t)
            s2 = np.random.choice(nS, p=P)
            S.append(s)
            A.append(a)
            S2.append(s2)
            s = s2
    return np.array(S), np.array(A), np.array(S2)


def fd_floor(P, phi, w):
    """P: (S, A, S) float64 rows, phi: (S, dS), w: (S, A) weights -> (floor, constant)."""
    dS = phi.shape[1]
    w = w / w.sum()
    mu = P @ phi                                    # (S, A, dS)
    second = P @ (phi ** 2).sum(axis=1)            # E ||phi(s')||^2, (S, A)
    floor = float((w * (second - (mu ** 2).sum(axis=2))).sum()) / dS
    m = np.einsum("sa,sat->t", w, P)               # marginal law of s'
    bar = m @ phi
    constant = float(m @ (phi ** 2).sum(axis=1) - bar @ bar) / dS
    return floor, constant


def fd_case(nS, nA, dS, dA, pt, tt, J, T):
    np.random.seed(0)
    phi = (2 * np.random.rand(nS, dS) - 1).astype(np.float32).astype(np.float64)
    P = np.empty((nS, nA, nS))
    for s in range(nS):
        for a in range(nA):
            row = mdp_row(888 * s + 777 * a, nS, tt)
            row = np.full(nS, 1.0 / nS) if row is None else row.astype(np.float64)
            P[s, a] = row / row.sum()
    S, A, S2 = mdp_data(nS, nA, J, T, pt, tt)
    counts = np.zeros((nS, nA))
    np.add.at(counts, (S, A), 1.0)
    floor, constant = fd_floor(P, phi, counts)
    uniform_floor, uniform_constant = fd_floor(P, phi, np.ones((nS, nA)))
    # Empirical: per-pair means of phi(s') over the data rows.
    sums = np.zeros((nS, nA, dS))
    np.add.at(sums, (S, A), phi[S2])
    means = sums / np.maximum(counts, 1)[..., None]
    y = phi[S2]
    emp_floor = float(((y - means[S, A]) ** 2).mean())
    emp_constant = float(((y - y.mean(axis=0)) ** 2).mean())
    return dict(states=nS, actions=nA, state_dim=dS, action_dim=dA, policy_temperature=pt,
                transition_temperature=tt, trajectories=J, length=T,
                counts=counts.reshape(-1).astype(np.int64), floor=floor, constant=constant,
                uniform_floor=uniform_floor, uniform_constant=uniform_constant,
                empirical_floor=emp_floor, empirical_constant=emp_constant)


def fd_cases():
    text = []
    for tt in (0.3, 1.0, math.inf):
        text.append(block("fd_floor", fd_case(5, 3, 4, 2, 1.0, tt, 4, 50)))
    text.append(block("fd_floor", fd_case(8, 4, 3, 2, 0.5, 0.2, 6, 40)))
    return text


def main():
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "floors.txt"), "w") as f:
        f.write("# Generated by tools/floor_oracle.py (numpy %s). Do not edit.\n" % np.__version__)
        f.write("".join(mc_cases() + fd_cases()))


if __name__ == "__main__":
    main()
