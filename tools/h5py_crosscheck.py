#!/usr/bin/python3
"""Cross-check synthrl's HDF5 dataset I/O against h5py + numpy (an independent reader/writer).

usage: h5py_crosscheck.py SYNTHRL_PROGRAM CROSSCHECK_DUMP WORKDIR
       h5py_crosscheck.py --fixtures OUTDIR      (writes the committed tests/data/datasets files)

1. h5py writes D4RL-layout files the way D4RL's generation scripts do (float32 + gzip + bool
   enums + fixed-length metadata strings + policy weights; a float64 "replay" file with (N, 1)
   rewards and no next_observations; a file without timeouts) and a Minari dataset directory
   (episode_{i} groups with track_order, attributes, infos, metadata.json).
2. `crosscheck_dump` loads each with synthrl and writes what synthrl derived; this script
   compares it with a numpy oracle: float32 arrays bit-exact, d4rl.qlearning_dataset indices and
   done flags, episode split, DT's discount_cumsum return-to-go and state mean/std.
3. `synthrl dataset convert` writes Minari and D4RL files that h5py reads back and compares;
   `synthrl dataset info` must report the oracle's counts.
4. `synthrl collect` files (Pendulum random/medium/medium-expert, Hopper ARS medium when the
   build has MuJoCo) carry D4RL's infos/* and metadata/* keys with D4RL's dtypes; numpy recomputes
   infos/action_log_probs from the behaviour definition (scripted Pendulum expert mean, ε-uniform
   mix, clipped Gaussian) or from the stored metadata/policy layer (ARS).
Exit status 0 when everything matches; every mismatch is printed.
"""
import json
import math
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

FAILS = []
CHECKS = [0]


def check(ok, what):
    CHECKS[0] += 1
    if not ok:
        FAILS.append(what)
        print("FAIL:", what)


def same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    ok = a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)
    check(ok, f"{what}: synthrl {a.dtype}{a.shape} != oracle {b.dtype}{b.shape}"
              + ("" if a.shape != b.shape or a.dtype != b.dtype else f" (max diff {np.max(np.abs(a.astype(np.float64) - b.astype(np.float64))) if a.size else 0})"))


# ---------------------------------------------------------------- oracle (D4RL / DT semantics)
def qlearning(terminals, timeouts):
    """d4rl.qlearning_dataset(terminate_on_end=False): indices i kept and their done flags."""
    rows, done = [], []
    for i in range(len(terminals) - 1):
        if timeouts[i]:
            continue
        rows.append(i)
        done.append(bool(terminals[i]))
    return np.array(rows, np.int64), np.array(done, bool)


def episodes(terminals, timeouts):
    starts, lengths, s = [], [], 0
    n = len(terminals)
    for i in range(n):
        if terminals[i] or timeouts[i] or i == n - 1:
            starts.append(s)
            lengths.append(i + 1 - s)
            s = i + 1
    return np.array(starts, np.int64), np.array(lengths, np.int64)


def discount_cumsum(x, gamma):
    """decision-transformer's discount_cumsum (numpy, float32 in -> float32 out)."""
    d = np.zeros_like(x)
    d[-1] = x[-1]
    for t in reversed(range(x.shape[0] - 1)):
        d[t] = x[t] + gamma * d[t + 1]
    return d


def oracle(obs, rew, terminals, timeouts):
    obs = obs.astype(np.float32)
    rew = rew.astype(np.float32).reshape(-1)
    starts, lengths = episodes(terminals, timeouts)
    rtg = np.concatenate([discount_cumsum(rew[s:s + l], 1.0) for s, l in zip(starts, lengths)])
    rtg99 = np.concatenate([discount_cumsum(rew[s:s + l], 0.99) for s, l in zip(starts, lengths)])
    complete = [(s, l) for s, l in zip(starts, lengths) if terminals[s + l - 1] or timeouts[s + l - 1]]
    states = np.concatenate([obs[s:s + l] for s, l in complete], axis=0)  # DT's trajectories
    return dict(
        ep_start=starts, ep_length=lengths,
        ep_return=np.array([np.sum(rew[s:s + l].astype(np.float64)) for s, l in zip(starts, lengths)]),
        rtg=rtg, rtg_099=rtg99,
        obs_mean=np.mean(obs, axis=0), obs_std=np.std(obs, axis=0) + 1e-6,
        obs_mean_complete=np.mean(states, axis=0), obs_std_complete=np.std(states, axis=0) + 1e-6)


def compare_dump(dump_bin, src, expect, work, name):
    """expect: dict with observations, actions, rewards, terminals, timeouts[, next_observations, extras]."""
    out = os.path.join(work, name + ".dump.h5")
    r = subprocess.run([dump_bin, src, out], capture_output=True, text=True)
    check(r.returncode == 0, f"{name}: crosscheck_dump failed: {r.stderr.strip()}")
    if r.returncode != 0:
        return
    with h5py.File(out, "r") as f:
        same(f["observations"][:], expect["observations"].astype(np.float32), f"{name} observations")
        same(f["actions"][:], expect["actions"].astype(np.float32).reshape(len(expect["rewards"]), -1), f"{name} actions")
        same(f["rewards"][:], expect["rewards"].astype(np.float32).reshape(-1), f"{name} rewards")
        same(f["terminals"][:], expect["terminals"].astype(bool), f"{name} terminals")
        same(f["timeouts"][:], expect["timeouts"].astype(bool), f"{name} timeouts")
        if "next_observations" in expect:
            same(f["next_observations"][:], expect["next_observations"].astype(np.float32), f"{name} next_observations")
        else:
            check("next_observations" not in f, f"{name}: unexpected next_observations")
        rows, done = qlearning(expect["terminals"], expect["timeouts"])
        same(f["q_rows"][:], rows, f"{name} qlearning indices")
        same(f["q_done"][:], done, f"{name} qlearning done")
        o = oracle(expect["observations"], expect["rewards"], expect["terminals"], expect["timeouts"])
        for k in ("ep_start", "ep_length", "rtg", "rtg_099", "obs_mean", "obs_std", "obs_mean_complete", "obs_std_complete"):
            same(f[k][:], o[k], f"{name} {k}")
        check(np.allclose(f["ep_return"][:], o["ep_return"], rtol=1e-12, atol=1e-9), f"{name} episode returns")
        for key, val in expect.get("extras", {}).items():
            path = "extras/" + key
            check(path in f, f"{name}: extra {key} missing")
            if path not in f:
                continue
            got = f[path][()]
            if isinstance(val, bytes):
                check(got == val, f"{name}: extra {key} = {got!r}, expected {val!r}")
            else:
                same(got, np.asarray(val), f"{name} extra {key}")


# ---------------------------------------------------------------- h5py writers (the ecosystem)
def make_flags(n, rng, max_path):
    """collect_data.py: timeout at t == max_path, terminal on env done; last episode cut."""
    terminals, timeouts = np.zeros(n, bool), np.zeros(n, bool)
    t = 0
    for i in range(n):
        t += 1
        if t == max_path:
            timeouts[i] = True
            t = 0
        elif rng.random() < 0.01:
            terminals[i] = True
            t = 0
    if terminals[-1] or timeouts[-1]:
        terminals[-1] = timeouts[-1] = False  # unterminated tail, like hopper-random-v2
    return terminals, timeouts


def write_d4rl_like(path, rng, n=3000, obs_dim=11, act_dim=3, dtype=np.float32, next_obs=True,
                    with_timeouts=True, rewards_2d=False, metadata=True, flags=None):
    e = {}
    e["observations"] = rng.normal(size=(n, obs_dim)).astype(dtype)
    e["actions"] = rng.uniform(-1, 1, size=(n, act_dim)).astype(dtype)
    e["rewards"] = rng.normal(1.0, 2.0, size=(n, 1) if rewards_2d else (n,)).astype(dtype)
    e["terminals"], e["timeouts"] = flags if flags is not None else make_flags(n, rng, 1000)
    if next_obs:
        nxt = np.roll(e["observations"], -1, axis=0).copy()
        nxt[-1] = rng.normal(size=obs_dim)
        e["next_observations"] = nxt
    extras = {}
    with h5py.File(path, "w") as f:
        for k in ("observations", "actions", "rewards", "terminals", "next_observations"):
            if k in e:
                f.create_dataset(k, data=e[k], compression="gzip")
        if with_timeouts:
            f.create_dataset("timeouts", data=e["timeouts"], compression="gzip")
        extras["infos/qpos"] = rng.normal(size=(n, 6)).astype(np.float32)
        extras["infos/action_log_probs"] = rng.normal(size=(n,)).astype(np.float64)
        for k, v in extras.items():
            f.create_dataset(k, data=v, compression="gzip")
        if metadata:
            f["metadata/algorithm"] = np.string_("SAC")
            f["metadata/iteration"] = np.array(42, dtype=np.int32)
            f["metadata/policy/nonlinearity"] = np.string_("relu")
            f["metadata/policy/fc0/weight"] = rng.normal(size=(256, obs_dim)).astype(np.float32)
            f["metadata/policy/fc0/bias"] = rng.normal(size=(256,)).astype(np.float32)
            extras["metadata/algorithm"] = b"SAC"
            extras["metadata/iteration"] = np.array(42, dtype=np.int32)
            extras["metadata/policy/nonlinearity"] = b"relu"
            extras["metadata/policy/fc0/weight"] = f["metadata/policy/fc0/weight"][:]
            extras["metadata/policy/fc0/bias"] = f["metadata/policy/fc0/bias"][:]
    if not with_timeouts:
        e["timeouts"] = np.zeros(n, bool)  # synthrl without max_episode_steps: no timeouts
    e["extras"] = extras
    return e


def write_minari_like(root, rng, episodes=7, obs_dim=4, act_dim=2):
    """Minari's HDF5 storage: episode_{i} groups (track_order), attributes, infos, metadata.json."""
    data = os.path.join(root, "data")
    os.makedirs(data, exist_ok=True)
    flat = {k: [] for k in ("observations", "next_observations", "actions", "rewards", "terminals", "timeouts")}
    infos = []
    with h5py.File(os.path.join(data, "main_data.hdf5"), "w", track_order=True) as f:
        for i in range(episodes):
            t = int(rng.integers(3, 40))
            obs = rng.normal(size=(t + 1, obs_dim)).astype(np.float32)
            act = rng.uniform(-1, 1, size=(t, act_dim)).astype(np.float32)
            rew = rng.normal(size=(t,)).astype(np.float64)  # Minari stores float64 rewards
            term, trunc = np.zeros(t, bool), np.zeros(t, bool)
            if i == episodes - 1:
                pass  # last episode: neither flag (collection stopped)
            elif i % 2:
                term[-1] = True
            else:
                trunc[-1] = True
            g = f.create_group(f"episode_{i}", track_order=True)
            g.create_dataset("observations", data=obs, maxshape=(None, obs_dim), chunks=True)
            g.create_dataset("actions", data=act, maxshape=(None, act_dim), chunks=True)
            g.create_dataset("rewards", data=rew, maxshape=(None,), chunks=True)
            g.create_dataset("terminations", data=term, maxshape=(None,), chunks=True)
            g.create_dataset("truncations", data=trunc, maxshape=(None,), chunks=True)
            info = rng.normal(size=(t + 1, 3)).astype(np.float32)
            g.create_dataset("infos/success", data=info)
            g.attrs["id"] = i
            g.attrs["total_steps"] = t
            g.attrs["seed"] = 100 + i
            g.attrs["rewards_sum"] = float(rew.sum())
            flat["observations"].append(obs[:-1])
            flat["next_observations"].append(obs[1:])
            flat["actions"].append(act)
            flat["rewards"].append(rew)
            flat["terminals"].append(term)
            flat["timeouts"].append(trunc)
            infos.append(info[:-1])
    meta = {"dataset_id": "test/minari-v0", "total_episodes": episodes, "data_format": "hdf5",
            "minari_version": "0.5.1", "author": ["x"]}
    text = json.dumps(meta)
    with open(os.path.join(data, "metadata.json"), "w") as fh:
        fh.write(text)
    e = {k: np.concatenate(v) for k, v in flat.items()}
    e["extras"] = {"infos/success": np.concatenate(infos), "metadata/minari_json": text.encode()}
    return e


# ---------------------------------------------------------------- synthrl writes, h5py reads
def run(prog, *args):
    r = subprocess.run([prog, *args], capture_output=True, text=True)
    check(r.returncode == 0, f"synthrl {' '.join(args)} exited {r.returncode}: {r.stderr.strip()}")
    return json.loads(r.stdout) if r.returncode == 0 and r.stdout.strip() else {}


def check_minari_written(dirpath, e, name):
    """A Minari directory written by synthrl from D4RL-layout data `e`."""
    with open(os.path.join(dirpath, "data", "metadata.json")) as fh:
        meta = json.load(fh)  # Python's json accepts -Infinity like Minari's space serialisation
    starts, lengths = episodes(e["terminals"], e["timeouts"])
    check(meta["total_episodes"] == len(starts), f"{name}: metadata total_episodes {meta['total_episodes']}")
    check(meta["total_steps"] == len(e["rewards"]), f"{name}: metadata total_steps")
    check(meta["observation_space"]["shape"] == [e["observations"].shape[1]], f"{name}: observation_space shape")
    with h5py.File(os.path.join(dirpath, "data", "main_data.hdf5"), "r") as f:
        check(len([k for k in f if k.startswith("episode_")]) == len(starts), f"{name}: episode groups")
        for i, (s, l) in enumerate(zip(starts, lengths)):
            g = f[f"episode_{i}"]
            obs = e["observations"][s:s + l].astype(np.float32)
            final = e["next_observations"][s + l - 1] if "next_observations" in e else e["observations"][s + l - 1]
            same(g["observations"][:], np.vstack([obs, final[None].astype(np.float32)]), f"{name} episode_{i}/observations")
            same(g["actions"][:], e["actions"][s:s + l].astype(np.float32), f"{name} episode_{i}/actions")
            same(g["rewards"][:], e["rewards"].reshape(-1)[s:s + l].astype(np.float32), f"{name} episode_{i}/rewards")
            same(g["terminations"][:], e["terminals"][s:s + l], f"{name} episode_{i}/terminations")
            same(g["truncations"][:], e["timeouts"][s:s + l], f"{name} episode_{i}/truncations")
            check(g.attrs["id"] == i and g.attrs["total_steps"] == l, f"{name} episode_{i} attributes")
            check(abs(g.attrs["rewards_sum"] - float(np.sum(e["rewards"].reshape(-1)[s:s + l].astype(np.float32).astype(np.float64)))) < 1e-9,
                  f"{name} episode_{i} rewards_sum")
            if "infos/qpos" in e.get("extras", {}):
                same(g["infos/qpos"][:], e["extras"]["infos/qpos"][s:s + l], f"{name} episode_{i}/infos/qpos")


def check_d4rl_written(path, e, name, extras=True):
    with h5py.File(path, "r") as f:
        for k in ("observations", "actions", "next_observations"):
            if k in e:
                same(f[k][:], e[k].astype(np.float32), f"{name} {k}")
                check(f[k].compression == "gzip", f"{name} {k} is not gzip-compressed")
        same(f["rewards"][:], e["rewards"].astype(np.float32).reshape(-1), f"{name} rewards")
        same(f["terminals"][:], e["terminals"], f"{name} terminals (h5py bool)")
        same(f["timeouts"][:], e["timeouts"], f"{name} timeouts (h5py bool)")
        if extras:
            for key, val in e.get("extras", {}).items():
                check(key in f, f"{name}: key {key} missing")
                if key in f:
                    got = f[key][()]
                    if isinstance(val, bytes):
                        check(got == val, f"{name} {key} = {got!r}")
                    else:
                        same(got, np.asarray(val), f"{name} {key}")


# ---------------------------------------------------------------- synthrl collect (D4RL keys)
def log_clipped_gaussian(a, m, sigma, lo, hi):
    """Per-dimension log density of clip(m + sigma xi, lo, hi) w.r.t. Lebesgue + bound atoms."""
    a, m = np.asarray(a, np.float64), np.asarray(m, np.float64)
    out = np.empty_like(a)
    for idx in np.ndindex(a.shape):
        x, mu = a[idx], m[idx]
        l, h = np.broadcast_to(lo, a.shape)[idx], np.broadcast_to(hi, a.shape)[idx]
        if x <= l:
            out[idx] = math.log(0.5 * math.erfc((mu - l) / (sigma * math.sqrt(2))))
        elif x >= h:
            out[idx] = math.log(0.5 * math.erfc((h - mu) / (sigma * math.sqrt(2))))
        else:
            out[idx] = -0.5 * ((x - mu) / sigma) ** 2 - math.log(sigma * math.sqrt(2 * math.pi))
    return out


def pendulum_expert(obs):
    """env/pendulum.hpp's PendulumExpert without noise (energy pumping, PD near the top)."""
    th = np.arctan2(obs[:, 1], obs[:, 0])
    thdot = obs[:, 2]
    top = 3.0 * 10.0 / 2.0
    e = 0.5 * thdot * thdot + top * obs[:, 0]
    u = np.where(obs[:, 0] > 0.8, -(10.0 * th + 3.0 * thdot), (top - e) * np.where(thdot >= 0, 1.0, -1.0))
    return np.clip(u, -2.0, 2.0)


def check_step_infos(f, n, nq, nv, name):
    for key, shape in (("infos/qpos", (n, nq)), ("infos/qvel", (n, nv)), ("infos/action_log_probs", (n,))):
        check(key in f and f[key].shape == shape and f[key].dtype == np.float32,
              f"{name}: {key} {f[key].dtype}{f[key].shape if key in f else ''} != float32{shape}" if key in f else f"{name}: {key} missing")


def check_collected(prog, work):
    sigma = 0.2
    p = os.path.join(work, "pendulum_medium.hdf5")
    run(prog, "collect", "--env", "pendulum", "--kind", "medium", "--transitions", "600",
        "--action-noise", str(sigma), "--seed", "4", "--out", p)
    with h5py.File(p, "r") as f:
        check_step_infos(f, 600, 1, 1, "collect pendulum medium")
        check(f["metadata/algorithm"][()] == b"scripted", "collect pendulum medium: metadata/algorithm")
        check(f["metadata/iteration"].dtype == np.int32 and f["metadata/iteration"].shape == (),
              "collect pendulum medium: metadata/iteration is a scalar int32")
        check(f["metadata/policy/output_distribution"][()] == b"epsilon_uniform_clipped_gaussian",
              "collect pendulum medium: output_distribution")
        eps = float(f["metadata/policy/epsilon"][()])
        check(float(f["metadata/policy/action_std"][()]) == sigma, "collect pendulum medium: action_std")
        obs, act = f["observations"][:].astype(np.float64), f["actions"][:, 0].astype(np.float64)
        m = pendulum_expert(obs)
        gauss = np.exp(log_clipped_gaussian(act, m, sigma, -2.0, 2.0))
        uni = np.where((act <= -2.0) | (act >= 2.0), 0.0, 0.25)
        want = np.log(eps * uni + (1 - eps) * gauss)
        got = f["infos/action_log_probs"][:].astype(np.float64)
        err = float(np.max(np.abs(got - want)))
        check(err < 2e-4, f"collect pendulum medium: action_log_probs differ from numpy by {err}")
        # qpos is the angle of s_t: cos/sin of it are the first observation columns
        q = f["infos/qpos"][:, 0].astype(np.float64)
        check(np.max(np.abs(np.cos(q) - obs[:, 0])) < 1e-5, "collect pendulum medium: qpos vs observations")
    p = os.path.join(work, "pendulum_random.hdf5")
    run(prog, "collect", "--env", "pendulum", "--kind", "random", "--transitions", "300", "--out", p)
    with h5py.File(p, "r") as f:
        check_step_infos(f, 300, 1, 1, "collect pendulum random")
        same(f["infos/action_log_probs"][:], np.full(300, -math.log(4.0), np.float32),
             "collect pendulum random: action_log_probs = -log 4")
        check(not any(k.startswith("metadata/") and not k.startswith("metadata/synthrl")
                      for k in visit_keys(f)), "collect pendulum random: D4RL metadata present")
    p = os.path.join(work, "hopper_medium.hdf5")
    r = subprocess.run([prog, "collect", "--env", "hopper", "--kind", "medium", "--transitions", "400",
                        "--target", "60", "--max-iterations", "6", "--directions", "4", "--top", "4",
                        "--action-noise", "0.1", "--seed", "2", "--out", p], capture_output=True, text=True)
    if r.returncode != 0 and "MuJoCo" in r.stderr:
        print("h5py_crosscheck: no MuJoCo in this build; ARS collection not checked")
        return
    check(r.returncode == 0, f"synthrl collect hopper exited {r.returncode}: {r.stderr.strip()}")
    if r.returncode != 0:
        return
    with h5py.File(p, "r") as f:
        check_step_infos(f, 400, 6, 6, "collect hopper medium")
        check(f["metadata/algorithm"][()] == b"ARS", "collect hopper medium: metadata/algorithm")
        check(f["metadata/policy/nonlinearity"][()] == b"none", "collect hopper medium: nonlinearity")
        check(f["metadata/policy/output_distribution"][()] == b"clipped_gaussian",
              "collect hopper medium: output_distribution")
        w, b = f["metadata/policy/last_fc/weight"][:], f["metadata/policy/last_fc/bias"][:]
        check(w.shape == (3, 11) and b.shape == (3,), "collect hopper medium: last_fc shapes")
        check(f["metadata/policy/last_fc_log_std/weight"].shape == (3, 11), "collect hopper: log_std weight shape")
        aw = f["metadata/policy/ars/weight"][:]
        mu, inv = f["metadata/policy/ars/obs_mean"][:], f["metadata/policy/ars/obs_inv_std"][:]
        obs = f["observations"][:].astype(np.float64)
        fc = obs @ w.T + b
        ars = ((obs - mu) * inv) @ aw.T
        check(np.max(np.abs(fc - ars)) < 1e-9, "collect hopper medium: folded layer != ARS form")
        std = np.exp(f["metadata/policy/last_fc_log_std/bias"][:])
        check(np.allclose(std, 0.1), "collect hopper medium: log_std bias is log(action noise)")
        lo, hi = f["metadata/policy/action_low"][:], f["metadata/policy/action_high"][:]
        act = f["actions"][:].astype(np.float64)
        want = log_clipped_gaussian(act, fc, float(std[0]), lo, hi).sum(axis=1)
        err = float(np.max(np.abs(f["infos/action_log_probs"][:].astype(np.float64) - want)))
        check(err < 1e-3, f"collect hopper medium: action_log_probs differ from numpy by {err}")


def visit_keys(f):
    keys = []
    f.visititems(lambda k, v: keys.append(k) if isinstance(v, h5py.Dataset) else None)
    return keys


def write_fixtures(out):
    """Small h5py-written files committed for the C++ tests (fuzz seeds, command tests) and the
    oracle's counts for them (`<name>.expect`: one `"key":value` JSON fragment per line)."""
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(7)
    p = os.path.join(out, "tiny_d4rl.hdf5")
    terminals, timeouts = np.zeros(60, bool), np.zeros(60, bool)
    terminals[[12, 40]] = True
    timeouts[[30, 40]] = True  # step 40 has both flags; steps 41..59 end with neither
    e = write_d4rl_like(p, rng, n=60, obs_dim=3, act_dim=2, flags=(terminals, timeouts))
    rows, _ = qlearning(e["terminals"], e["timeouts"])
    starts, _ = episodes(e["terminals"], e["timeouts"])
    with open(os.path.join(out, "tiny_d4rl.expect"), "w") as fh:
        fh.write(f'"transitions":{len(e["rewards"])}\n"episodes":{len(starts)}\n'
                 f'"qlearning_transitions":{len(rows)}\n"format":"d4rl"\n')
    m = write_minari_like(os.path.join(out, "tiny_minari"), rng, episodes=3, obs_dim=3, act_dim=2)
    with open(os.path.join(out, "tiny_minari.expect"), "w") as fh:
        fh.write(f'"transitions":{len(m["rewards"])}\n"episodes":3\n"format":"minari"\n')


def main():
    if sys.argv[1] == "--fixtures":
        write_fixtures(sys.argv[2])
        return 0
    prog, dump_bin, work = sys.argv[1], sys.argv[2], sys.argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    rng = np.random.default_rng(20240101)

    # D4RL v2 medium-style: float32, gzip, bools, metadata.
    p = os.path.join(work, "hopper_medium-v2.hdf5")
    med = write_d4rl_like(p, rng)
    compare_dump(dump_bin, p, med, work, "d4rl-medium")
    info = run(prog, "dataset", "info", p)
    rows, _ = qlearning(med["terminals"], med["timeouts"])
    starts, _ = episodes(med["terminals"], med["timeouts"])
    check(info.get("format") == "d4rl", "info format")
    check(info.get("transitions") == len(med["rewards"]), "info transitions")
    check(info.get("qlearning_transitions") == len(rows), "info qlearning_transitions")
    check(info.get("episodes") == len(starts), "info episodes")
    check(info.get("dtypes", {}).get("terminals") == "bool", "info dtype of terminals")
    check(info.get("shapes", {}).get("metadata/policy/fc0/weight") == [256, 11], "info shape of policy weight")
    o = oracle(med["observations"], med["rewards"], med["terminals"], med["timeouts"])
    check(abs(info.get("returns", {}).get("mean", 1e9) - float(np.mean(o["ep_return"]))) < 1e-9, "info mean return")
    check(any("neither" in s for s in info.get("problems", [])), "info reports the unterminated tail")

    # medium-replay style: float64 arrays, (N, 1) rewards, no next_observations, no metadata.
    p = os.path.join(work, "hopper_medium_replay-v2.hdf5")
    rep = write_d4rl_like(p, rng, n=2500, dtype=np.float64, next_obs=False, rewards_2d=True, metadata=False)
    compare_dump(dump_bin, p, rep, work, "d4rl-replay")

    # no timeouts key (episodes split at terminals only).
    p = os.path.join(work, "no_timeouts.hdf5")
    not_ = write_d4rl_like(p, rng, n=1500, with_timeouts=False, metadata=False)
    compare_dump(dump_bin, p, not_, work, "d4rl-no-timeouts")

    # Minari directory written by h5py, read by synthrl (directory and file path).
    mdir = os.path.join(work, "minari_ds")
    mini = write_minari_like(mdir, rng)
    mini_expect = dict(mini)
    # synthrl marks a non-final episode without flags as timeout: none here (all have a flag).
    compare_dump(dump_bin, mdir, mini_expect, work, "minari-dir")
    compare_dump(dump_bin, os.path.join(mdir, "data", "main_data.hdf5"), mini_expect, work, "minari-file")
    info = run(prog, "dataset", "info", mdir)
    check(info.get("format") == "minari", "minari info format")
    check(info.get("episodes") == 7, "minari info episodes")

    # synthrl writes: D4RL -> Minari (read by h5py), Minari -> D4RL (read by h5py).
    out_min = os.path.join(work, "converted_minari")
    run(prog, "dataset", "convert", os.path.join(work, "hopper_medium-v2.hdf5"), out_min)
    check_minari_written(out_min, med, "d4rl->minari")
    back = os.path.join(work, "roundtrip.hdf5")
    run(prog, "dataset", "convert", out_min, back)
    check_d4rl_written(back, {k: v for k, v in med.items() if k != "extras"} | {"extras": {"infos/qpos": med["extras"]["infos/qpos"]}},
                       "d4rl->minari->d4rl")
    out_rep = os.path.join(work, "converted_replay")
    run(prog, "dataset", "convert", os.path.join(work, "hopper_medium_replay-v2.hdf5"), out_rep)
    check_minari_written(out_rep, rep, "replay->minari (final observation repeated)")
    conv = os.path.join(work, "minari_as_d4rl.hdf5")
    run(prog, "dataset", "convert", mdir, conv)
    check_d4rl_written(conv, mini, "minari->d4rl")
    d4 = os.path.join(work, "d4rl_copy.h5")
    run(prog, "dataset", "convert", "--to", "d4rl", os.path.join(work, "hopper_medium-v2.hdf5"), d4)
    check_d4rl_written(d4, med, "d4rl->d4rl (every key kept)")

    # synthrl collect: D4RL infos/metadata keys and log-probs
    check_collected(prog, work)

    # nothing half-written is left behind
    leftovers = [n for n in os.listdir(work) if ".tmp-" in n]
    check(not leftovers, f"temporary files left: {leftovers}")
    print(f"h5py_crosscheck: {CHECKS[0]} checks, {len(FAILS)} failures")
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
