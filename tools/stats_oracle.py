#!/usr/bin/python3
"""Golden statistics for include/synthrl/eval/{trimmed_mean,aggregate_metrics,bootstrap,
probability_of_improvement}.hpp (tests/data/eval/stats_golden.txt), computed independently in
numpy for tests/eval/test_stats.cpp.

Point estimates (the test compares them to 1e-12), on score tables scores[t] = runs of task t:
  trim_mean(x, p): k = int(p * n) scores dropped from each end: np.partition at (k, n - k - 1),
      then np.mean of the slice [k, n - k) -- the partition-based trimmed mean (scipy is not a
      dependency, so it is written out here); IQM = trim_mean(pooled scores, 0.25)
  mean = mean over tasks of task means; median = np.median of the task means
  optimality gap(gamma) = mean over tasks of mean(max(gamma - x, 0))
  P(X > Y) = mean over tasks of U / (n m), U from mid-ranks (U = R_x - n (n + 1) / 2), checked
      against the direct double sum of S(x_i, y_j) = 1, 1/2, 0
  quantile: np.quantile(values, q) (linear)

Bootstrap (the C++ Rng is not numpy's, so distributions are compared, not draws): B = 20000
stratified resamples (runs drawn with replacement within each task; X and Y independently) from
np.random.default_rng(seed). For each level q, the bracket [Q(q - 5 s), Q(q + 5 s)] of the numpy
replicates with s = sqrt(q (1 - q) (1/B_cpp + 1/B_np)): the C++ q-quantile from B_cpp = 20000
replicates F-maps to q + N(0, q (1 - q)/B_cpp), numpy's Q(p) to p + N(0, p (1 - p)/B_np), so the
C++ quantile falls outside the bracket with probability about 6e-7 unless the two bootstrap
distributions differ. An "exact" case enumerates all n^N equally likely resamples instead
(bracket [Q(q - 5 s), Q(q + 5 s)] of the exact distribution, s = sqrt(q (1 - q)/B_cpp)).

Run with Debian's python3 (numpy only):  /usr/bin/python3 tools/stats_oracle.py [OUTDIR]

Output: blocks "<kind> <name> ..." ... "end"; inside, "x <values of task t>" lines (one per task,
in order), "y ..." likewise, and "<key> <numbers...>".
"""
import itertools
import math
import os
import sys

import numpy as np

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "eval")

B_NP = 20000      # numpy replicates
B_CPP = 20000     # C++ replicates the brackets are made for
K_SIGMA = 5.0
LEVELS = [0.025, 0.05, 0.25, 0.5, 0.75, 0.95, 0.975]


def fmt(x):
    return repr(float(x))


def trim_mean(a, proportiontocut, axis=0):
    """Partition-based trimmed mean along `axis`: int(p n) values cut from each end."""
    a = np.asarray(a, dtype=np.float64)
    nobs = a.shape[axis]
    lowercut = int(proportiontocut * nobs)
    uppercut = nobs - lowercut
    if lowercut > uppercut:
        raise ValueError("Proportion too big.")
    atmp = np.partition(a, (lowercut, uppercut - 1), axis)
    sl = [slice(None)] * atmp.ndim
    sl[axis] = slice(lowercut, uppercut)
    return np.mean(atmp[tuple(sl)], axis=axis)


def pooled(tasks):
    return np.concatenate([np.asarray(t, dtype=np.float64) for t in tasks])


def iqm(tasks):
    return float(trim_mean(pooled(tasks), 0.25))


def task_means(tasks):
    return np.array([np.mean(np.asarray(t, dtype=np.float64)) for t in tasks])


def agg_mean(tasks):
    return float(np.mean(task_means(tasks)))


def agg_median(tasks):
    return float(np.median(task_means(tasks)))


def optimality_gap(tasks, gamma):
    return float(np.mean([np.mean(np.maximum(gamma - np.asarray(t, np.float64), 0.0))
                          for t in tasks]))


def midranks(v):
    """Ranks 1..N, tied values sharing the mean of their ranks."""
    order = np.argsort(v, kind="mergesort")
    ranks = np.empty(len(v))
    sv = v[order]
    i = 0
    while i < len(v):
        j = i
        while j + 1 < len(v) and sv[j + 1] == sv[i]:
            j += 1
        ranks[order[i:j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    return ranks


def poi_ranks(xs, ys):
    probs = []
    for x, y in zip(xs, ys):
        x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
        r = midranks(np.concatenate([x, y]))
        u = r[:len(x)].sum() - len(x) * (len(x) + 1) / 2.0
        probs.append(u / (len(x) * len(y)))
    return float(np.mean(probs))


def poi_direct(xs, ys):
    probs = []
    for x, y in zip(xs, ys):
        x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
        s = (x[:, None] > y[None, :]) + 0.5 * (x[:, None] == y[None, :])
        probs.append(s.mean())
    return float(np.mean(probs))


# ---- vectorised statistics over B resamples: each task an array (B, n_t) ----
def boot_iqm(res):
    return trim_mean(np.concatenate(res, axis=1), 0.25, axis=1)


def boot_mean(res):
    return np.mean(np.stack([r.mean(axis=1) for r in res], axis=1), axis=1)


def boot_poi(rx, ry):
    per_task = []
    for x, y in zip(rx, ry):
        s = (x[:, :, None] > y[:, None, :]) + 0.5 * (x[:, :, None] == y[:, None, :])
        per_task.append(s.mean(axis=(1, 2)))
    return np.mean(np.stack(per_task, axis=1), axis=1)


def resample(tasks, rng, b):
    out = []
    for t in tasks:
        t = np.asarray(t, np.float64)
        out.append(t[rng.integers(0, len(t), size=(b, len(t)))])
    return out


def brackets(sorted_reps, b_other, b_self):
    lines = []
    for q in LEVELS:
        s = math.sqrt(q * (1 - q) * (1.0 / b_other + (1.0 / b_self if b_self else 0.0)))
        lo, hi = max(0.0, q - K_SIGMA * s), min(1.0, q + K_SIGMA * s)
        lines.append((q, lo, hi))
    return lines


def table_lines(key, tasks):
    return ["%s %s" % (key, " ".join(fmt(v) for v in t)) for t in tasks]


def point_block(name, x, y=None):
    lines = ["point " + name] + table_lines("x", x)
    if y is not None:
        lines += table_lines("y", y)
    lines.append("iqm " + fmt(iqm(x)))
    for p in (0.0, 0.1, 0.2, 0.3, 0.45):
        lines.append("trimmed_mean %s %s" % (fmt(p), fmt(trim_mean(pooled(x), p))))
    lines.append("mean " + fmt(agg_mean(x)))
    lines.append("median " + fmt(agg_median(x)))
    for g in (100.0, 50.0):
        lines.append("optimality_gap %s %s" % (fmt(g), fmt(optimality_gap(x, g))))
    if y is not None:
        p_rank, p_direct = poi_ranks(x, y), poi_direct(x, y)
        assert abs(p_rank - p_direct) < 1e-14, (name, p_rank, p_direct)
        assert abs(poi_ranks(x, y) + poi_ranks(y, x) - 1.0) < 1e-14
        lines.append("poi " + fmt(p_rank))
    return lines + ["end"]


def bootstrap_block(name, statistic, x, y=None, seed=0):
    rng = np.random.default_rng(seed)
    if statistic == "poi":
        reps = boot_poi(resample(x, rng, B_NP), resample(y, rng, B_NP))
    else:
        reps = {"iqm": boot_iqm, "mean": boot_mean}[statistic](resample(x, rng, B_NP))
    reps = np.sort(reps)
    lines = ["bootstrap %s %s %d" % (name, statistic, B_CPP)] + table_lines("x", x)
    if y is not None:
        lines += table_lines("y", y)
    alpha = (1.0 - 0.95) / 2.0
    lines.append("ci95 %s %s" % (fmt(np.quantile(reps, alpha)), fmt(np.quantile(reps, 1 - alpha))))
    for q, lo, hi in brackets(reps, B_CPP, B_NP):
        lines.append("bracket %s %s %s" % (fmt(q), fmt(np.quantile(reps, lo)),
                                           fmt(np.quantile(reps, hi))))
    return lines + ["end"]


def exact_block(name, x):
    """IQM's exact bootstrap distribution: all prod_t n_t^n_t index tuples, equally likely."""
    per_task = [list(itertools.product(t, repeat=len(t))) for t in x]
    reps = np.sort(np.array([iqm([list(c) for c in combo])
                             for combo in itertools.product(*per_task)]))
    n = len(reps)
    lines = ["bootstrap %s iqm %d" % (name, B_CPP)] + table_lines("x", x)
    for q, lo, hi in brackets(reps, B_CPP, 0):
        # Q(p) = the smallest replicate whose exact CDF reaches p (no interpolation).
        qlo = reps[max(0, math.ceil(lo * n) - 1)]
        qhi = reps[min(n - 1, max(0, math.ceil(hi * n) - 1))]
        lines.append("bracket %s %s %s" % (fmt(q), fmt(qlo), fmt(qhi)))
    return lines + ["end"]


def quantile_block(name, values, qs):
    v = np.sort(np.asarray(values, np.float64))
    lines = ["quantile " + name, "x " + " ".join(fmt(a) for a in v)]
    for q in qs:
        lines.append("q %s %s" % (fmt(q), fmt(np.quantile(v, q))))
    return lines + ["end"]


def main():
    rng = np.random.default_rng(20211206)
    blocks = []
    # Ties inside and across tasks, n = 4 per task (N = 8: k = 2).
    ties_x = [[10.0, 20.0, 20.0, 30.0], [20.0, 20.0, 50.0, 5.0]]
    ties_y = [[20.0, 20.0, 10.0, 40.0], [20.0, 5.0, 5.0, 60.0]]
    blocks.append(point_block("ties", ties_x, ties_y))
    # n = 5 (not divisible by 4: k = 1, 3 scores averaged), one task.
    blocks.append(point_block("n5", [[3.5, -1.0, 12.25, 7.0, 0.5]], [[3.5, 3.5, 0.0, 20.0, 7.0]]))
    # n = 7 on 3 tasks (N = 21: k = 5), scores on the normalised scale.
    n7x = [list(np.round(rng.uniform(0, 110, 7), 3)) for _ in range(3)]
    n7y = [list(np.round(rng.uniform(0, 100, 7), 3)) for _ in range(3)]
    blocks.append(point_block("n7_three_tasks", n7x, n7y))
    # Unequal runs per task (3, 5, 2: N = 10, k = 2), X and Y with different counts.
    blocks.append(point_block("unequal_runs", [[70.0, 10.0, 45.5], [88.0, 91.0, 12.0, 55.0, 60.0],
                                               [30.0, 101.5]],
                              [[50.0, 45.5], [90.0, 91.0, 91.0], [30.0, 20.0, 99.0, 101.5]]))
    # One run (k = 0), and an even number of tasks (median of two task means).
    blocks.append(point_block("single_run", [[42.0]], [[42.0]]))
    blocks.append(point_block("two_tasks_even_median", [[1.0, 2.0, 3.0], [10.0, 30.0, 20.0, 40.0]],
                              [[3.0, 2.0, 1.0], [40.0, 10.0, 20.0, 30.0]]))
    # Random floats (no ties, full precision), 4 tasks x 9 runs (N = 36: k = 9), wide range.
    rx = [list(rng.normal(60, 30, 9)) for _ in range(4)]
    ry = [list(rng.normal(55, 30, 11)) for _ in range(4)]
    blocks.append(point_block("random_floats", rx, ry))

    # Bootstrap distributions.
    bx = [list(np.round(rng.uniform(0, 100, n), 2)) for n in (5, 8, 6)]
    by = [list(np.round(rng.uniform(0, 100, n), 2)) for n in (6, 4, 7)]
    blocks.append(bootstrap_block("iqm_unequal", "iqm", bx, seed=1))
    blocks.append(bootstrap_block("mean_unequal", "mean", bx, seed=2))
    blocks.append(bootstrap_block("poi_unequal", "poi", bx, by, seed=3))
    # Stratification: a pooled bootstrap would move runs between the low and the high task.
    strat = [[0.0, 2.0, 4.0, 6.0, 8.0], [92.0, 94.0, 96.0, 98.0, 100.0]]
    blocks.append(bootstrap_block("iqm_stratified", "iqm", strat, seed=4))
    blocks.append(exact_block("iqm_exact", [[0.0, 10.0, 40.0], [50.0, 55.0, 90.0]]))

    blocks.append(quantile_block("quantiles", [3.0, -1.0, 2.5, 2.5, 10.0, 7.25, 0.0],
                                 [0.0, 0.025, 0.1, 1.0 / 3.0, 0.5, 0.9, 0.975, 1.0]))
    blocks.append(quantile_block("quantiles_random", list(rng.normal(0, 1, 2000)),
                                 [(1.0 - 0.95) / 2.0, 1.0 - (1.0 - 0.95) / 2.0, 0.5, 0.123456789]))

    os.makedirs(OUT, exist_ok=True)
    path = os.path.join(OUT, "stats_golden.txt")
    with open(path, "w") as f:
        f.write("# tools/stats_oracle.py: aggregate metrics, probability of improvement and\n"
                "# bootstrap quantile brackets (B = %d, %g sigma) for tests/eval/test_stats.cpp\n"
                % (B_CPP, K_SIGMA))
        for blk in blocks:
            f.write("\n".join(blk) + "\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
