"""A CQL and a DT run from Python give the same numbers as the same run from the `synthrl`
program (progress.csv is written with 17 significant digits, so the comparison is exact), with
and without pre-training; save/load resumes bit-identically."""
import csv
import math

import numpy as np
import pytest

import synthrl
from conftest import needs_program, run_program

pytestmark = needs_program


def progress(run_dir):
    with open(run_dir / "progress.csv") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


CQL_FLAGS = ["--updates", 40, "--eval-every", 20, "--eval-episodes", 2, "--batch", 32,
             "--hidden", "32,32", "--threads", 1, "--seed", 3]
CQL_FIELDS = dict(critic_hidden=[32, 32], actor_hidden=[32, 32], batch=32, threads=1, seed=3,
                  eval_every=20, eval_episodes=2)
STAT_COLUMNS = ["alpha_loss", "policy_loss", "qf1_loss", "qf2_loss", "cql1", "cql2", "alpha",
                "q1_data"]


def cql_rows_from_python(cql, env, evaluations=2, every=20):
    rows = []
    for _ in range(evaluations):
        row = cql.steps(every)
        row["return"] = cql.evaluate(env)
        row["normalized_score"] = synthrl.normalized_score(row["return"], "pendulum")
        rows.append(row)
    return rows


def assert_same_rows(program_rows, python_rows, columns):
    assert len(program_rows) == len(python_rows)
    for want, got in zip(program_rows, python_rows):
        for c in columns:
            assert got[c] == want[c], (c, got[c], want[c])


def test_cql_equals_the_program(pendulum_file, tmp_path):
    run_program("train", "cql", "--dataset", pendulum_file, "--env", "pendulum", *CQL_FLAGS,
                "--out", tmp_path / "run")
    env = synthrl.Env("pendulum")
    cql = synthrl.CqlTrainer(synthrl.read_d4rl(str(pendulum_file)), env, **CQL_FIELDS)
    rows = cql_rows_from_python(cql, env)
    assert_same_rows(progress(tmp_path / "run"), rows,
                     STAT_COLUMNS + ["return", "normalized_score"])
    assert cql.updates == 40


def test_cql_data_fraction_equals_the_program(pendulum_file, tmp_path):
    run_program("train", "cql", "--dataset", pendulum_file, "--env", "pendulum", *CQL_FLAGS,
                "--data-fraction", 0.5, "--fraction-mode", "reference", "--out", tmp_path / "run")
    env = synthrl.Env("pendulum")
    cql = synthrl.CqlTrainer(synthrl.read_d4rl(str(pendulum_file)), env, data_fraction=0.5,
                             fraction_mode="reference", **CQL_FIELDS)
    assert_same_rows(progress(tmp_path / "run"), cql_rows_from_python(cql, env),
                     STAT_COLUMNS + ["return"])


def test_cql_save_and_load_resume_bit_identically(pendulum_file, tmp_path):
    env = synthrl.Env("pendulum")
    ds = synthrl.read_d4rl(str(pendulum_file))
    a = synthrl.CqlTrainer(ds, env, **CQL_FIELDS)
    a.steps(10)
    a.save(str(tmp_path / "ckpt.h5"))
    want = a.steps(10)
    b = synthrl.CqlTrainer(ds, env, **CQL_FIELDS)
    b.load(str(tmp_path / "ckpt.h5"))
    assert b.updates == 10
    assert b.steps(10) == want


def test_cql_with_forward_dynamics_pretraining_equals_the_program(pendulum_file, tmp_path):
    mdp = dict(states=10, actions=10, trajectories=10, length=20)
    run_program("generate", "transitions", "--scheme", "mdp", "--states", 10, "--actions", 10,
                "--trajectories", 10, "--length", 20, "--out", tmp_path / "t.csv")
    run_program("pretrain", "cql", "--data", tmp_path / "t.csv", "--env", "pendulum",
                "--updates", 30, "--log-every", 10, "--hidden", "32,32", "--batch", 32,
                "--threads", 1, "--seed", 3, "--out", tmp_path / "pre")
    env = synthrl.Env("pendulum")
    s, a, s2 = synthrl.SyntheticMdp(**mdp).generate()
    pre = synthrl.CqlPretrainer(s, a, s2, env=env, critic_hidden=[32, 32], threads=1, seed=3,
                                batch=32)
    losses = [pre.steps(10) for _ in range(3)]
    assert [r["loss"] for r in progress(tmp_path / "pre")] == losses
    pre.finish()
    pre.save(str(tmp_path / "pre.h5"))

    run_program("train", "cql", "--dataset", pendulum_file, "--env", "pendulum", *CQL_FLAGS,
                "--init", tmp_path / "pre", "--out", tmp_path / "run")
    cql = synthrl.CqlTrainer(synthrl.read_d4rl(str(pendulum_file)), env, **CQL_FIELDS)
    cql.load_pretrained_critics(str(tmp_path / "pre.h5"))
    assert_same_rows(progress(tmp_path / "run"), cql_rows_from_python(cql, env),
                     STAT_COLUMNS + ["return", "normalized_score"])


DT_FLAGS = ["--updates", 20, "--eval-every", 10, "--eval-episodes", 2, "--batch", 8,
            "--context", 5, "--threads", 1, "--warmup", 10, "--seed", 2]
DT_FIELDS = dict(batch=8, context=5, warmup=10, seed=2, threads=1)


def dt_rows_from_python(dt, env):
    rows = []
    for _ in range(2):
        loss = dt.steps(10)
        ev = dt.evaluate(env, episodes=2)
        rows.append({"loss": loss, "return": ev["mean_return"],
                     "normalized_score": ev["normalized_score"]})
    return rows


def test_dt_equals_the_program(pendulum_file, tmp_path):
    run_program("train", "dt", "--dataset", pendulum_file, "--env", "pendulum", *DT_FLAGS,
                "--embed", 16, "--layers", 1, "--out", tmp_path / "run")
    env = synthrl.Env("pendulum")
    dt = synthrl.DtTrainer(synthrl.read_d4rl(str(pendulum_file)), env, embed=16, layers=1,
                           **DT_FIELDS)
    assert dt.variant == "dt"
    assert_same_rows(progress(tmp_path / "run"), dt_rows_from_python(dt, env),
                     ["loss", "return", "normalized_score"])


def test_dt_with_gpt_pretraining_equals_the_program(pendulum_file, tmp_path):
    run_program("pretrain", "gpt", "--stream", "mc", "--states", 10, "--context", 200,
                "--embed", 16, "--layers", 1, "--batch", 4, "--updates", 6, "--log-every", 3,
                "--threads", 1, "--out", tmp_path / "gpt")
    chain = synthrl.MarkovChain(states=10, length=200, batch=256, streams=8)
    gpt = synthrl.GptPretrainer(vocab=10, context=200, embed=16, layers=1, updates=6)
    rows = []
    for _ in range(2):
        losses = [gpt.step(chain.next(4)) for _ in range(3)]
        rows.append({"loss": sum(float(x) for x in losses) / 3, "lr": gpt.lr})
    want = progress(tmp_path / "gpt")
    assert [r["loss"] for r in want] == [r["loss"] for r in rows]
    gpt.save(str(tmp_path / "gpt.h5"))

    run_program("train", "dt", "--dataset", pendulum_file, "--env", "pendulum", *DT_FLAGS,
                "--init", tmp_path / "gpt" / "checkpoint.h5", "--out", tmp_path / "run")
    env = synthrl.Env("pendulum")
    ds = synthrl.read_d4rl(str(pendulum_file))
    for init in [tmp_path / "gpt" / "checkpoint.h5", tmp_path / "gpt.h5"]:
        dt = synthrl.DtTrainer(ds, env, init=str(init), **DT_FIELDS)
        assert dt.variant == "dt+pretrained"
        assert_same_rows(progress(tmp_path / "run"), dt_rows_from_python(dt, env),
                         ["loss", "return", "normalized_score"])


def test_dt_save_and_load_resume_bit_identically(pendulum_file, tmp_path):
    env = synthrl.Env("pendulum")
    ds = synthrl.read_d4rl(str(pendulum_file))
    a = synthrl.DtTrainer(ds, env, embed=16, layers=1, **DT_FIELDS)
    a.steps(5)
    a.save(str(tmp_path / "dt.h5"))
    want = a.steps(5)
    b = synthrl.DtTrainer(ds, env, embed=16, layers=1, **DT_FIELDS)
    b.load(str(tmp_path / "dt.h5"))
    assert b.updates == 5 and b.steps(5) == want


def test_datasets_round_trip_and_match_the_program(pendulum_file, tmp_path):
    ds = synthrl.read_d4rl(str(pendulum_file))
    info = __import__("json").loads(run_program("dataset", "info", pendulum_file))
    assert (ds.size, len(ds.episodes), ds.obs_dim) == (info["transitions"], info["episodes"],
                                                       info["obs_dim"])
    assert len(ds.qlearning_indices()) == info["qlearning_transitions"]
    assert math.isclose(ds.episode_returns().mean(), info["returns"]["mean"], rel_tol=1e-12)
    synthrl.write_minari(str(tmp_path / "minari"), ds)
    back = synthrl.load_dataset(str(tmp_path / "minari"))
    assert synthrl.detect_format(str(tmp_path / "minari")) == "minari"
    np.testing.assert_array_equal(back.observations, ds.observations)
    np.testing.assert_array_equal(back.terminals, ds.terminals)
    synthrl.write_d4rl(str(tmp_path / "copy.h5"), back)
    again = synthrl.read_d4rl(str(tmp_path / "copy.h5"))
    np.testing.assert_array_equal(again.rewards, ds.rewards)
    assert "infos/qpos" in ds.extras and ds.extras["infos/qpos"].shape[0] == ds.size


def test_environment_and_rollouts_match_the_program():
    import json
    env = synthrl.Env("pendulum")
    obs = env.reset(7)
    assert obs.shape == (3,)
    total, done, steps = 0.0, False, 0
    while not done:
        obs, r, term, trunc = env.step(np.array([0.5]))
        total += r
        steps += 1
        done = term or trunc
    assert steps == env.max_steps == 200
    out = json.loads(run_program("env", "rollout", "--env", "pendulum", "--policy", "scripted",
                                 "--episodes", 3, "--seed", 4))
    got = synthrl.rollout(env, "scripted", episodes=3, seed=4)
    assert got["returns"].tolist() == out["returns"]
    assert got["lengths"].tolist() == out["lengths"]
    zero = synthrl.rollout(env, lambda o: np.zeros(1), episodes=2, seed=1)
    assert zero["returns"].shape == (2,) and zero["mean_return"] < got["mean_return"]
    assert [e["name"] for e in synthrl.list_envs()] == [e["name"] for e in json.loads(
        run_program("env", "list"))]
