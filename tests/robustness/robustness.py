#!/usr/bin/env python3
"""Robustness suite of the `synthrl` program (ctest label `robustness`; contract in docs/cli.md).

    robustness.py SYNTHRL [--quick] [--keep] [--only PARTS] [--show N]

Runs, two at a time:
  corpus     mutants of every file kind the program reads (D4RL and Minari datasets, Minari
             metadata.json roots that are no object, checkpoint.h5, token and transition
             CSV/HDF5, sweep JSON, BPE vocab/merges): byte flips, truncations, garbage, edited
             numbers and JSON values, and with h5py missing keys, wrong dtypes and shapes, NaNs,
             huge claimed sizes, flips inside tensor data (which must be refused by rollout,
             resume, analyze and train cql --init: checkpoints carry checksums) and bad counters;
  flags      bad values ('', nan, -1, out of range, not a number) of every numeric flag of every
             sub-command (exit 2 naming the flag), and huge values of every size-like flag (no
             crash, no hang; a refusal names the flag or the size);
  resume     kill -9 at random moments then --resume, compared with an uninterrupted run (every
             column but seconds); --resume without a checkpoint (exit 2, progress.csv intact);
  disk-full  writes onto a small tmpfs (skipped with a message where it cannot be mounted);
  file-limit the same writes under a file-size limit (RLIMIT_FSIZE), which needs no mount;
  io         FIFOs and /dev/zero as inputs, a full stdout, the exit status of corrupt data,
             collect --save-policy that cannot save, failed plots, the runs report and plot
             leave out;
  safety     command injection through plot labels, plot --out, Slurm fields and sweep paths
             (every #SBATCH value plain, the task logs in the sweep's folder); outputs that are
             inputs; sweep names that escape or collide; overflowing sizes.
A case counts as a crash (signal, sanitizer report), a hang (timeout), a wrong exit code (also:
a failure whose message is not one line, or holds raw library text such as a JSON exception id
or std::bad_alloc), or files left behind (temporary files, or outputs of a failed command). An
error of the suite's own stops it. The last line is the report; the exit status is 1 when any
count is not 0.
"""
import argparse
import concurrent.futures
import hashlib
import json
import os
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TEXT_DATA = os.path.join(HERE, "..", "data", "text")
# Text of a library, not of the program, in an error message: nlohmann::json's exception ids,
# std::sto*, std:: and basic_string names, vector::max_size, a bare std::bad_alloc (out of
# memory must name the size flag), HDF5's error stack, std::terminate.
RAW = re.compile(r"\[json\.exception|\bsto(?:d|f|i|l|ll|ul|ull|ld)\b|\bstd::|basic_(?:string|ios)|"
                 r"max_size\(\)|bad_alloc|HDF5-DIAG|terminate called|what\(\):|out of memory$")


class Suite:
    def __init__(self, binary, work, quick, show=40):
        self.bin = binary
        self.work = work
        self.quick = quick
        self.show = show  # problems listed at the end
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
            if len(self.problems) < self.show:
                self.problems.append("%s: %s: %s" % (kind, case, detail))

    def run(self, args, timeout=60, cwd=None, env=None, stdout=None, preexec=None):
        """(exit status or 'hang', stdout, stderr) of `synthrl --quiet args`. `stdout`: a file
        to write stdout to instead of capturing it; `preexec`: run in the child before exec."""
        env = dict(env if env is not None else os.environ)
        # A sanitizer build: HDF5's own leaks are not findings, and an allocation too big to
        # make fails as in a plain build (std::bad_alloc) instead of aborting.
        if "LSAN_OPTIONS" not in env:
            env["LSAN_OPTIONS"] = "print_suppressions=0:suppressions=" + os.path.join(
                HERE, "lsan.supp")
        env["ASAN_OPTIONS"] = env.get("ASAN_OPTIONS", "") + ":allocator_may_return_null=1"
        try:
            p = subprocess.run([self.bin, "--quiet"] + args, timeout=timeout, cwd=cwd, env=env,
                               stdin=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               stdout=stdout if stdout is not None else subprocess.PIPE,
                               preexec_fn=preexec)
            return (p.returncode, (p.stdout or b"").decode(errors="replace"),
                    p.stderr.decode(errors="replace"))
        except subprocess.TimeoutExpired:
            return "hang", "", ""

    def case(self, name, args, allowed=(0, 1, 2), watch=(), absent=(), timeout=60, cwd=None,
             one_line=True, env=None, stdout=None, preexec=None):
        """Runs one case and counts it. `watch`: folders that must hold no temporary files
        afterwards; `absent`: paths that must not exist after a failure. A failure must say
        what was wrong in the program's words: on one line (unless one_line is False) and
        without raw library text (RAW)."""
        rc, out, err = self.run(args, timeout, cwd, env, stdout, preexec)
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
        elif rc != 0 and any(RAW.search(l) for l in lines):
            self.record(name, "wrong exit codes",
                        "raw library text on stderr: %s | %s" % (" ".join(args), err[-300:]))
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


def h5py_mutants(path, rng, kind, quick=False):
    """Structural mutants written with h5py: (name, bytes, must_fail). `quick`: of a few
    datasets spread over the file. An error of the suite's own (not h5py refusing an edit)
    stops the suite."""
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
        except (OSError, KeyError):  # an edit h5py refuses is no mutant
            return
        with open(tmp, "rb") as fh:
            out.append((name, fh.read(), must_fail))

    names = []
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    if quick:
        names = names[::max(1, len(names) // 6)]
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
                    return False  # no contiguous data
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
        ("checkpoint", base + "/cqlrun/checkpoint.h5", "h5", ["rollout", "resume", "analyze",
                                                              "init"]),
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
            if kind == "minari-json":  # a root that is no object: refused or reported
                mutants += [("root:" + r, r.encode(), False)
                            for r in ("[]", "3", '"x"', "null", "true", "[{}]")]
        if fmt == "h5":
            mutants += h5py_mutants(path, rng, "checkpoint" if "checkpoint" in kind else kind,
                                    s.quick)
        for m, d, must_fail in mutants:
            for c in consumers:
                if c in ("convert", "train", "resume", "dt-init") and m.startswith("bytes") and \
                        rng.random() < 0.6:
                    continue  # the slower consumers see a part of the byte mutants
                if c in ("analyze", "init") and not m.startswith("dataflip") and \
                        rng.random() < 0.7:
                    continue  # and every flip inside tensor data, but a part of the others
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
    elif c == "analyze":  # every module of the run, none of its optimisers
        must_fail = must_fail and any(":%s/" % m in what for m in (
            "qf1", "qf2", "target_qf1", "target_qf2", "policy", "log_alpha"))
    elif c == "init":  # --init --keep-optimizer: the critics and their optimiser
        must_fail = must_fail and any(":%s/" % m in what for m in ("qf1", "qf2", "qf_opt"))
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
        rc, out, _ = s.case(name, ["dataset", "info", d + "/m"], allowed, [d])
        text = data.strip(b" \t\r\n")
        if kind == "minari-json" and rc == 0 and not (text[:1] == b"{" and text[-1:] == b"}"):
            # Kept verbatim, but a text that cannot be a JSON object (its root is not {...}) is
            # reported among the problems (docs/datasets.md).
            problems = json.loads(out).get("problems", [])
            s.expect(name + "/reported", any("metadata.json" in p for p in problems),
                     "a metadata.json that is no JSON object is not reported: %s" % problems)
    elif kind == "checkpoint":
        shutil.copytree(base + "/cqlrun", d + "/run")
        os.remove(d + "/run/summary.json")  # a run to resume
        put(d + "/run/checkpoint.h5")
        if c == "rollout":
            s.case(name, ["env", "rollout", "--env", "pendulum", "--policy", d + "/run",
                          "--episodes", "1"], allowed, [d])
        elif c == "analyze":
            s.case(name, ["analyze", "--before", "init", "--after", d + "/run"], allowed, [d])
        elif c == "init":
            s.case(name, cql_args(base + "/d4rl.h5", d + "/new", 2,
                                  ["--init", d + "/run", "--keep-optimizer", "--eval-episodes",
                                   "0"]), allowed, [d, d + "/new"], [d + "/new/summary.json"])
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
                check_script(s, name, d + "/job.sbatch", d, sweep_logs(data, d))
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


def sweep_logs(data, folder):
    """The task log folder of the sweep file `data` in `folder`: <out>/slurm, or None."""
    try:
        out = json.loads(data).get("out", "runs")
    except (ValueError, AttributeError):
        return None
    if not isinstance(out, str) or not out or "\0" in out:
        return None
    return os.path.normpath(os.path.join(folder, out, "slurm"))


def check_script(s, name, script, folder, log_dir=None):
    """A written Slurm script must parse, and running it (array task 999, which the sweep
    refuses) must reach the program without running anything else. sbatch reads the #SBATCH
    lines itself, without a shell: every one must be `#SBATCH --key=value` with a plain value
    (no whitespace, '$', backquote, quote or backslash), and every line before the first
    command a comment (a newline in a field would start a command). `log_dir`: the folder the
    task logs must go to (the sweep's out/slurm, as written): named by --output, or opened by
    the script (then running it creates the task's log there)."""
    with open(script, errors="surrogateescape") as fh:
        text = fh.read()
    header = text.split("\nset -euo pipefail\n")[0].split("\n")
    output = None
    for line in header:
        if not line.startswith("#SBATCH"):
            s.expect(name + "/header", line.startswith("#"),
                     "a command among the #SBATCH lines: %r" % line)
            continue
        m = re.fullmatch(r"#SBATCH --([a-z-]+)=([^\s$`'\"\\]+)", line)
        s.expect(name + "/sbatch plain", m is not None, "#SBATCH line not plain: %r" % line)
        if m and m.group(1) == "output":
            output = m.group(2)
    s.expect(name + "/sbatch output", output is not None, "no #SBATCH --output line")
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
    if log_dir is not None and output is not None:
        ok = os.path.dirname(output) == log_dir if output != "/dev/null" else \
            os.path.isfile(os.path.join(log_dir, "1_999.log"))
        held = sorted(os.listdir(log_dir)) if os.path.isdir(log_dir) else "no folder"
        s.expect(name + "/logs", ok, "task logs not in %r (--output=%s, %s)" %
                 (log_dir, output, held))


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
# Every size-like flag of every command (`synthrl <cmd> --help`): a huge value is refused or
# runs out of memory with one clear line naming the flag or the size, never a crash or a hang
# (a flag that only caps or budgets, as --samples or --cache-mb, may take it and succeed).
# (words, extra arguments replacing the base's values, flags)
HUGE_VALUES = ("9223372036854775807", "4294967296")


def huge_cases(s):
    b = os.path.join(s.work, "base")
    return [
        (("generate", "tokens"), [], ["--states", "--length", "--sequences", "--streams",
                                      "--batch", "--target-states", "--threads", "--cache-mb"]),
        (("generate", "tokens"), ["--scheme", "mc"], ["--order"]),
        (("generate", "transitions"), [], ["--states", "--actions", "--trajectories", "--length",
                                           "--threads", "--cache-mb"]),
        (("generate", "transitions"), ["--out", "{d}/x.h5"], ["--state-dim", "--action-dim"]),
        (("env", "rollout"), [], ["--episodes"]),
        (("collect",), [], ["--transitions", "--threads", "--directions", "--top"]),
        (("pretrain", "gpt"), [], ["--batch", "--context", "--layers", "--embed", "--heads",
                                   "--inner", "--vocab", "--holdout", "--threads"]),
        (("pretrain", "gpt"), ["--data", None, "--stream", "mc", "--states", "5", "--order", "1",
                               "--context", "8"], ["--states", "--order", "--streams"]),
        (("pretrain", "cql"), [], ["--obs-dim", "--act-dim", "--states", "--actions", "--batch",
                                   "--hidden", "--threads"]),
        (("train", "dt"), [], ["--batch", "--context", "--embed", "--layers", "--heads",
                               "--eval-episodes", "--threads"]),
        (("train", "cql"), [], ["--batch", "--hidden", "--cql-n-actions", "--eval-episodes",
                                "--threads"]),
        (("analyze",), ["--dataset", b + "/d4rl.h5"], ["--samples"]),
        (("demo",), [], ["--transitions", "--seeds"]),
        (("sweep",), [], ["--jobs", "--threads"]),
        (("report",), ["--stats", True], ["--bootstrap"]),
        (("plot",), ["--iqm", True], ["--bootstrap"]),
    ]


def with_values(args, extra):
    """`args` with each flag of `extra` (flag, value, flag, value, ...) given its value there
    (appended when absent; a value None drops the flag and its value, True adds a bare flag)."""
    args = list(args)
    for i in range(0, len(extra), 2):
        flag, value = extra[i], extra[i + 1]
        if value is True:
            args.append(flag)
        elif flag in args:
            k = args.index(flag)
            if value is None:
                del args[k:k + 2]
            else:
                args[k + 1] = value
        elif value is not None:
            args += [flag, value]
    return args


def flags(s, pool):
    jobs = []
    leaves = leaf_commands(s)
    for words, base in leaves.items():
        found = numeric_flags(s, words)
        for k, (flag, typ) in enumerate(found):
            for value in [BAD[typ][k % len(BAD[typ])]] if s.quick else BAD[typ]:
                jobs.append(pool.submit(flag_case, s, words, base, flag, value, (2,)))
    for words, extra, names in huge_cases(s):
        base = with_values(leaves[words], extra)
        for flag in names:
            for value in HUGE_VALUES:
                jobs.append(pool.submit(flag_case, s, words, base, flag, value, (0, 1, 2)))
    for j in jobs:
        j.result()


def flag_case(s, words, base, flag, value, allowed):
    d = s.fresh("flags")
    args = list(words) + with_values([a.replace("{d}", d) for a in base], [flag, value])
    rc, _, err = s.case("flags/%s %s '%s'" % (" ".join(words), flag, value), args, allowed, [d],
                        timeout=120)
    if rc == 2 and allowed == (2,) and flag not in err:
        s.record("flags/%s %s" % (" ".join(words), flag), "wrong exit codes",
                 "the message does not name the flag: " + err.strip())
    if rc in (1, 2) and value in HUGE_VALUES and flag not in err and value not in err:
        s.record("flags/%s %s %s" % (" ".join(words), flag, value), "wrong exit codes",
                 "a huge size refused without naming the flag or the size: " + err.strip())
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
            s.case("disk-full/" + " ".join(args[:2]), args, (1,), watch,
                   one_line=args[0] != "plot")  # plot warns of base's runs without scores
            for x in os.listdir(mnt):
                x = os.path.join(mnt, x)
                shutil.rmtree(x) if os.path.isdir(x) else os.remove(x)
    finally:
        subprocess.run(["umount", mnt])


# ---------------------------------------------------------------- file-size limit

def file_limit(s, base):
    """A full disk wherever the suite runs: a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored)
    makes every write beyond 16 KiB fail with EFBIG, as a full disk fails it with ENOSPC. Each
    command must fail with one line naming the file, without a crash and without its output or
    a temporary file left behind."""
    d = s.fresh("file-limit")
    limit = 16 * 1024

    def preexec():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    run = ["summary.json", "checkpoint.h5"]
    cases = [
        (["collect", "--env", "pendulum", "--kind", "random", "--transitions", "4000",
          "--out", d + "/c.h5"], ["c.h5"], (1,)),
        (["generate", "tokens", "--scheme", "iid", "--states", "50", "--length", "100",
          "--sequences", "2000", "--out", d + "/x.h5"], ["x.h5"], (1,)),
        (["generate", "tokens", "--scheme", "iid", "--states", "50", "--length", "100",
          "--sequences", "2000", "--out", d + "/x.csv"], ["x.csv"], (1,)),
        (["generate", "transitions", "--scheme", "iid", "--states", "5", "--actions", "5",
          "--trajectories", "100", "--length", "100", "--state-dim", "4", "--action-dim", "2",
          "--out", d + "/t.h5"], ["t.h5"], (1,)),
        (["dataset", "convert", base + "/d4rl.h5", d + "/m"],
         ["m/data/main_data.hdf5", "m/data/metadata.json"], (1,)),
        (["dataset", "convert", base + "/minari", d + "/d.hdf5"], ["d.hdf5"], (1,)),
        (["pretrain", "gpt", "--data", base + "/tok.csv", "--batch", "2", "--embed", "64",
          "--layers", "2", "--updates", "4", "--log-every", "2", "--out", d + "/p"],
         ["p/" + f for f in run], (1,)),
        (["train", "dt", "--dataset", base + "/d4rl.h5", "--env", "pendulum", "--updates", "2",
          "--eval-every", "2", "--eval-episodes", "1", "--batch", "4", "--embed", "64",
          "--out", d + "/dt"], ["dt/" + f for f in run], (1,)),
        (["train", "cql", "--dataset", base + "/d4rl.h5", "--env", "pendulum", "--updates", "2",
          "--eval-every", "2", "--eval-episodes", "1", "--batch", "8", "--hidden", "64,64",
          "--threads", "1", "--out", d + "/cql"], ["cql/" + f for f in run], (1,)),
        (["pretrain", "cql", "--data", base + "/tr.csv", "--obs-dim", "2", "--act-dim", "1",
          "--updates", "2", "--batch", "4", "--hidden", "64,64", "--threads", "1",
          "--out", d + "/pc"], ["pc/" + f for f in run], (1,)),
        # gnuplot runs under the same limit; the figure may or may not fit.
        (["plot", base, "--out", d + "/fig.svg"], ["fig.svg", "fig_data"], (0, 1)),
    ]
    for args, outputs, allowed in cases:
        name = "file-limit/" + " ".join(args[:2])
        watch = [d] + [os.path.join(d, x) for x in ("p", "dt", "cql", "pc", "m", "m/data")]
        rc, _, err = s.case(name, args, allowed, watch, [os.path.join(d, o) for o in outputs],
                            preexec=preexec)
        if rc == 1:
            s.expect(name + "/names the file", d in err, "the message names no file: " + err)
        for x in os.listdir(d):
            x = os.path.join(d, x)
            shutil.rmtree(x) if os.path.isdir(x) else os.remove(x)
    shutil.rmtree(d, ignore_errors=True)


# ---------------------------------------------------------------- inputs and outputs

def inputs_outputs(s, base):
    """Inputs that are no regular files, a full stdout, the exit status of corrupt data, outputs
    of a command that refuses or fails (collect --save-policy, plot), and what report and plot
    say about the runs they leave out."""
    d = s.fresh("io")
    text = os.path.join(TEXT_DATA, "sample.txt")
    vocab, merges = os.path.join(TEXT_DATA, "vocab.json"), os.path.join(TEXT_DATA, "merges.txt")

    def gpt(data, *extra):
        return ["pretrain", "gpt", "--data", data, "--batch", "2", "--embed", "8", "--layers", "1",
                "--updates", "1", "--out", d + "/g"] + list(extra)
    # A FIFO would block its reader, /dev/zero never ends: refused at once (exit 2).
    fifo = d + "/fifo"
    os.mkfifo(fifo)
    for name, args in [
            ("fifo sweep", ["sweep", fifo, "--dry-run"]),
            ("fifo --bpe-vocab", gpt(text, "--text", "--bpe-vocab", fifo, "--bpe-merges", merges,
                                     "--context", "16")),
            ("fifo --bpe-merges", gpt(text, "--text", "--bpe-vocab", vocab, "--bpe-merges", fifo,
                                      "--context", "16")),
            ("fifo --data", gpt(fifo)),
            ("fifo dataset", ["dataset", "info", fifo]),
            ("fifo --dataset", cql_args(fifo, d + "/r", 2)),
            ("fifo --init", cql_args(base + "/d4rl.h5", d + "/r", 2, ["--init", fifo])),
            ("zero sweep", ["sweep", "/dev/zero", "--dry-run"]),
            ("zero --data", gpt("/dev/zero")),
            ("zero --data --text", gpt("/dev/zero", "--text")),
            ("zero transitions", ["pretrain", "cql", "--data", "/dev/zero", "--obs-dim", "2",
                                  "--act-dim", "1", "--updates", "1", "--out", d + "/c"]),
            ("zero dataset info", ["dataset", "info", "/dev/zero"]),
            ("zero convert", ["dataset", "convert", "/dev/zero", d + "/m"]),
            ("zero --dataset", cql_args("/dev/zero", d + "/r", 2)),
            ("zero --init", cql_args(base + "/d4rl.h5", d + "/r", 2, ["--init", "/dev/zero"])),
            ("zero dt --init", ["train", "dt", "--dataset", base + "/d4rl.h5", "--env", "pendulum",
                                "--init", "/dev/zero", "--updates", "2", "--out", d + "/r"]),
            ("fifo --policy", ["env", "rollout", "--env", "pendulum", "--episodes", "1",
                               "--policy", fifo]),
            ("zero --policy", ["env", "rollout", "--env", "pendulum", "--episodes", "1",
                               "--policy", "/dev/zero"]),
            ("zero --before", ["analyze", "--before", "/dev/zero", "--after", base + "/cqlrun"]),
            ("zero analyze --dataset", ["analyze", "--before", "init", "--after",
                                        base + "/cqlrun", "--dataset", "/dev/zero"]),
            ("zero report", ["report", "/dev/zero"])]:
        s.case("input/" + name, args, (2,), [d], [d + "/r/summary.json"], timeout=30)
    # A result that cannot be written to stdout is a failure (exit 1).
    for name, args in [("version", ["version"]), ("env list", ["env", "list"]),
                       ("report", ["report", base]),
                       ("dataset info", ["dataset", "info", base + "/d4rl.h5"]),
                       ("generate", ["generate", "tokens", "--scheme", "iid", "--states", "5",
                                     "--length", "4", "--sequences", "8", "--out", d + "/t.csv"])]:
        with open("/dev/full", "w") as full:  # (report warns of base's pre-training runs)
            s.case("stdout full/" + name, args, (1,), [d], stdout=full, one_line=name != "report")
    # Corrupt data is a runtime failure: exit 1 (docs/cli.md, README "Errors").
    with open(base + "/d4rl.h5", "rb") as f:
        h5 = f.read()
    with open(d + "/trunc.h5", "wb") as f:
        f.write(h5[:len(h5) // 2])
    with open(d + "/garbage.h5", "wb") as f:
        f.write(bytes(random.Random(1).randrange(256) for _ in range(4096)))
    shutil.copytree(base + "/cqlrun", d + "/badrun")
    with open(base + "/cqlrun/checkpoint.h5", "rb") as f:
        ck = f.read()
    with open(d + "/badrun/checkpoint.h5", "wb") as f:
        f.write(ck[:len(ck) // 2])
    with open(d + "/bad.csv", "w") as f:
        f.write("1,2,3\n4,x,6\n")
    for name, args in [("dataset info truncated", ["dataset", "info", d + "/trunc.h5"]),
                       ("dataset info not HDF5", ["dataset", "info", d + "/garbage.h5"]),
                       ("train truncated", cql_args(d + "/trunc.h5", d + "/r", 2)),
                       ("convert truncated", ["dataset", "convert", d + "/trunc.h5", d + "/m"]),
                       ("rollout checkpoint", ["env", "rollout", "--env", "pendulum",
                                               "--episodes", "1", "--policy", d + "/badrun"]),
                       ("--init checkpoint", cql_args(base + "/d4rl.h5", d + "/r", 2,
                                                      ["--init", d + "/badrun"])),
                       ("tokens csv", gpt(d + "/bad.csv"))]:
        s.case("corrupt data/" + name, args, (1,), [d], [d + "/r/summary.json", d + "/m"],
               one_line=name not in ("dataset info truncated", "dataset info not HDF5"))
    # collect --save-policy that cannot be saved: refused before anything is written.
    out = d + "/c.h5"
    for name, extra in [("random kind", ["--kind", "random", "--save-policy", d + "/p.txt"]),
                        ("folder missing", ["--kind", "medium", "--save-policy",
                                            d + "/no/p.txt"]),
                        ("a folder", ["--kind", "medium", "--save-policy", d]),
                        ("out folder missing", ["--kind", "medium", "--out", d + "/no/c.h5",
                                                "--save-policy", d + "/p.txt"])]:
        s.case("collect --save-policy/" + name, ["collect", "--env", "hopper", "--transitions",
                                                 "200", "--max-iterations", "1",
                                                 "--max-seconds", "5", "--out", out] + extra,
               (2,), [d], [out, d + "/p.txt", d + "/no"])
    # A failed plot leaves no image, no temporary image and no data folder.
    runs = d + "/runs"
    shutil.copytree(base + "/cqlrun", runs + "/r")
    s.case("plot failed/no gnuplot", ["plot", runs, "--out", d + "/a.svg"], (1,), [d],
           [d + "/a.svg", d + "/a_data"], env=dict(os.environ, PATH="/nonexistent"))
    s.case("plot failed/iqm no gnuplot", ["plot", runs, "--iqm", "--bootstrap", "10", "--out",
                                          d + "/b.png"], (1,), [d],
           [d + "/b.png", d + "/b_data"], env=dict(os.environ, PATH="/nonexistent"))
    os.makedirs(d + "/c.svg")  # the image cannot take the place of a folder
    s.case("plot failed/out is a folder", ["plot", runs, "--out", d + "/c.svg"], (1, 2), [d],
           [d + "/c_data"])
    s.case("plot failed/analyze --plot", ["analyze", "--before", "init", "--after", runs + "/r",
                                          "--plot", d + "/e.svg"], (1,), [d],
           [d + "/e.svg", d + "/e_data"], env=dict(os.environ, PATH="/nonexistent"))
    # report and plot say which runs they leave out, on stderr (also with --quiet).
    notes = d + "/notes"
    for r in ("good", "textfinal", "empty", "nan"):
        shutil.copytree(base + "/cqlrun", notes + "/" + r)
    with open(notes + "/textfinal/summary.json") as f:
        j = json.load(f)
    j["final"] = "n/a"
    with open(notes + "/textfinal/summary.json", "w") as f:
        json.dump(j, f)
    open(notes + "/empty/progress.csv", "w").close()
    with open(notes + "/nan/progress.csv") as f:
        rows = f.read().splitlines()
    rows[1] = ",".join(rows[1].split(",")[:-1] + ["nan"])  # normalized_score is the last column
    with open(notes + "/nan/progress.csv", "w") as f:
        f.write("\n".join(rows) + "\n")
    rc, _, err = s.case("notes/report", ["report", notes], (0,), [notes])
    s.expect("notes/report/left out", re.search(r"left out 1 run.*textfinal", err) is not None,
             "report does not say it left out the run with a non-numeric final: %r" % err)
    rc, _, err = s.case("notes/report none", ["report", notes + "/textfinal"], (1,), [notes],
                        one_line=False)
    s.expect("notes/report none/left out", "left out 1 run" in err,
             "report does not say it left out the run: %r" % err)
    rc, _, err = s.case("notes/plot", ["plot", notes, "--out", d + "/n.svg"], (0,), [d, notes])
    s.expect("notes/plot/left out", re.search(r"\b1 run\(s\) without rows", err) is not None and
             re.search(r"\b1 run\(s\) with NaN", err) is not None,
             "plot does not count the empty and the NaN run: %r" % err)
    rc, _, err = s.case("notes/plot only empty", ["plot", notes + "/empty", "--out", d + "/o.svg"],
                        (1,), [d], [d + "/o.svg", d + "/o_data"], one_line=False)
    s.expect("notes/plot only empty/says", "left out" in err and "no progress.csv" in err,
             "plot of an empty run: %r" % err)
    shutil.rmtree(d, ignore_errors=True)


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
            check_script(s, "inject/slurm " + name, script, d,
                         os.path.normpath(os.path.join(d, j["out"], "slurm")))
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
    ap.add_argument("--only", default="", help="comma-separated parts to run: corpus, flags, "
                    "resume, disk-full, file-limit, io, safety")
    ap.add_argument("--show", type=int, default=40, help="problems listed (default 40)")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="synthrl-robustness.")
    s = Suite(os.path.abspath(a.synthrl), work, a.quick, a.show)
    t0 = time.time()
    parts = a.only.split(",") if a.only else ["corpus", "flags", "resume", "disk-full",
                                               "file-limit", "io", "safety"]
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
            if "file-limit" in parts:
                file_limit(s, base)
            if "io" in parts:
                inputs_outputs(s, base)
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
