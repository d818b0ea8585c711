#!/usr/bin/python3
"""An independent PyTorch CQL run on a D4RL-layout file, for comparing training dynamics.

Trains the PyTorch SAC+CQL(H) update of tools/torch_baseline.py (written from
docs/reference.md section 6.1: 2 x 256 critics and actor, batch 256, 3 CQL actions with
importance sampling, min-Q weight 5, automatic alpha, Safe-Q q_max = 100 max r, soft targets
5e-3, Adam 3e-4) on the d4rl.qlearning_dataset transitions of FILE (actions clipped to
+-0.999), float32, one thread, and prints every EVERY updates the means over those updates of
the columns synthrl's progress.csv has (alpha_loss, policy_loss, qf1_loss, cql1, alpha, q1_data),
as CSV on stdout. There is no environment here (no evaluation): the point is to see whether the
Q values and losses follow the same course as `synthrl train cql` on the same data. Seeds and
random streams differ from synthrl's, so compare courses, not values.

Usage: /usr/bin/python3 tools/cql_torch_trace.py FILE [--updates N] [--every K] [--seed S]
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import torch_baseline as tb  # noqa: E402  (the models; sizes are module settings)


def qlearning(path):
    """d4rl.qlearning_dataset: i in 0..N-2, steps with timeouts[i] dropped, s' = obs[i + 1]."""
    with h5py.File(path, "r") as f:
        obs = np.asarray(f["observations"], dtype=np.float32)
        act = np.asarray(f["actions"], dtype=np.float32)
        rew = np.asarray(f["rewards"], dtype=np.float32)
        term = np.asarray(f["terminals"]).astype(bool)
        tout = np.asarray(f["timeouts"]).astype(bool)
    keep = np.nonzero(~tout[:-1])[0]
    return (torch.from_numpy(obs[keep]), torch.from_numpy(np.clip(act[keep], -0.999, 0.999)),
            torch.from_numpy(rew[keep]), torch.from_numpy(obs[keep + 1]),
            torch.from_numpy(term[keep].astype(np.float32)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--updates", type=int, default=50000)
    ap.add_argument("--every", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(a.seed)
    S, A, R, S2, D = qlearning(a.file)
    tb.OBS, tb.ACT = S.shape[1], A.shape[1]
    qf1, qf2, policy, tq1, tq2 = tb.Critic(), tb.Critic(), tb.Policy(), tb.Critic(), tb.Critic()
    tq1.load_state_dict(qf1.state_dict())
    tq2.load_state_dict(qf2.state_dict())
    log_alpha = torch.nn.Parameter(torch.zeros(()))
    opt_alpha = torch.optim.Adam([log_alpha], lr=3e-4)
    opt_pi = torch.optim.Adam(policy.parameters(), lr=3e-4)
    q_params = list(qf1.parameters()) + list(qf2.parameters())
    opt_q = torch.optim.Adam(q_params, lr=3e-4)
    t_params = list(tq1.parameters()) + list(tq2.parameters())
    gamma, tau, min_q_weight, n_act = 0.99, 5e-3, 5.0, 3
    q_max, target_entropy = 100.0 * max(float(R.max()), 0.0), -float(tb.ACT)
    random_density = math.log(0.5 ** tb.ACT)
    B, M = 256, S.shape[0]
    names = ["alpha_loss", "policy_loss", "qf1_loss", "cql1", "alpha", "q1_data"]
    print("update," + ",".join(names), flush=True)
    acc = np.zeros(len(names))
    for k in range(1, a.updates + 1):
        i = torch.randint(M, (B,))
        obs, act, rew, nobs, done = S[i], A[i], R[i], S2[i], D[i]
        new_act, log_pi = policy(obs)
        alpha_loss = -(log_alpha * (log_pi + target_entropy).detach()).mean()
        alpha = log_alpha.exp()
        policy_loss = (alpha * log_pi - torch.min(qf1(obs, new_act), qf2(obs, new_act))).mean()
        q1_pred, q2_pred = qf1(obs, act), qf2(obs, act)
        with torch.no_grad():
            next_act, _ = policy(nobs)
            y = torch.clamp(torch.min(tq1(nobs, next_act), tq2(nobs, next_act)), max=q_max)
            td = rew + (1.0 - done) * gamma * y
            rand_act = torch.empty(B, n_act, tb.ACT).uniform_(-1.0, 1.0)
            cur_act, cur_lp = policy(obs, n_act)
            nxt_act, nxt_lp = policy(nobs, n_act)
        qf1_loss = F.mse_loss(q1_pred, td)
        qf_loss = qf1_loss + F.mse_loss(q2_pred, td)
        cql = []
        for qf, pred in ((qf1, q1_pred), (qf2, q2_pred)):
            cat = torch.cat([qf(obs, rand_act) - random_density, qf(obs, nxt_act) - nxt_lp,
                             qf(obs, cur_act) - cur_lp], dim=1)
            cql.append(min_q_weight * (torch.logsumexp(cat, dim=1) - pred).mean())
            qf_loss = qf_loss + cql[-1]
        opt_alpha.zero_grad()
        alpha_loss.backward()
        opt_alpha.step()
        opt_pi.zero_grad()
        policy_loss.backward()
        opt_pi.step()
        opt_q.zero_grad()
        qf_loss.backward()
        opt_q.step()
        with torch.no_grad():
            for pt, ps in zip(t_params, q_params):
                pt.mul_(1.0 - tau).add_(ps, alpha=tau)
        acc += [alpha_loss.item(), policy_loss.item(), qf1_loss.item(), cql[0].item(),
                alpha.item(), q1_pred.mean().item()]
        if k % a.every == 0:
            print(f"{k}," + ",".join(repr(float(v)) for v in acc / a.every), flush=True)
            acc[:] = 0


if __name__ == "__main__":
    main()
