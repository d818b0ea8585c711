#!/usr/bin/python3
"""Golden trajectories of the classic-control tasks, written with NumPy the way Gymnasium's
Pendulum-v1 and MountainCarContinuous-v0 `step()` compute them (float64 Pendulum state; float32
MountainCar state with float64 intermediate arithmetic, NumPy 1.x promotion rules).

Output: tests/data/env/{pendulum,mountaincar}_golden.csv with columns
  episode,t,s0,s1,action,reward,terminated,n0,n1
(s = state before the step, n = state after it; for Pendulum s = (theta, theta_dot)).
Run with Debian's /usr/bin/python3 (needs numpy).
"""
import csv
import math
import os

import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "env")


def angle_normalize(x):
    return ((x + np.pi) % (2 * np.pi)) - np.pi


def pendulum_step(state, u):
    th, thdot = state
    g, m, l, dt = 10.0, 1.0, 1.0, 0.05
    u = float(np.clip(u, -2.0, 2.0))
    costs = angle_normalize(th) ** 2 + 0.1 * thdot ** 2 + 0.001 * (u ** 2)
    newthdot = thdot + (3 * g / (2 * l) * np.sin(th) + 3.0 / (m * l ** 2) * u) * dt
    newthdot = np.clip(newthdot, -8.0, 8.0)
    newth = th + newthdot * dt
    return np.array([newth, newthdot]), -costs, False


def mountaincar_step(state, a):
    position = state[0]
    velocity = state[1]
    force = min(max(a, -1.0), 1.0)
    velocity += force * 0.0015 - 0.0025 * math.cos(3 * position)
    if velocity > 0.07:
        velocity = 0.07
    if velocity < -0.07:
        velocity = -0.07
    position += velocity
    if position > 0.6:
        position = 0.6
    if position < -1.2:
        position = -1.2
    if position == -1.2 and velocity < 0:
        velocity = 0
    terminated = bool(position >= 0.45 and velocity >= 0)
    reward = 0.0
    if terminated:
        reward = 100.0
    reward -= math.pow(a, 2) * 0.1
    return np.array([position, velocity], dtype=np.float32), reward, terminated


def rollout(step, starts, actions_fn, steps, rows):
    for ep, s0 in enumerate(starts):
        state = s0
        for t in range(steps):
            a = actions_fn(ep, t, state)
            nxt, r, term = step(state, a)
            rows.append([ep, t, repr(float(state[0])), repr(float(state[1])), repr(float(a)),
                         repr(float(r)), int(term), repr(float(nxt[0])), repr(float(nxt[1]))])
            state = nxt
            if term:
                break


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(1234)
    header = ["episode", "t", "s0", "s1", "action", "reward", "terminated", "n0", "n1"]

    # Pendulum: random starts (some beyond ±π to exercise the angle wrap), actions in [-3, 3]
    # so that clipping happens, 60 steps each; one start at high speed to hit the ±8 clip.
    starts = [np.array([rng.uniform(-4, 4), rng.uniform(-2, 2)]) for _ in range(4)]
    starts.append(np.array([0.3, 7.9]))
    acts = rng.uniform(-3, 3, size=(len(starts), 60))
    rows = []
    rollout(pendulum_step, starts, lambda ep, t, s: float(acts[ep, t]), 60, rows)
    with open(os.path.join(OUT, "pendulum_golden.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)

    # MountainCar: float64 start (as reset leaves it), then float32 states; the bang-bang
    # "push with v" policy reaches the goal (termination row), plus a random-action episode that
    # hits the left wall, and one with out-of-range actions (charged unclipped).
    rows = []
    starts = [np.array([-0.5234, 0.0]), np.array([-0.41, 0.0])]
    rollout(mountaincar_step, starts, lambda ep, t, s: 1.0 if s[1] >= 0 else -1.0, 300, rows)
    wall = [np.array([-1.15, -0.05])]
    base = len(starts)
    rows2 = []
    acts = rng.uniform(-1.5, 1.5, size=80)
    rollout(mountaincar_step, wall, lambda ep, t, s: float(acts[t]), 80, rows2)
    for r in rows2:
        r[0] += base
    rows += rows2
    with open(os.path.join(OUT, "mountaincar_golden.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


if __name__ == "__main__":
    main()
