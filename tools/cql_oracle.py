#!/usr/bin/python3
"""Golden values for synthrl's CQL update and critic pre-training (docs/reference.md sections 5
and 6.1), written in PyTorch float64.

An independent implementation of the reference SAC+CQL update (TanhGaussian policy with learnable
log-std multiplier/offset, automatic or fixed entropy temperature, two critics with soft targets,
CQL(H) with importance sampling and temperature, Safe-Q clamp of the bootstrapped target, optional
entropy backup), written from the spec with torch.distributions and autograd, and of the
forward-dynamics pre-training step (both critics' next-obs heads, one Adam over both critics).
Every random quantity (policy noise, uniform CQL actions) and the minibatches are inputs, so the
C++ code can be fed exactly the same numbers.

Writes, as sequences of named arrays
    <name> <rows> <cols>
    <rows*cols values, row-major>
  tests/data/cql/update_oracle.txt            the default update (Safe-Q on, automatic alpha):
      config, initial weights, the noise and batch of each update, the gradients of the first
      update, the losses of each update, and every parameter after each update;
  tests/data/cql/update_variants_oracle.txt   the same for other settings, each under a prefix
      ("backup_entropy.", "fixed_alpha.", "plain_target.", "cql_temp_0.5.", "cql_temp_2.");
  tests/data/cql/forward_dynamics_oracle.txt  pre-training: tables, transition ids, the rows of
      each step's minibatch, the loss, both critics' gradients and parameters after each step.

Run with Debian's python3 (torch, numpy): /usr/bin/python3 tools/cql_oracle.py [OUT_DIR]
Check that the committed files still hold (regenerates into a temporary directory and compares
every value within |new - old| <= 1e-12 + 1e-10 |old|, never the text):
    /usr/bin/python3 tools/cql_oracle.py --check [DATA_DIR]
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

    def __init__(self, n_in, n_out, hid, pretrain_head=0):
        super().__init__()
        self.fc0 = nn.Linear(n_in, hid)
        self.fc1 = nn.Linear(hid, hid)
        self.last_fc_layer = nn.Linear(hid, n_out)
        self.hidden_to_next_obs = nn.Linear(hid, pretrain_head) if pretrain_head else None

    def features(self, x):
        return torch.relu(self.fc1(torch.relu(self.fc0(x))))

    def forward(self, x):
        return self.last_fc_layer(self.features(x))


class Critic(nn.Module):
    def __init__(self, hid=HID):
        super().__init__()
        self.net = Mlp(OBS + ACT, 1, hid, pretrain_head=OBS)

    def forward(self, obs, act):
        # obs (..., OBS) broadcast against act (..., ACT); returns (...)
        if act.dim() == 3 and obs.dim() == 2:
            obs = obs.unsqueeze(1).expand(-1, act.shape[1], -1)
        return self.net(torch.cat([obs, act], dim=-1)).squeeze(-1)


class Policy(nn.Module):
    def __init__(self, hid=HID):
        super().__init__()
        self.net = Mlp(OBS, 2 * ACT, hid)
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

    def dump(self, path, title):
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write("# synthrl %s (tools/cql_oracle.py); do not edit\n" % title)
            f.writelines(self.parts)
        os.replace(tmp, path)
        print("wrote", os.path.abspath(path))


def update_case(w, prefix, seeds, cfg, clamp=True, backup_entropy=False,
                automatic_entropy=True, fixed_alpha=1.0, settings=False, hid=HID,
                updates=UPDATES):
    """`updates` updates from fresh networks of width `hid` (torch seed seeds[0], batch/noise
    seed seeds[1]), every array named prefix + ...; clamp: Safe-Q bound at the median of the
    first targets (else no clamp); settings: also write the switches (the default case leaves
    them out)."""
    torch.manual_seed(seeds[0])
    qf1, qf2, policy = Critic(hid), Critic(hid), Policy(hid)
    tq1, tq2 = Critic(hid), Critic(hid)
    tq1.load_state_dict(qf1.state_dict())
    tq2.load_state_dict(qf2.state_dict())
    with torch.no_grad():  # targets differ from the critics so the test sees which one is used
        for p in list(tq1.parameters()) + list(tq2.parameters()):
            p.add_(0.05 * torch.randn_like(p))
    log_alpha = nn.Parameter(torch.tensor(0.1))

    for k, v in cfg.items():
        w.add(prefix + "config." + k, v)
    if settings:
        w.add(prefix + "config.backup_entropy", float(backup_entropy))
        w.add(prefix + "config.automatic_entropy", float(automatic_entropy))
        w.add(prefix + "config.fixed_alpha", fixed_alpha)
        w.add(prefix + "config.safe_q", float(clamp))
    w.add(prefix + "config.dims", [OBS, ACT, hid, B, N_ACT, updates])

    def dump_params(tag):
        for name, p in (critic_params("qf1.", qf1) + critic_params("qf2.", qf2) +
                        critic_params("target_qf1.", tq1) + critic_params("target_qf2.", tq2) +
                        policy_params("policy.", policy)):
            w.add(prefix + tag + name, p)
        w.add(prefix + tag + "log_alpha", log_alpha)

    dump_params("init.")

    adam = dict(lr=cfg["lr"], betas=(cfg["beta1"], cfg["beta2"]), eps=cfg["eps"])
    opt_alpha = torch.optim.Adam([log_alpha], **adam)
    opt_pi = torch.optim.Adam(policy.parameters(), **adam)
    opt_q = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), **adam)

    gen = torch.Generator().manual_seed(seeds[1])
    q_max = None
    for step in range(updates):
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
        if clamp and q_max is None:  # Safe-Q bound that clamps about half of the first targets
            with torch.no_grad():
                a2, _ = policy(nobs, eps_next)
                y0 = torch.min(tq1(nobs, a2), tq2(nobs, a2))
                q_max = float(torch.median(y0))
            w.add(prefix + "config.q_max", q_max)
        tag = prefix + "step%d." % step
        for name, t in [("obs", obs), ("act", act), ("rew", rew.view(B, 1)), ("next_obs", nobs),
                        ("done", done.view(B, 1)), ("eps_pi", eps_pi), ("eps_next", eps_next),
                        ("rand_act", rand_act), ("eps_cur", eps_cur), ("eps_nxt", eps_nxt)]:
            w.add(tag + name, t)

        # 1-2. policy sample at s; alpha loss (none with a fixed alpha)
        new_act, log_pi = policy(obs, eps_pi)
        if automatic_entropy:
            alpha_loss = -(log_alpha * (log_pi + cfg["target_entropy"]).detach()).mean()
            alpha = log_alpha.exp()
        else:
            alpha_loss = torch.tensor(0.0)
            alpha = torch.tensor(fixed_alpha)
        # 3. policy loss
        q_new = torch.min(qf1(obs, new_act), qf2(obs, new_act))
        policy_loss = (alpha * log_pi - q_new).mean()
        # 4. Q predictions
        q1_pred, q2_pred = qf1(obs, act), qf2(obs, act)
        # 5. target: y = min(Q1', Q2')(s', a') clamped at q_max (Safe Q), minus alpha log pi(a'|s')
        #    with the entropy backup
        next_act, next_lp = policy(nobs, eps_next)
        tq = torch.min(tq1(nobs, next_act), tq2(nobs, next_act))
        if q_max is not None:
            tq = torch.clamp(tq, max=q_max)
        if backup_entropy:
            tq = tq - alpha * next_lp
        td = (rew + (1.0 - done) * cfg["discount"] * tq).detach()
        qf1_loss = torch.nn.functional.mse_loss(q1_pred, td)
        qf2_loss = torch.nn.functional.mse_loss(q2_pred, td)
        # 6. CQL(H) with importance sampling; every action is evaluated at s
        rand_b = rand_act.permute(1, 0, 2)  # (B, n, A)
        cur_a, cur_lp = policy(obs, eps_cur.permute(1, 0, 2))
        nxt_a, nxt_lp = policy(nobs, eps_nxt.permute(1, 0, 2))
        cur_a, cur_lp = cur_a.detach(), cur_lp.detach()
        nxt_a, nxt_lp = nxt_a.detach(), nxt_lp.detach()
        random_density = math.log(0.5 ** ACT)
        cql = []
        for qf, pred in ((qf1, q1_pred), (qf2, q2_pred)):
            cat = torch.cat([qf(obs, rand_b) - random_density, qf(obs, nxt_a) - nxt_lp,
                             qf(obs, cur_a) - cur_lp], dim=1)
            ood = torch.logsumexp(cat / cfg["cql_temp"], dim=1) * cfg["cql_temp"]
            cql.append(cfg["min_q_weight"] * (ood - pred).mean())
        qf_loss = qf1_loss + qf2_loss + cql[0] + cql[1]

        # 8. steps in order: alpha, policy, Q (policy-loss grads in Q are zeroed), soft targets
        if automatic_entropy:
            opt_alpha.zero_grad()
            alpha_loss.backward()
            if step == 0:
                w.add(prefix + "grad0.log_alpha", log_alpha.grad)
            opt_alpha.step()
        elif step == 0:
            w.add(prefix + "grad0.log_alpha", torch.zeros_like(log_alpha))
        opt_pi.zero_grad()
        policy_loss.backward()
        if step == 0:
            for name, p in policy_params(prefix + "grad0.policy.", policy):
                w.add(name, p.grad)
        opt_pi.step()
        opt_q.zero_grad()
        qf_loss.backward()
        if step == 0:
            for name, p in (critic_params(prefix + "grad0.qf1.", qf1) +
                            critic_params(prefix + "grad0.qf2.", qf2)):
                w.add(name, p.grad if p.grad is not None else torch.zeros_like(p))
        opt_q.step()
        with torch.no_grad():
            for t, s in ((tq1, qf1), (tq2, qf2)):
                for pt, ps in zip(t.parameters(), s.parameters()):
                    pt.copy_((1.0 - cfg["tau"]) * pt + cfg["tau"] * ps)
        for name, v in [("alpha_loss", alpha_loss), ("policy_loss", policy_loss),
                        ("qf1_loss", qf1_loss), ("qf2_loss", qf2_loss), ("cql1", cql[0]),
                        ("cql2", cql[1]), ("alpha", alpha), ("log_pi_mean", log_pi.mean())]:
            w.add(tag + "out." + name, v)
        dump_params("step%d.after." % step)


FD_STATES, FD_ACTIONS, FD_TRANSITIONS, FD_STEPS = 7, 4, 40, 3


def forward_dynamics_case(w):
    """FD_STEPS pre-training steps (docs/reference.md section 5): x = [S_vec[s] | A_vec[a]],
    target y = S_vec[s'];  L = sum_i mean((hidden_to_next_obs_i(h_i(x)) - y)^2) over B x OBS;
    one Adam over the parameters of both critics (the Q heads get no gradient)."""
    torch.manual_seed(4321)
    qf1, qf2 = Critic(), Critic()
    gen = torch.Generator().manual_seed(77)
    # Tables in float32 (the C++ tables are float), stored exactly in float64.
    state_table = torch.randn(FD_STATES, OBS, generator=gen).float().double()
    action_table = (torch.rand(FD_ACTIONS, ACT, generator=gen) * 2 - 1).float().double()
    states = torch.randint(FD_STATES, (FD_TRANSITIONS,), generator=gen)
    actions = torch.randint(FD_ACTIONS, (FD_TRANSITIONS,), generator=gen)
    jitter = torch.randint(2, (FD_TRANSITIONS,), generator=gen)
    next_states = (states + actions + jitter) % FD_STATES
    lr = 1e-2
    w.add("config.lr", lr)
    w.add("config.dims", [OBS, ACT, HID, B, FD_STEPS, FD_TRANSITIONS])
    w.add("state_table", state_table)
    w.add("action_table", action_table)
    for name, ids in (("states", states), ("actions", actions), ("next_states", next_states)):
        w.add(name, ids.double())
    for name, p in critic_params("init.qf1.", qf1) + critic_params("init.qf2.", qf2):
        w.add(name, p)
    opt = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), lr=lr,
                           betas=(0.9, 0.999), eps=1e-8)
    for step in range(FD_STEPS):
        rows = torch.randint(FD_TRANSITIONS, (B,), generator=gen)
        x = torch.cat([state_table[states[rows]], action_table[actions[rows]]], dim=1)
        y = state_table[next_states[rows]]
        losses = [torch.nn.functional.mse_loss(q.net.hidden_to_next_obs(q.net.features(x)), y)
                  for q in (qf1, qf2)]
        loss = losses[0] + losses[1]
        opt.zero_grad()
        loss.backward()
        tag = "step%d." % step
        w.add(tag + "rows", rows.double())
        w.add(tag + "loss", loss)
        for name, p in (critic_params(tag + "grad.qf1.", qf1) +
                        critic_params(tag + "grad.qf2.", qf2)):
            w.add(name, p.grad if p.grad is not None else torch.zeros_like(p))
        opt.step()
        for name, p in (critic_params(tag + "after.qf1.", qf1) +
                        critic_params(tag + "after.qf2.", qf2)):
            w.add(name, p)


VARIANTS = [  # prefix, seeds, config changes, update_case switches
    ("backup_entropy.", (2001, 201), {}, dict(backup_entropy=True)),
    ("fixed_alpha.", (2002, 202), {}, dict(automatic_entropy=False, fixed_alpha=0.3,
                                           backup_entropy=True)),
    ("plain_target.", (2003, 203), {}, dict(clamp=False)),
    ("cql_temp_0.5.", (2004, 204), dict(cql_temp=0.5), {}),
    ("cql_temp_2.", (2005, 205), dict(cql_temp=2.0), {}),
]


ORACLE_FILES = ("update_oracle.txt", "update_variants_oracle.txt", "forward_dynamics_oracle.txt")
CHECK_RTOL, CHECK_ATOL = 1e-10, 1e-12  # --check: regenerated vs committed, per value


def generate(out_dir):
    w = Writer()
    update_case(w, "", (1234, 99), CFG)
    w.dump(os.path.join(out_dir, ORACLE_FILES[0]), "CQL update oracle")
    w = Writer()
    for prefix, seeds, changes, switches in VARIANTS:
        update_case(w, prefix, seeds, dict(CFG, **changes), settings=True, hid=16, updates=2,
                    **switches)
    w.dump(os.path.join(out_dir, ORACLE_FILES[1]), "CQL update variants oracle")
    w = Writer()
    forward_dynamics_case(w)
    w.dump(os.path.join(out_dir, ORACLE_FILES[2]), "CQL forward-dynamics oracle")


def read_arrays(path):
    """name -> (rows, cols) float64 array, from a file written by Writer."""
    out = {}
    with open(path) as f:
        lines = [ln for ln in f.read().splitlines() if ln and not ln.startswith("#")]
    for head, values in zip(lines[0::2], lines[1::2]):
        name, r, c = head.split()
        out[name] = np.array([float(v) for v in values.split()]).reshape(int(r), int(c))
    return out


def check(data_dir):
    """Regenerates every file and compares it with the one in data_dir value by value:
    same names and shapes, |new - old| <= CHECK_ATOL + CHECK_RTOL |old|. Returns 0 if all match."""
    import tempfile
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        generate(tmp)
        for name in ORACLE_FILES:
            new = read_arrays(os.path.join(tmp, name))
            old = read_arrays(os.path.join(data_dir, name))
            if new.keys() != old.keys():
                print(name, ": arrays differ:", sorted(set(new) ^ set(old))[:5])
                bad += 1
                continue
            worst = 0.0
            for key, a in new.items():
                b = old[key]
                if a.shape != b.shape:
                    print(name, key, ": shape", a.shape, "vs", b.shape)
                    bad += 1
                    continue
                ratio = np.abs(a - b) / (CHECK_ATOL + CHECK_RTOL * np.abs(b))
                worst = max(worst, float(np.max(ratio)))
                if np.any(ratio > 1):
                    print(name, key, ": max |diff|", float(np.max(np.abs(a - b))))
                    bad += 1
            print("%s: %d arrays, worst |diff| / tolerance %.3g" % (name, len(new), worst))
    return 0 if bad == 0 else 1


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    data_dir = os.path.join(here, "..", "tests", "data", "cql")
    if len(sys.argv) > 1 and sys.argv[1] == "--check":
        sys.exit(check(sys.argv[2] if len(sys.argv) > 2 else data_dir))
    generate(sys.argv[1] if len(sys.argv) > 1 else data_dir)


if __name__ == "__main__":
    main()
