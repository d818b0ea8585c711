#!/usr/bin/env python3
"""Robustness suite of the `synthrl` program (ctest label `robustness`; contract in docs/cli.md).

    robustness.py SYNTHRL [--quick] [--keep]

Runs, two at a time:
  corpus     mutants of every file kind the program reads (D4RL and Minari datasets,
             checkpoint.h5, token and transition CSV/HDF5, sweep JSON, BPE vocab/merges): byte
             flips, truncations, garbage, edited numbers and JSON values, and with h5py missing
             keys, wrong dtypes and shapes, NaNs, huge claimed sizes, flips inside tensor data
             (which must be refused: checkpoints carry checksums) and bad counters;
  flags      bad values ('', nan, -1, out of range, not a number) of every numeric flag of every
             sub-command (exit 2), and huge sizes (no crash, no hang);
  resume     kill -9 at random moments then --resume, compared with an uninterrupted run (every
             column but seconds); --resume without a checkpoint (exit 2, progress.csv intact);
  disk-full  writes onto a small tmpfs (skipped with a message where it cannot be mounted);
  safety     command injection through plot labels, plot --out, Slurm fields and sweep paths;
             outputs that are inputs; sweep names that escape or collide.
A case counts as a crash (signal, sanitizer report), a hang (timeout), a wrong exit code, or
files left behind (temporary files, or outputs of a failed command). The last line is the
report; the exit status is 1 when any count is not 0.
"""
import argparse
import concurrent.futures
import hashlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TEXT_DATA = os.path.join(HERE, "..", "data", "text")


class Suite:
    def __init__(self, binary, work, quick):
        self.bin = binary
        self.work = work
        self.quick = quick
        self.lock = threading.Lock()
        self.counts = {"cases": 0, "crashes": 0, "hangs": 0, "wrong exit codes": 0,
                       "files left": 0}
        self.problems = []
        self.serial = 0

    def fresh(self, name):
        with self.lock:
            self.serial += 1
            d = os.path.join(self.work, "t", "%s-%d" % (name, self.serial))
        os.makedirs(d)
        return d

    def record(self, case, kind, detail):
        with self.lock:
            self.counts[kind] += 1
            if len(self.problems) < 40:
                self.problems.append("%s: %s: %s" % (kind, case, detail))

    def run(self, args, timeout=60, cwd=None, env=None):
        """(exit status or 'hang', stdout, stderr) of `synthrl --quiet args`."""
        env = dict(env if env is not None else os.environ)
        # A sanitizer build: HDF5's own leaks are not findings, and an allocation too big to
        # make fails as in a plain build (std::bad_alloc) instead of aborting.
        if "LSAN_OPTIONS" not in env:
            env["LSAN_OPTIONS"] = "print_suppressions=0:suppressions=" + os.path.join(
                HERE, "lsan.supp")
        env["ASAN_OPTIONS"] = env.get("ASAN_OPTIONS", "") + ":allocator_may_return_null=1"
        try:
            p = subprocess.run([self.bin, "--quiet"] + args, capture_output=True, timeout=timeout,
                               cwd=cwd, env=env, stdin=subprocess.DEVNULL)
            return (p.returncode, p.stdout.decode(errors="replace"),
                    p.stderr.decode(errors="replace"))
        except subprocess.TimeoutExpired:
            return "hang", "", ""

    def case(self, name, args, allowed=(0, 1, 2), watch=(), absent=(), timeout=60, cwd=None,
             one_line=True, env=None):
        """Runs one case and counts it. `watch`: folders that must hold no temporary files
        afterwards; `absent`: paths that must not exist after a failure."""
        rc, out, err = self.run(args, timeout, cwd, env)
        with self.lock:
            self.counts["cases"] += 1
        if rc == "hang":
            self.record(name, "hangs", " ".join(args))
            return rc, out, err
        if rc < 0 or rc >= 128 or "ERROR: AddressSanitizer" in err or \
                "ERROR: LeakSanitizer" in err or "runtime error:" in err:
            self.record(name, "crashes", "exit %s: %s | %s" % (rc, " ".join(args), err[-300:]))
            return rc, out, err
        # Sanitizer notes (an allocation refused, say) are not the program's lines.
        lines = [l for l in err.splitlines() if l.strip() and not l.startswith("==")]
        if rc not in allowed:
            self.record(name, "wrong exit codes",
                        "exit %d, expected %s: %s | %s" % (rc, allowed, " ".join(args), err[-300:]))
        elif rc != 0 and one_line and len(lines) != 1:
            self.record(name, "wrong exit codes",
                        "%d lines on stderr: %s" % (len(lines), err[-300:]))
        left = [os.path.join(d, f) for d in watch if os.path.isdir(d) for f in os.listdir(d)
                if ".tmp-" in f or ".tmp." in f]
        if rc != 0:
            left += [p for p in absent if os.path.lexists(p)]
        if left:
            self.record(name, "files left", "%s after: %s" % (left, " ".join(args)))
        return rc, out, err

    def no_file(self, name, path, detail):
        """`path` must not exist (then it is removed, so that later cases start clean)."""
        self.expect(name, not os.path.exists(path), detail)
        if os.path.exists(path):
            os.remove(path)

    def expect(self, name, ok, detail):
        """A property checked outside a program run (counted as a wrong exit code)."""
        with self.lock:
            self.counts["cases"] += 1
        if not ok:
            self.record(name, "wrong exit codes", detail)

    def need(self, args, cwd=None):
        rc, out, err = self.run(args, 600, cwd)
        if rc != 0:
            sys.exit("robustness: setup step failed (exit %s): synthrl %s\n%s" %
                     (rc, " ".join(args), err))
        return out


def digest(path):
    h = hashlib.sha256()
    for root, _, files in os.walk(path) if os.path.isdir(path) else [("", [], [path])]:
        for f in sorted(files):
            with open(os.path.join(root, f), "rb") as fh:
                h.update(fh.read())
    return h.hexdigest()


# ---------------------------------------------------------------- base files

def make_base(s):
    b = os.path.join(s.work, "base")
    os.makedirs(b)
    s.need(["collect", "--env", "pendulum", "--kind", "medium", "--transitions", "2000",
            "--out", b + "/d4rl.h5"])
    s.need(["dataset", "convert", b + "/d4rl.h5", b + "/minari"])
    s.need(["generate", "tokens", "--scheme", "iid", "--states", "20", "--length", "16",
            "--sequences", "64", "--out", b + "/tok.csv"])
    s.need(["generate", "tokens", "--scheme", "iid", "--states", "20", "--length", "16",
            "--sequences", "64", "--out", b + "/tok.h5"])
    s.need(["generate", "transitions", "--scheme", "iid", "--states", "10", "--actions", "5",
            "--trajectories", "8", "--length", "16", "--out", b + "/tr.csv"])
    s.need(["generate", "transitions", "--scheme", "iid", "--states", "10", "--actions", "5",
            "--trajectories", "8", "--length", "16", "--out", b + "/tr.h5"])
    s.need(cql_args(b + "/d4rl.h5", b + "/cqlrun", 4))
    s.need(["pretrain", "gpt", "--data", b + "/tok.csv", "--batch", "4", "--embed", "8",
            "--layers", "1", "--updates", "2", "--log-every", "1", "--out", b + "/gptrun"])
    sweep = {"name": "robust", "out": "runs", "algorithm": "cql",
             "datasets": [{"name": "pend", "file": "d4rl.h5", "env": "pendulum"}],
             "variants": [{"name": "CQL"},
                          {"name": "CQL+MDP", "generate": {"scheme": "mdp", "states": 5,
                                                           "actions": 5, "trajectories": 4,
                                                           "length": 8},
                           "pretrain": {"updates": 2, "hidden": "8,8", "batch": 8}}],
             "seeds": [0, 1], "data_fraction": [0.5, 1],
             "train": {"updates": 2, "eval-every": 2, "eval-episodes": 0, "hidden": "8,8",
                       "batch": 8},
             "slurm": {"time": "00:10:00", "mem": "500M", "cpus": 1, "partition": "cpu"}}
    with open(b + "/sweep.json", "w") as f:
        json.dump(sweep, f, indent=1)
    return b


def cql_args(dataset, out, updates, extra=()):
    return ["train", "cql", "--dataset", dataset, "--env", "pendulum", "--updates", str(updates),
            "--eval-every", "2", "--eval-episodes", "1", "--batch", "8", "--hidden", "8,8",
            "--threads", "1", "--out", out] + list(extra)


# ---------------------------------------------------------------- mutations

def byte_mutants(data, rng, n):
    out = []
    for k in range(n):
        b = bytearray(data)
        kind = k % 5
        if kind == 0:  # flip bits
            for _ in range(rng.choice([1, 4, 32])):
                i = rng.randrange(len(b))
                b[i] ^= 1 << rng.randrange(8)
        elif kind == 1:  # truncate
            b = b[:rng.randrange(len(b))]
        elif kind == 2:  # zero a block
            i = rng.randrange(len(b))
            b[i:i + 512] = bytes(len(b[i:i + 512]))
        elif kind == 3:  # garbage block
            i = rng.randrange(len(b))
            b[i:i + 64] = bytes(rng.randrange(256) for _ in range(len(b[i:i + 64])))
        else:  # append garbage
            b += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 4096)))
        out.append(("bytes%d" % kind, bytes(b)))
    return out


NUMBERS = ["-1", "nan", "inf", "1e400", "99999999999999999999", "2147483647", "-2147483648",
           "", "x", "0", "1.5", "9223372036854775807"]


def text_mutants(text, rng, n):
    out = []
    lines = text.split("\n")
    for k in range(n):
        kind = k % 4
        if kind == 0:  # replace a number
            ms = list(re.finditer(r"-?\d+(\.\d+)?", text))
            if not ms:
                continue
            m = rng.choice(ms)
            t = text[:m.start()] + rng.choice(NUMBERS) + text[m.end():]
        elif kind == 1:  # drop a line
            ls = list(lines)
            del ls[rng.randrange(len(ls))]
            t = "\n".join(ls)
        elif kind == 2:  # a line with other fields
            ls = list(lines)
            ls.insert(rng.randrange(len(ls) + 1), rng.choice(["1,2", ",,,,", "a,b,c,d,e", "\x00",
                                                             "1," * 300, "\"", "{"]))
            t = "\n".join(ls)
        else:  # duplicate then cut
            i = rng.randrange(len(text) + 1)
            t = text[:i] + text[rng.randrange(len(text) + 1):]
        out.append(("text%d" % kind, t.encode(errors="surrogateescape")))
    return out


def json_mutants(obj, rng, n):
    paths = []

    def walk(o, p):
        paths.append(p)
        if isinstance(o, dict):
            for k, v in o.items():
                walk(v, p + [k])
        elif isinstance(o, list):
            for i, v in enumerate(o):
                walk(v, p + [i])
    walk(obj, [])
    values = [None, -1, 2 ** 63, 1e308, "", "../..", "a/b", "..", [], {}, [1, 1], True, "x\ny",
              "$(touch INJECTED)", 0.0, "8G\ntouch INJECTED"]
    out = []
    for k in range(n):
        o = json.loads(json.dumps(obj))
        p = rng.choice(paths[1:])
        parent = o
        for key in p[:-1]:
            parent = parent[key]
        if k % 3 == 0 and isinstance(parent, dict):
            del parent[p[-1]]
        else:
            parent[p[-1]] = rng.choice(values)
        out.append(("json%d" % (k % 3), json.dumps(o).encode()))
    return out


def h5py_mutants(path, rng, kind):
    """Structural mutants written with h5py: (name, bytes, must_fail)."""
    import h5py
    import numpy as np
    out = []
    tmp = path + ".work.h5"

    def variant(name, edit, must_fail=False):
        shutil.copyfile(path, tmp)
        try:
            with h5py.File(tmp, "r+") as f:
                if edit(f) is False:  # nothing to change in this dataset
                    return
        except Exception:  # an edit h5py refuses is no mutant
            return
        with open(tmp, "rb") as fh:
            out.append((name, fh.read(), must_fail))

    names = []
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    if not rng:
        names = names[:6]
    for n in names:
        variant("del:" + n, lambda f, n=n: f.__delitem__(n))
        variant("str:" + n, lambda f, n=n: (f.__delitem__(n), f.create_dataset(n, data="text")))

        def shorter(f, n=n):
            d = f[n][()]
            if not (getattr(d, "ndim", 0) >= 1 and len(d) > 1):
                return False
            if True:
                attrs = dict(f[n].attrs)
                del f[n]
                f.create_dataset(n, data=d[:-1])
                for k, v in attrs.items():
                    f[n].attrs[k] = v
        variant("short:" + n, shorter, kind == "checkpoint")

        def nans(f, n=n):
            d = f[n]
            if not (d.dtype.kind == "f" and d.size):
                return False
            if True:
                a = d[()]
                a.flat[0] = np.nan
                d[...] = a
        variant("nan:" + n, nans, kind == "checkpoint")

        def huge(f, n=n):
            d = f[n]
            if d.ndim < 1:
                return False
            if True:
                attrs = dict(d.attrs)
                shape = (2 ** 40,) + d.shape[1:]
                dt = d.dtype
                del f[n]
                f.create_dataset(n, shape=shape, dtype=dt, chunks=(1,) + shape[1:])
                for k, v in attrs.items():
                    f[n].attrs[k] = v
        variant("huge:" + n, huge)
        if kind == "checkpoint":
            # A flipped byte inside the stored values: must be refused.
            def flip(f, n=n):
                d = f[n]
                off = d.id.get_offset()
                if off is None or d.id.get_storage_size() == 0:
                    raise ValueError("no contiguous data")
                flip.at = off + rng.randrange(d.id.get_storage_size())
            flip.at = None
            variant("noop", flip)
            if flip.at is not None and out and out[-1][0] == "noop":
                name, data, _ = out.pop()
                b = bytearray(data)
                b[flip.at] ^= 0x04
                out.append(("dataflip:" + n, bytes(b), True))
            elif out and out[-1][0] == "noop":
                out.pop()
    if kind == "checkpoint":
        for v in (-5, 2 ** 62):
            def counter(f, v=v):
                c = f["counters/update"]
                c[()] = v
            variant("update=%d" % v, counter, True)
    os.remove(tmp) if os.path.exists(tmp) else None
    return out


# ---------------------------------------------------------------- corpus

def corpus(s, base, pool, rng):
    n_bytes = 5 if s.quick else 24
    n_text = 4 if s.quick else 20
    jobs = []

    def submit(name, data, consumer, must_fail=False):
        jobs.append(pool.submit(consume, s, name, data, consumer, must_fail))

    kinds = [
        ("d4rl", base + "/d4rl.h5", "h5", ["info", "convert", "train"]),
        ("minari", base + "/minari/data/main_data.hdf5", "h5", ["minari"]),
        ("minari-json", base + "/minari/data/metadata.json", "json", ["minari"]),
        ("checkpoint", base + "/cqlrun/checkpoint.h5", "h5", ["rollout", "resume"]),
        ("gpt-checkpoint", base + "/gptrun/checkpoint.h5", "h5", ["dt-init"]),
        ("tokens-csv", base + "/tok.csv", "text", ["gpt"]),
        ("tokens-h5", base + "/tok.h5", "h5", ["gpt"]),
        ("transitions-csv", base + "/tr.csv", "text", ["cqlpre"]),
        ("transitions-h5", base + "/tr.h5", "h5", ["cqlpre"]),
        ("sweep", base + "/sweep.json", "json", ["dry", "slurm"]),
        ("bpe-vocab", os.path.join(TEXT_DATA, "vocab.json"), "json", ["bpe-vocab"]),
        ("bpe-merges", os.path.join(TEXT_DATA, "merges.txt"), "text", ["bpe-merges"]),
    ]
    for kind, path, fmt, consumers in kinds:
        with open(path, "rb") as f:
            data = f.read()
        mutants = [(m, d, False) for m, d in byte_mutants(data, rng, n_bytes)]
        if fmt == "text":
            mutants += [(m, d, False) for m, d in
                        text_mutants(data.decode(errors="surrogateescape"), rng, n_text)]
        if fmt == "json":
            if kind == "bpe-vocab":  # a big file: a few value edits
                obj = json.loads(data)
                keys = list(obj)[:50]
                small = {k: obj[k] for k in keys}
                mutants += [(m, json.dumps(dict(obj, **json.loads(d))).encode(), False)
                            for m, d in json_mutants(small, rng, n_text)]
            else:
                mutants += [(m, d, False) for m, d in json_mutants(json.loads(data), rng, n_text)]
        if fmt == "h5":
            mutants += h5py_mutants(path, None if s.quick else rng,
                                    "checkpoint" if "checkpoint" in kind else kind)
        for m, d, must_fail in mutants:
            for c in consumers:
                if c in ("convert", "train", "resume", "dt-init") and m.startswith("bytes") and \
                        rng.random() < 0.6:
                    continue  # the slower consumers see a part of the byte mutants
                submit("%s/%s/%s" % (kind, m, c), d, (kind, c), must_fail)
    for j in jobs:
        j.result()


def consume(s, name, data, consumer, must_fail):
    kind, c = consumer
    # Damage that must be refused is refused where the damaged object is read: a resume reads
    # every object, a rollout only the policy, --init only the model and its sizes.
    what = name.split("/", 1)[1]
    if c == "rollout":
        must_fail = must_fail and ":policy/" in what
    elif c == "dt-init":
        must_fail = must_fail and ":model/" in what
    d = s.fresh("corpus")
    base = os.path.join(s.work, "base")
    allowed = (1, 2) if must_fail else (0, 1, 2)

    def put(path):
        with open(path, "wb") as f:
            f.write(data)
        return path
    if kind == "d4rl":
        f = put(d + "/data.h5")
        if c == "info":
            s.case(name, ["dataset", "info", f], allowed, [d])
        elif c == "convert":
            s.case(name, ["dataset", "convert", f, d + "/out"], allowed, [d, d + "/out/data"],
                   [d + "/out/data/main_data.hdf5"])
        else:
            s.case(name, cql_args(f, d + "/run", 2, ["--eval-episodes", "0"]), allowed,
                   [d, d + "/run"], [d + "/run/summary.json"])
    elif kind.startswith("minari"):
        shutil.copytree(base + "/minari", d + "/m")
        put(d + "/m/data/" + ("metadata.json" if kind == "minari-json" else "main_data.hdf5"))
        s.case(name, ["dataset", "info", d + "/m"], allowed, [d])
    elif kind == "checkpoint":
        shutil.copytree(base + "/cqlrun", d + "/run")
        os.remove(d + "/run/summary.json")  # a run to resume
        put(d + "/run/checkpoint.h5")
        if c == "rollout":
            s.case(name, ["env", "rollout", "--env", "pendulum", "--policy", d + "/run",
                          "--episodes", "1"], allowed, [d])
        else:
            s.case(name, cql_args(base + "/d4rl.h5", d + "/run", 6, ["--resume"]), allowed,
                   [d + "/run"], [d + "/run/summary.json"])
    elif kind == "gpt-checkpoint":
        f = put(d + "/ckpt.h5")
        s.case(name, ["train", "dt", "--dataset", base + "/d4rl.h5", "--env", "pendulum",
                      "--init", f, "--updates", "2", "--eval-every", "2", "--eval-episodes", "1",
                      "--batch", "4", "--out", d + "/run"], allowed, [d, d + "/run"],
               [d + "/run/summary.json"])
    elif kind.startswith("tokens"):
        f = put(d + ("/tok.csv" if kind.endswith("csv") else "/tok.h5"))
        s.case(name, ["pretrain", "gpt", "--data", f, "--batch", "2", "--embed", "8", "--layers",
                      "1", "--updates", "1", "--out", d + "/run"], allowed, [d, d + "/run"],
               [d + "/run/summary.json"])
    elif kind.startswith("transitions"):
        f = put(d + ("/tr.csv" if kind.endswith("csv") else "/tr.h5"))
        s.case(name, ["pretrain", "cql", "--data", f, "--obs-dim", "2", "--act-dim", "1",
                      "--updates", "1", "--batch", "4", "--hidden", "4,4", "--threads", "1",
                      "--out", d + "/run"], allowed, [d, d + "/run"], [d + "/run/summary.json"])
    elif kind == "sweep":
        shutil.copyfile(base + "/d4rl.h5", d + "/d4rl.h5")
        f = put(d + "/sweep.json")
        if c == "dry":
            s.case(name, ["sweep", f, "--dry-run"], allowed, [d])
        else:
            rc, _, _ = s.case(name, ["sweep", f, "--slurm", d + "/job.sbatch"], allowed, [d],
                              [d + "/job.sbatch"])
            if rc == 0:
                check_script(s, name, d + "/job.sbatch", d)
    else:  # BPE files
        vocab, merges = os.path.join(TEXT_DATA, "vocab.json"), os.path.join(TEXT_DATA, "merges.txt")
        if kind == "bpe-vocab":
            vocab = put(d + "/vocab.json")
        else:
            merges = put(d + "/merges.txt")
        s.case(name, ["pretrain", "gpt", "--data", os.path.join(TEXT_DATA, "sample.txt"), "--text",
                      "--bpe-vocab", vocab, "--bpe-merges", merges, "--context", "16", "--batch",
                      "2", "--embed", "8", "--layers", "1", "--updates", "1", "--out", d + "/run"],
               allowed, [d, d + "/run"], [d + "/run/summary.json"])
    shutil.rmtree(d, ignore_errors=True)


def check_script(s, name, script, folder):
    """A written Slurm script must parse, and running it (array task 999, which the sweep
    refuses) must reach the program without running anything else."""
    p = subprocess.run(["bash", "-n", script], capture_output=True)
    s.expect(name + "/bash-n", p.returncode == 0, "bash -n: " + p.stderr.decode()[-200:])
    env = dict(os.environ, SLURM_ARRAY_TASK_ID="999", SLURM_ARRAY_JOB_ID="1",
               SLURM_CPUS_PER_TASK="1")
    p = subprocess.run(["bash", script], capture_output=True, cwd=folder, env=env, timeout=60)
    for root, _, files in os.walk(folder):
        for f in files:
            if "INJECTED" in f:
                s.record(name, "wrong exit codes", "the script created " + os.path.join(root, f))
    logs = "".join(open(os.path.join(r, f), errors="replace").read()
                   for r, _, fs in os.walk(folder) for f in fs if f.endswith(".log"))
    s.expect(name + "/run", p.returncode == 2 or "--cell" in logs,
             "script exit %d: %s %s" % (p.returncode, p.stderr.decode()[-200:], logs[-200:]))


# ---------------------------------------------------------------- flags

def leaf_commands(s):
    base = os.path.join(s.work, "base")
    b = base
    return {
        ("generate", "tokens"): ["--scheme", "iid", "--states", "5", "--length", "4",
                                 "--sequences", "8", "--out", "{d}/x.csv"],
        ("generate", "transitions"): ["--scheme", "iid", "--states", "3", "--actions", "2",
                                      "--trajectories", "2", "--length", "3", "--out", "{d}/x.csv"],
        ("dataset", "info"): [b + "/d4rl.h5"],
        ("dataset", "convert"): [b + "/d4rl.h5", "{d}/m"],
        ("env", "list"): [],
        ("env", "rollout"): ["--env", "pendulum", "--episodes", "1"],
        ("collect",): ["--env", "pendulum", "--kind", "random", "--transitions", "200",
                       "--out", "{d}/c.h5"],
        ("pretrain", "gpt"): ["--data", b + "/tok.csv", "--batch", "2", "--embed", "8",
                              "--layers", "1", "--updates", "1", "--out", "{d}/run"],
        ("pretrain", "cql"): ["--data", b + "/tr.csv", "--obs-dim", "2", "--act-dim", "1",
                              "--updates", "1", "--batch", "4", "--hidden", "4,4",
                              "--out", "{d}/run"],
        ("train", "dt"): ["--dataset", b + "/d4rl.h5", "--env", "pendulum", "--updates", "2",
                          "--eval-every", "2", "--eval-episodes", "1", "--batch", "4",
                          "--embed", "8", "--layers", "1", "--out", "{d}/run"],
        ("train", "cql"): cql_args(b + "/d4rl.h5", "{d}/run", 2)[2:],
        ("sweep",): [b + "/sweep.json", "--dry-run"],
        ("report",): [b],
        ("plot",): [b, "--out", "{d}/p.svg"],
        ("analyze",): ["--before", "init", "--after", b + "/cqlrun"],
        ("demo",): ["--out", "{d}/demo", "--seeds", "1", "--transitions", "1000",
                    "--cql-updates", "6", "--cql-pretrain", "2", "--dt-updates", "6",
                    "--dt-pretrain", "2"],
        ("version",): [],
    }


def numeric_flags(s, words):
    rc, out, _ = s.run(list(words) + ["--help"])
    flags = []
    for m in re.finditer(r"^\s+(?:-\w,)?(--[\w-]+)(?:,[^ ]*)?\s+(INT|UINT|FLOAT)\b", out, re.M):
        flags.append((m.group(1), m.group(2)))
    return flags


BAD = {"INT": ["", "nan", "abc", "99999999999999999999", "1.5", "0x10"],
       "UINT": ["", "nan", "abc", "-1", "99999999999999999999", "18446744073709551616", "1.5"],
       "FLOAT": ["", "nan", "-nan", "abc", "1,5"]}
# Sizes that allocate: refused or out of memory with a clear line, never a crash or a hang.
HUGE = {("train", "cql"): ["--batch", "--cql-n-actions"], ("train", "dt"): ["--embed", "--heads",
        "--context", "--batch"], ("pretrain", "gpt"): ["--embed", "--batch", "--heads", "--layers"],
        ("pretrain", "cql"): ["--batch", "--states", "--actions"],
        ("generate", "tokens"): ["--states", "--order", "--streams", "--length"],
        ("generate", "transitions"): ["--states", "--actions", "--length"]}


def flags(s, pool):
    jobs = []
    for words, base in leaf_commands(s).items():
        found = numeric_flags(s, words)
        for k, (flag, typ) in enumerate(found):
            for value in [BAD[typ][k % len(BAD[typ])]] if s.quick else BAD[typ]:
                jobs.append(pool.submit(flag_case, s, words, base, flag, value, (2,)))
        for flag in HUGE.get(words, []):
            for value in ("9223372036854775807", "4294967296"):
                jobs.append(pool.submit(flag_case, s, words, base, flag, value, (1, 2)))
    for j in jobs:
        j.result()


def flag_case(s, words, base, flag, value, allowed):
    d = s.fresh("flags")
    args = list(words) + [a.replace("{d}", d) for a in base]
    if flag in args:  # replace the base's value
        i = args.index(flag)
        args[i + 1] = value
    else:
        args += [flag, value]
    rc, _, err = s.case("flags/%s %s '%s'" % (" ".join(words), flag, value), args, allowed, [d],
                        timeout=120)
    if rc == 2 and allowed == (2,) and flag not in err:
        s.record("flags/%s %s" % (" ".join(words), flag), "wrong exit codes",
                 "the message does not name the flag: " + err.strip())
    shutil.rmtree(d, ignore_errors=True)


# ---------------------------------------------------------------- resume

def rows_without_seconds(path):
    with open(path) as f:
        lines = f.read().splitlines()
    return [",".join(c for i, c in enumerate(l.split(",")) if i != 1) for l in lines]


def resume(s, base, rng):
    runs = {
        "train dt": lambda out: ["train", "dt", "--dataset", base + "/d4rl.h5", "--env",
                                 "pendulum", "--updates", "40", "--eval-every", "8",
                                 "--eval-episodes", "1", "--batch", "8", "--embed", "16",
                                 "--layers", "1", "--out", out],
        "train cql": lambda out: cql_args(base + "/d4rl.h5", out, 60)[:6] + [
            "--updates", "60", "--eval-every", "10", "--eval-episodes", "1", "--batch", "32",
            "--hidden", "32,32",
            "--threads", "1", "--out", out],
        "pretrain gpt": lambda out: ["pretrain", "gpt", "--data", base + "/tok.csv", "--batch",
                                     "8", "--embed", "16", "--layers", "1", "--updates", "60",
                                     "--log-every", "5", "--checkpoint-every", "10", "--out", out],
        "pretrain cql": lambda out: ["pretrain", "cql", "--data", base + "/tr.csv", "--obs-dim",
                                     "4", "--act-dim", "2", "--updates", "400", "--log-every",
                                     "50", "--batch", "32", "--hidden", "32,32", "--threads", "1",
                                     "--out", out],
    }
    tries = 1 if s.quick else 3
    for name, make in runs.items():
        d = s.fresh("resume")
        t0 = time.time()
        s.case(name + "/reference", make(d + "/ref"), (0,), [d + "/ref"])
        took = time.time() - t0
        want = rows_without_seconds(d + "/ref/progress.csv")
        for k in range(tries):
            out = d + "/kill%d" % k
            args = [s.bin, "--quiet"] + make(out)
            p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(rng.uniform(0.0, max(0.05, took * 0.8)))
            p.send_signal(signal.SIGKILL)
            p.wait()
            rc, _, err = s.case(name + "/resume%d" % k, make(out) + ["--resume"], (0,), [out])
            if rc == 0:
                got = rows_without_seconds(out + "/progress.csv")
                s.expect(name + "/resume%d/same rows" % k, got == want,
                         "rows after kill + resume differ:\n%s\nvs\n%s" % (got, want))
        # --resume where there is progress but no checkpoint: refused, nothing touched.
        broken = d + "/broken"
        os.makedirs(broken)
        shutil.copyfile(d + "/ref/progress.csv", broken + "/progress.csv")
        shutil.copyfile(d + "/ref/config.json", broken + "/config.json")
        with open(broken + "/checkpoint.h5.tmp-abcdef", "w") as f:
            f.write("partial")
        before = digest(broken + "/progress.csv")
        s.case(name + "/resume without checkpoint", make(broken) + ["--resume"], (2,), [])
        s.expect(name + "/progress intact", digest(broken + "/progress.csv") == before,
                 "progress.csv changed by a refused --resume")
        shutil.rmtree(d, ignore_errors=True)


# ---------------------------------------------------------------- disk full

def disk_full(s, base):
    mnt = os.path.join(s.work, "full")
    os.makedirs(mnt)
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=96k", "tmpfs", mnt],
                       capture_output=True)
    if p.returncode != 0:
        print("robustness: disk-full cases skipped (cannot mount a tmpfs: %s)" %
              p.stderr.decode().strip())
        return
    try:
        cases = [
            ["generate", "tokens", "--scheme", "iid", "--states", "50", "--length", "100",
             "--sequences", "2000", "--out", mnt + "/x.h5"],
            ["generate", "tokens", "--scheme", "iid", "--states", "50", "--length", "100",
             "--sequences", "2000", "--out", mnt + "/x.csv"],
            ["generate", "transitions", "--scheme", "iid", "--states", "5", "--actions", "5",
             "--trajectories", "100", "--length", "100", "--state-dim", "4", "--action-dim", "2",
             "--out", mnt + "/t.h5"],
            ["collect", "--env", "pendulum", "--kind", "random", "--transitions", "4000",
             "--out", mnt + "/c.h5"],
            ["dataset", "convert", base + "/d4rl.h5", mnt + "/m"],
            ["dataset", "convert", base + "/minari", mnt + "/d.hdf5"],
            ["pretrain", "gpt", "--data", base + "/tok.csv", "--batch", "2", "--embed", "64",
             "--layers", "2", "--updates", "4", "--log-every", "2", "--out", mnt + "/p"],
            ["train", "dt", "--dataset", base + "/d4rl.h5", "--env", "pendulum", "--updates",
             "2", "--eval-every", "2", "--eval-episodes", "1", "--batch", "4", "--embed", "64",
             "--out", mnt + "/dt"],
            ["train", "cql", "--dataset", base + "/d4rl.h5", "--env", "pendulum", "--updates",
             "2", "--eval-every", "2", "--eval-episodes", "1", "--batch", "8", "--hidden",
             "64,64", "--out", mnt + "/cql"],
            ["plot", base, "--out", mnt + "/p.svg"],
        ]
        for args in cases:
            # Fill the disk but for a few kilobytes, as a real full disk would be.
            with open(mnt + "/filler", "wb") as f:
                try:
                    f.write(bytes(92 * 1024))
                except OSError:
                    pass
            watch = [mnt] + [os.path.join(mnt, x) for x in ("p", "dt", "cql", "m", "m/data")]
            s.case("disk-full/" + " ".join(args[:2]), args, (1,), watch)
            for x in os.listdir(mnt):
                x = os.path.join(mnt, x)
                shutil.rmtree(x) if os.path.isdir(x) else os.remove(x)
    finally:
        subprocess.run(["umount", mnt])


# ---------------------------------------------------------------- safety

def safety(s, base):
    d = s.fresh("safety")
    marker = d + "/X"
    # plot: a run label that would close the gnuplot string and call system().
    runs = d + "/runs/r"
    shutil.copytree(base + "/cqlrun", runs)
    with open(runs + "/cell.json", "w") as f:
        json.dump({"dataset": "pend`touch %s`" % marker,
                   "variant": "CQL' noenhanced\nsystem('touch %s')\n#" % marker, "seed": 0}, f)
    s.case("inject/plot label", ["plot", d + "/runs", "--out", d + "/a.svg",
                                 "--title", "t'\nsystem('touch %s')" % marker], (0,), [d])
    s.no_file("inject/plot label/no X", marker, "gnuplot ran the label")
    s.case("inject/plot iqm", ["plot", d + "/runs", "--iqm", "--bootstrap", "10", "--out",
                               d + "/b.svg"], (0,), [d])
    s.no_file("inject/plot iqm/no X", marker, "gnuplot ran the label")
    s.case("inject/plot --out", ["plot", d + "/runs", "--out", d + "/a';touch %s;'.svg" % marker],
           (0, 1), [d])
    s.no_file("inject/plot --out/no X", marker, "a shell ran the --out path")
    s.case("inject/analyze --plot", ["analyze", "--before", "init", "--after", runs, "--plot",
                                     d + "/c';touch %s;'.svg" % marker], (0, 1), [d],
           one_line=False)
    s.no_file("inject/analyze --plot/no X", marker, "a shell ran --plot")
    # sweep --slurm: fields refused, paths quoted.
    with open(base + "/sweep.json") as f:
        good = json.load(f)
    shutil.copyfile(base + "/d4rl.h5", d + "/d4rl.h5")
    for name, edit, allowed in [
            ("mem newline", lambda j: j["slurm"].update(mem="8G\ntouch " + marker), (2,)),
            ("partition newline", lambda j: j["slurm"].update(partition="cpu\ntouch " + marker),
             (2,)),
            ("account", lambda j: j["slurm"].update(account="a;touch " + marker), (2,)),
            ("time", lambda j: j["slurm"].update(time="1:00 $(touch %s)" % marker), (2,)),
            ("cpus", lambda j: j["slurm"].update(cpus="2; touch " + marker), (2,)),
            ("name", lambda j: j.update(name="n'\ntouch " + marker), (0,)),
            ("out $()", lambda j: j.update(out="runs_$(touch %s)" % marker), (0,)),
            ("out space", lambda j: j.update(out="runs with space"), (0,)),
            ("out quote", lambda j: j.update(out="runs'\"`x`"), (0,))]:
        j = json.loads(json.dumps(good))
        edit(j)
        f = d + "/sw.json"
        with open(f, "w") as fh:
            json.dump(j, fh)
        script = d + "/job.sbatch"
        rc, _, _ = s.case("inject/slurm " + name, ["sweep", f, "--slurm", script], allowed, [d],
                          [script])
        if rc == 0:
            check_script(s, "inject/slurm " + name, script, d)
            os.remove(script)
        s.no_file("inject/slurm %s/no X" % name, marker, "the script ran it")
    # Outputs that are inputs (also through links): refused, the input unchanged.
    shutil.copyfile(base + "/d4rl.h5", d + "/x.h5")
    os.symlink(d + "/x.h5", d + "/link.h5")
    os.link(d + "/x.h5", d + "/hard.h5")
    with open(d + "/sw.json", "w") as fh:
        json.dump(good, fh)
    for name, args, path in [
            ("convert same", ["dataset", "convert", d + "/x.h5", d + "/x.h5"], d + "/x.h5"),
            ("convert link", ["dataset", "convert", d + "/x.h5", d + "/link.h5", "--to", "d4rl"],
             d + "/x.h5"),
            ("convert hard link", ["dataset", "convert", d + "/hard.h5", d + "/x.h5"], d + "/x.h5"),
            ("convert minari onto itself", ["dataset", "convert", base + "/minari",
                                            base + "/minari", "--to", "minari"], base + "/minari"),
            ("slurm onto sweep", ["sweep", d + "/sw.json", "--slurm", d + "/sw.json"],
             d + "/sw.json"),
            ("slurm onto dataset", ["sweep", d + "/sw.json", "--slurm", d + "/d4rl.h5"],
             d + "/d4rl.h5"),
            ("collect policy onto out", ["collect", "--env", "hopper", "--kind", "random",
                                         "--transitions", "200", "--out", d + "/x.h5",
                                         "--save-policy", d + "/x.h5"],
             d + "/x.h5"),
            ("train onto dataset", cql_args(d + "/x.h5", d, 2), d + "/x.h5"),
            ("pretrain onto data", ["pretrain", "gpt", "--data", d + "/p/progress.csv",
                                    "--batch", "2", "--embed", "8", "--layers", "1", "--updates",
                                    "1", "--out", d + "/p"], None)]:
        if name == "pretrain onto data":
            os.makedirs(d + "/p")
            shutil.copyfile(base + "/tok.csv", d + "/p/progress.csv")
            path = d + "/p/progress.csv"
        if name == "train onto dataset":  # --out is the folder, the dataset config.json-named
            os.makedirs(d + "/t", exist_ok=True)
            shutil.copyfile(base + "/d4rl.h5", d + "/t/checkpoint.h5")
            args = cql_args(d + "/t/checkpoint.h5", d + "/t", 2, ["--resume"])
            path = d + "/t/checkpoint.h5"
        before = digest(path)
        s.case("same file/" + name, args, (2,), [d])
        s.expect("same file/%s/intact" % name, digest(path) == before, "the input was changed")
    # Overflows: refused with the flag and the true value in the message.
    with open(d + "/big.csv", "w") as f:
        f.write("trajectory,step,state,action,next_state\n0,0,2147483647,0,1\n0,1,1,0,0\n")
    for name, args, want in [
            ("state id", ["pretrain", "cql", "--data", d + "/big.csv", "--obs-dim", "2",
                          "--act-dim", "1", "--updates", "1", "--out", d + "/o1"],
             "got 2147483648"),
            ("cql-n-actions", cql_args(base + "/d4rl.h5", d + "/o2", 2,
                                       ["--cql-n-actions", "9223372036854775807"]),
             "--cql-n-actions"),
            ("order", ["generate", "tokens", "--scheme", "mc", "--states", "5", "--order",
                       "9223372036854775807", "--length", "4", "--sequences", "8",
                       "--out", d + "/o.csv"], "--order (got 9223372036854775807"),
            ("updates", ["pretrain", "gpt", "--data", base + "/tok.csv", "--updates",
                         "99999999999999999999", "--out", d + "/o3"], "--updates"),
            ("seed -1", ["generate", "tokens", "--scheme", "iid", "--states", "5", "--length", "4",
                         "--sequences", "8", "--seed", "-1", "--out", d + "/o.csv"], "--seed")]:
        rc, _, err = s.case("overflow/" + name, args, (2,), [d])
        s.expect("overflow/%s/message" % name, want in err, "message: " + err.strip())
    # Sweep names that escape `out` or collide: refused before any cell runs.
    for name, edit in [
            ("dataset ..", lambda j: j["datasets"][0].update(name="..")),
            ("variant ..", lambda j: j["variants"][0].update(name="..")),
            ("variant a/b", lambda j: j["variants"][0].update(name="a/b")),
            ("variant dup", lambda j: j["variants"][1].update(name="CQL")),
            ("dataset dup", lambda j: j["datasets"].append(dict(j["datasets"][0]))),
            ("seed dup", lambda j: j.update(seeds=[0, 0])),
            ("variant empty", lambda j: j["variants"][0].update(name="")),
            ("variant _pretrain", lambda j: j["datasets"][0].update(name="_pretrain")),
            ("type", lambda j: j.update(algorithm=5))]:
        j = json.loads(json.dumps(good))
        edit(j)
        j["out"] = "cells"
        with open(d + "/sw.json", "w") as fh:
            json.dump(j, fh)
        s.case("sweep names/" + name, ["sweep", d + "/sw.json", "--jobs", "1"], (2,), [d],
               [d + "/cells"])
    shutil.rmtree(d, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("synthrl")
    ap.add_argument("--quick", action="store_true", help="fewer mutants and bad values")
    ap.add_argument("--keep", action="store_true", help="keep the work folder")
    ap.add_argument("--seed", type=int, default=20)
    ap.add_argument("--only", default="", help="comma-separated parts to run")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="synthrl-robustness.")
    s = Suite(os.path.abspath(a.synthrl), work, a.quick)
    t0 = time.time()
    parts = a.only.split(",") if a.only else ["corpus", "flags", "resume", "disk-full", "safety"]
    try:
        base = make_base(s)
        rng = random.Random(a.seed)
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            if "safety" in parts:
                safety(s, base)
            if "resume" in parts:
                resume(s, base, rng)
            if "disk-full" in parts:
                disk_full(s, base)
            if "flags" in parts:
                flags(s, pool)
            if "corpus" in parts:
                corpus(s, base, pool, rng)
    finally:
        if not a.keep:
            shutil.rmtree(work, ignore_errors=True)
    for p in s.problems:
        print(p)
    c = s.counts
    print("robustness: %d cases, crashes %d, hangs %d, wrong exit codes %d, files left %d "
          "(%.0f s)" % (c["cases"], c["crashes"], c["hangs"], c["wrong exit codes"],
                        c["files left"], time.time() - t0))
    return 1 if c["crashes"] or c["hangs"] or c["wrong exit codes"] or c["files left"] else 0


if __name__ == "__main__":
    sys.exit(main())
