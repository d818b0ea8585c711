"""Shared fixtures of the Python module's tests: golden files, the `synthrl` program, a small
Pendulum dataset collected by the program."""
import os
import pathlib
import subprocess

import pytest

import synthrl

DATA = pathlib.Path(os.environ.get("SYNTHRL_TEST_DATA_DIR",
                                   pathlib.Path(__file__).resolve().parents[1] / "data"))
PROGRAM = os.environ.get("SYNTHRL_PROGRAM", "")

FNV_OFFSET, FNV_PRIME, MASK = 0xCBF29CE484222325, 0x100000001B3, (1 << 64) - 1


def fnv1a(ids):
    """FNV-1a 64 over int32 little-endian bytes, row-major (tests/synthetic/golden.hpp)."""
    import numpy as np
    h = FNV_OFFSET
    for b in np.ascontiguousarray(ids, dtype="<i4").tobytes():
        h = ((h ^ b) * FNV_PRIME) & MASK
    return h


def read_blocks(name):
    """Blocks of tests/data/synthetic/<name>: dicts with kind, values, lines and rows."""
    blocks, cur = [], None
    for line in (DATA / "synthetic" / name).read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        key, _, rest = line.partition(" ")
        if key == "begin":
            cur = {"kind": rest, "values": {}, "lines": [], "rows": []}
            blocks.append(cur)
        elif key == "end":
            cur = None
        elif cur is not None:
            cur["lines"].append((key, rest))
            if key == "row":
                cur["rows"].append([int(x) for x in rest.split()[1:]])
            else:
                cur["values"][key] = rest
    return blocks


def read_random_golden():
    """tests/data/random/golden.txt: key -> list of value strings."""
    out = {}
    for line in (DATA / "random" / "golden.txt").read_text().splitlines():
        parts = line.split()
        if len(parts) >= 2:
            out[parts[0]] = parts[2:]
    return out


def run_program(*args, cwd=None):
    """Runs the synthrl program quietly; returns its stdout."""
    r = subprocess.run([PROGRAM, "--quiet", *map(str, args)], cwd=cwd, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout


needs_program = pytest.mark.skipif(not PROGRAM or not synthrl.have_hdf5,
                                   reason="needs the synthrl program and HDF5")


@pytest.fixture(scope="session")
def pendulum_file(tmp_path_factory):
    """A 2000-step 'medium' Pendulum dataset written by `synthrl collect`."""
    path = tmp_path_factory.mktemp("data") / "pendulum_medium.h5"
    run_program("collect", "--env", "pendulum", "--kind", "medium", "--transitions", 2000,
                "--seed", 0, "--out", path)
    return path
