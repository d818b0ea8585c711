#!/usr/bin/env python3
"""Markov-chain tokens per second from Python against the C++ loop, in the same run.

    PYTHONPATH=build/release/python python3 benchmarks/python_tokens.py [--fast]
        [--iterations 20] [--repetitions 5] [--bench build/release/benchmarks/bench_synthetic]

C++: synthrl.time_markov_chain runs bench_synthetic's BM_MarkovChain loop (generate_iteration
into one buffer) inside the module; with --bench the Google Benchmark program is timed as well.
Python: generate_iteration(i) (a new array per batch), next(256) (a new array per batch) and
next(out=buf) (one buffer) called from Python. Repetitions alternate between the paths (shared
machines drift); the medians and the ratios Python / C++ are printed as one JSON object.
"""
import argparse
import json
import statistics
import subprocess
import time

import numpy as np

import synthrl


def python_paths(cfg, fast, iterations):
    chain = synthrl.MarkovChain(cfg, fast=fast)
    t = time.perf_counter()
    for i in range(iterations):
        chain.generate_iteration(i)
    per_batch = time.perf_counter() - t
    chain = synthrl.MarkovChain(cfg, fast=fast)
    t = time.perf_counter()
    for _ in range(iterations):
        chain.next(cfg.batch)
    new_arrays = time.perf_counter() - t
    chain = synthrl.MarkovChain(cfg, fast=fast)
    buf = np.empty((cfg.batch, cfg.length), dtype=np.int32)
    t = time.perf_counter()
    for _ in range(iterations):
        chain.next(out=buf)
    in_place = time.perf_counter() - t
    return {"python_generate_iteration": per_batch, "python_next": new_arrays,
            "python_next_out": in_place}


def bench_binary(path, fast):
    name = "BM_MarkovChain_" + ("Fast" if fast else "Exact") + "/100/1/1/"
    out = subprocess.run([path, f"--benchmark_filter=^{name}", "--benchmark_format=json",
                          "--benchmark_min_time=1"], capture_output=True, text=True, check=True)
    runs = json.loads(out.stdout)["benchmarks"]
    return runs[0]["tokens/s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true",
                    help="FastSampling instead of the reference bits")
    ap.add_argument("--iterations", type=int, default=20, help="batches of 256 x 1024 per timing")
    ap.add_argument("--repetitions", type=int, default=5)
    ap.add_argument("--bench", help="path of bench_synthetic (optional)")
    a = ap.parse_args()
    cfg = synthrl.MarkovChainConfig(states=100, order=1, threads=1)  # the paper's chain
    tokens = a.iterations * cfg.batch * cfg.length
    times = {}
    for _ in range(a.repetitions):
        times.setdefault("cpp_loop", []).append(
            synthrl.time_markov_chain(cfg, fast=a.fast, iterations=a.iterations))
        for k, v in python_paths(cfg, a.fast, a.iterations).items():
            times.setdefault(k, []).append(v)
    rate = {k: tokens / statistics.median(v) for k, v in times.items()}
    out = {"sampling": "fast" if a.fast else "exact", "tokens_per_timing": tokens,
           "tokens_per_second": rate}
    if a.bench:
        rate["cpp_bench_synthetic"] = bench_binary(a.bench, a.fast)
    out["ratio_python_over_cpp"] = {k: rate[k] / rate["cpp_loop"] for k in rate
                                    if k.startswith("python")}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
