#!/usr/bin/python3
"""Golden values for synthrl's CQL update (REFERENCE.md section 6.1), written in PyTorch float64.

An independent implementation of the reference SAC+CQL update (TanhGaussian policy with learnable
log-std multiplier/offset, automatic entropy tuning, two critics with soft targets, CQL(H) with
importance sampling, Safe-Q clamp of the bootstrapped target), written from the spec with
torch.distributions and autograd. Every random quantity (policy noise, uniform CQL actions) and
the minibatches are inputs, so the C++ update can be fed exactly the same numbers.

Writes tests/data/cql/update_oracle.txt: a sequence of named arrays
    <name> <rows> <cols>
    <rows*cols values, row-major>
holding the config, initial weights, the noise and batch of each update, the gradients of the
first update, the losses of each update, and every parameter after each update.

Run with Debian's python3 (torch, numpy): /usr/bin/python3 tools/cql_oracle.py
"""
import math
import os
import sys

import numpy as np
import torch
import torch.nn as nn
from torch.distributions import Normal, TransformedDistribution
from torch.distributions.transforms import TanhTransform

torch.set_default_dtype(torch.float64)

OBS, ACT, HID, B, N_ACT, UPDATES = 5, 3, 24, 16, 3, 3
CFG = dict(discount=0.99, tau=0.1, lr=1e-2, min_q_weight=5.0, target_entropy=-float(ACT),
           beta1=0.9, beta2=0.999, eps=1e-8, cql_temp=1.0)


class Mlp(nn.Module):
    """in -> HID -> HID (ReLU) -> heads; PyTorch default init for every layer."""

    def __init__(self, n_in, n_out, pretrain_head=0):
        super().__init__()
        self.fc0 = nn.Linear(n_in, HID)
        self.fc1 = nn.Linear(HID, HID)
        self.last_fc_layer = nn.Linear(HID, n_out)
        self.hidden_to_next_obs = nn.Linear(HID, pretrain_head) if pretrain_head else None

    def features(self, x):
        return torch.relu(self.fc1(torch.relu(self.fc0(x))))

    def forward(self, x):
        return self.last_fc_layer(self.features(x))


class Critic(nn.Module):
    def __init__(self):
        super().__init__()
        self.net = Mlp(OBS + ACT, 1, pretrain_head=OBS)

    def forward(self, obs, act):
        # obs (..., OBS) broadcast against act (..., ACT); returns (...)
        if act.dim() == 3 and obs.dim() == 2:
            obs = obs.unsqueeze(1).expand(-1, act.shape[1], -1)
        return self.net(torch.cat([obs, act], dim=-1)).squeeze(-1)


class Policy(nn.Module):
    def __init__(self):
        super().__init__()
        self.net = Mlp(OBS, 2 * ACT)
        self.log_std_multiplier = nn.Parameter(torch.tensor(0.9))
        self.log_std_offset = nn.Parameter(torch.tensor(-0.8))

    def forward(self, obs, eps):
        """Reparameterised tanh-Gaussian sample with supplied standard-normal noise eps."""
        if eps.dim() == 3:
            obs = obs.unsqueeze(1).expand(-1, eps.shape[1], -1)
        out = self.net(obs)
        mean, log_std = torch.split(out, ACT, dim=-1)
        log_std = self.log_std_multiplier * log_std + self.log_std_offset
        log_std = torch.clamp(log_std, -20.0, 2.0)
        std = torch.exp(log_std)
        dist = TransformedDistribution(Normal(mean, std), TanhTransform(cache_size=1))
        pre = mean + std * eps
        action = dist.transforms[0](pre)
        log_prob = dist.log_prob(action).sum(dim=-1)
        return action, log_prob


def critic_params(prefix, c):
    n = c.net
    out = [(prefix + "fc0.weight", n.fc0.weight), (prefix + "fc0.bias", n.fc0.bias),
           (prefix + "fc1.weight", n.fc1.weight), (prefix + "fc1.bias", n.fc1.bias),
           (prefix + "last_fc_layer.weight", n.last_fc_layer.weight),
           (prefix + "last_fc_layer.bias", n.last_fc_layer.bias),
           (prefix + "hidden_to_next_obs.weight", n.hidden_to_next_obs.weight),
           (prefix + "hidden_to_next_obs.bias", n.hidden_to_next_obs.bias)]
    return out


def policy_params(prefix, p):
    n = p.net
    return [(prefix + "fc0.weight", n.fc0.weight), (prefix + "fc0.bias", n.fc0.bias),
            (prefix + "fc1.weight", n.fc1.weight), (prefix + "fc1.bias", n.fc1.bias),
            (prefix + "last_fc_layer.weight", n.last_fc_layer.weight),
            (prefix + "last_fc_layer.bias", n.last_fc_layer.bias),
            (prefix + "log_std_multiplier", p.log_std_multiplier),
            (prefix + "log_std_offset", p.log_std_offset)]


class Writer:
    def __init__(self):
        self.parts = []

    def add(self, name, t):
        a = t.detach().cpu().numpy() if torch.is_tensor(t) else np.asarray(t, dtype=np.float64)
        a = np.asarray(a, dtype=np.float64)
        if a.ndim == 0:
            a = a.reshape(1, 1)
        elif a.ndim == 1:
            a = a.reshape(1, -1)
        elif a.ndim > 2:
            a = a.reshape(-1, a.shape[-1])
        self.parts.append("%s %d %d\n%s\n" % (name, a.shape[0], a.shape[1],
                                              " ".join(repr(float(v)) for v in a.ravel())))

    def dump(self, path):
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write("# synthrl CQL update oracle (tools/cql_oracle.py); do not edit\n")
            f.writelines(self.parts)
        os.replace(tmp, path)


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "cql")
    torch.manual_seed(1234)
    qf1, qf2, policy = Critic(), Critic(), Policy()
    tq1, tq2 = Critic(), Critic()
    tq1.load_state_dict(qf1.state_dict())
    tq2.load_state_dict(qf2.state_dict())
    with torch.no_grad():  # targets differ from the critics so the test sees which one is used
        for p in list(tq1.parameters()) + list(tq2.parameters()):
            p.add_(0.05 * torch.randn_like(p))
    log_alpha = nn.Parameter(torch.tensor(0.1))

    w = Writer()
    for k, v in CFG.items():
        w.add("config." + k, v)
    w.add("config.dims", [OBS, ACT, HID, B, N_ACT, UPDATES])

    def dump_params(tag):
        for name, p in (critic_params("qf1.", qf1) + critic_params("qf2.", qf2) +
                        critic_params("target_qf1.", tq1) + critic_params("target_qf2.", tq2) +
                        policy_params("policy.", policy)):
            w.add(tag + name, p)
        w.add(tag + "log_alpha", log_alpha)

    dump_params("init.")

    adam = dict(lr=CFG["lr"], betas=(CFG["beta1"], CFG["beta2"]), eps=CFG["eps"])
    opt_alpha = torch.optim.Adam([log_alpha], **adam)
    opt_pi = torch.optim.Adam(policy.parameters(), **adam)
    opt_q = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), **adam)

    gen = torch.Generator().manual_seed(99)
    q_max = None
    for step in range(UPDATES):
        obs = torch.randn(B, OBS, generator=gen)
        act = torch.clamp(torch.rand(B, ACT, generator=gen) * 2.2 - 1.1, -0.999, 0.999)
        rew = torch.randn(B, generator=gen)
        nobs = torch.randn(B, OBS, generator=gen)
        done = (torch.rand(B, generator=gen) < 0.25).double()
        eps_pi = torch.randn(B, ACT, generator=gen)
        eps_next = torch.randn(B, ACT, generator=gen)
        rand_act = torch.rand(N_ACT, B, ACT, generator=gen) * 2.0 - 1.0  # (n, B, A)
        eps_cur = torch.randn(N_ACT, B, ACT, generator=gen)
        eps_nxt = torch.randn(N_ACT, B, ACT, generator=gen)
        if q_max is None:  # Safe-Q bound that clamps about half of the first targets
            with torch.no_grad():
                a2, _ = policy(nobs, eps_next)
                y0 = torch.min(tq1(nobs, a2), tq2(nobs, a2))
                q_max = float(torch.median(y0))
            w.add("config.q_max", q_max)
        tag = "step%d." % step
        for name, t in [("obs", obs), ("act", act), ("rew", rew.view(B, 1)), ("next_obs", nobs),
                        ("done", done.view(B, 1)), ("eps_pi", eps_pi), ("eps_next", eps_next),
                        ("rand_act", rand_act), ("eps_cur", eps_cur), ("eps_nxt", eps_nxt)]:
            w.add(tag + name, t)

        # 1-2. policy sample at s; alpha loss
        new_act, log_pi = policy(obs, eps_pi)
        alpha_loss = -(log_alpha * (log_pi + CFG["target_entropy"]).detach()).mean()
        alpha = log_alpha.exp()
        # 3. policy loss
        q_new = torch.min(qf1(obs, new_act), qf2(obs, new_act))
        policy_loss = (alpha * log_pi - q_new).mean()
        # 4. Q predictions
        q1_pred, q2_pred = qf1(obs, act), qf2(obs, act)
        # 5. Safe-Q clamped target
        next_act, _ = policy(nobs, eps_next)
        tq = torch.min(tq1(nobs, next_act), tq2(nobs, next_act))
        tq = torch.clamp(tq, max=q_max)
        td = (rew + (1.0 - done) * CFG["discount"] * tq).detach()
        qf1_loss = torch.nn.functional.mse_loss(q1_pred, td)
        qf2_loss = torch.nn.functional.mse_loss(q2_pred, td)
        # 6. CQL(H) with importance sampling; every action is evaluated at s
        rand_b = rand_act.permute(1, 0, 2)  # (B, n, A)
        cur_a, cur_lp = policy(obs, eps_cur.permute(1, 0, 2))
        nxt_a, nxt_lp = policy(nobs, eps_nxt.permute(1, 0, 2))
        cur_a, cur_lp, nxt_a, nxt_lp = cur_a.detach(), cur_lp.detach(), nxt_a.detach(), nxt_lp.detach()
        random_density = math.log(0.5 ** ACT)
        cql = []
        for qf, pred in ((qf1, q1_pred), (qf2, q2_pred)):
            cat = torch.cat([qf(obs, rand_b) - random_density, qf(obs, nxt_a) - nxt_lp,
                             qf(obs, cur_a) - cur_lp], dim=1)
            ood = torch.logsumexp(cat / CFG["cql_temp"], dim=1) * CFG["cql_temp"]
            cql.append(CFG["min_q_weight"] * (ood - pred).mean())
        qf_loss = qf1_loss + qf2_loss + cql[0] + cql[1]

        # 8. steps in order: alpha, policy, Q (policy-loss grads in Q are zeroed), soft targets
        opt_alpha.zero_grad()
        alpha_loss.backward()
        if step == 0:
            w.add("grad0.log_alpha", log_alpha.grad)
        opt_alpha.step()
        opt_pi.zero_grad()
        policy_loss.backward()
        if step == 0:
            for name, p in policy_params("grad0.policy.", policy):
                w.add(name, p.grad)
        opt_pi.step()
        opt_q.zero_grad()
        qf_loss.backward()
        if step == 0:
            for name, p in critic_params("grad0.qf1.", qf1) + critic_params("grad0.qf2.", qf2):
                w.add(name, p.grad if p.grad is not None else torch.zeros_like(p))
        opt_q.step()
        with torch.no_grad():
            for t, s in ((tq1, qf1), (tq2, qf2)):
                for pt, ps in zip(t.parameters(), s.parameters()):
                    pt.copy_((1.0 - CFG["tau"]) * pt + CFG["tau"] * ps)
        for name, v in [("alpha_loss", alpha_loss), ("policy_loss", policy_loss),
                        ("qf1_loss", qf1_loss), ("qf2_loss", qf2_loss), ("cql1", cql[0]),
                        ("cql2", cql[1]), ("alpha", alpha), ("log_pi_mean", log_pi.mean())]:
            w.add(tag + "out." + name, v)
        dump_params(tag + "after.")

    path = os.path.join(out_dir, "update_oracle.txt")
    w.dump(path)
    print("wrote", os.path.abspath(path))


if __name__ == "__main__":
    main()
