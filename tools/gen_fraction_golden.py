#!/usr/bin/python3
"""Golden subsets of the reference data-fraction rule (FractionMode::Reference, data/dataset.hpp).

The reference fine-tunes on a fraction x of n items (DT trajectories, CQL transitions) chosen by
    np.random.seed(0); idx = np.random.choice(n, int(n * x), replace=False)
once for every training seed. This writes tests/data/datasets/reference_subset.txt, one case per
line, with idx sorted ascending (synthrl keeps file order):

    <n> <x as repr> <k> <id_0> ... <id_{k-1}>

Run with Debian's python3 (numpy 1.24): /usr/bin/python3 tools/gen_fraction_golden.py
"""
import os

import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "datasets",
                   "reference_subset.txt")
CASES = [(10, 0.5), (7, 0.3), (2041, 0.1), (1000, 0.25), (1093, 0.8), (100003, 0.01), (5, 1.0)]

lines = []
for n, x in CASES:
    np.random.seed(0)
    idx = np.sort(np.random.choice(n, int(n * x), replace=False))
    lines.append(f"{n} {x!r} {len(idx)} " + " ".join(str(int(i)) for i in idx))
with open(OUT, "w") as f:
    f.write("\n".join(lines) + "\n")
print(f"wrote {OUT}: {len(lines)} cases")
