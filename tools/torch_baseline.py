#!/usr/bin/python3
"""PyTorch (float32, CPU) speed baseline for synthrl's benchmarks, at the paper's sizes.

Each case times one complete training update written the way the reference PyTorch code does it:
  cql  one SAC+CQL(H) update (docs/reference.md section 6.1): obs 17, act 6, two 2x256 critics with
       soft targets, 2x256 tanh-Gaussian actor with learnable log-std scale/offset, batch 256,
       cql_n_actions 3 with importance sampling, automatic alpha, Safe-Q clamp, three Adam steps.
  fd   one forward-dynamics pre-training update (section 5): both critics' next-observation heads,
       summed MSE on a batch of 256 (s, a) -> s' drawn from index triples, one Adam step.
  dt   one Decision Transformer update (section 3, pre-trained variant): batch 64, K = 20
       (60 tokens), GPT-2 pre-LN blocks (3 layers, C = 128, 1 head, MLP 4C), dropout
       embd 0.1 / attn 0.1 / resid 0.2, wpe (1024 x 128) as the timestep table, action head tied
       to embed_action, masked action MSE, clip_grad_norm 0.25, AdamW with warm-up.
  gpt  one next-token pre-training update of the same GPT with V = 100 (section 2.1) on
       8 x 1024 tokens (reduced from the paper's 64), tied LM head, AdamW, warm-up schedule.
The models are written here from docs/reference.md (the golden-value oracles in tools/ use float64
and tiny sizes, so they are not reused). Nothing is compiled or scripted: plain eager PyTorch.

For every case and thread setting (torch.set_num_threads 1 and 2; with OpenBLAS under torch also
torch 1 + OpenBLAS 2) the script warms up, then times a fixed number of updates chosen to take
about --seconds, and reports updates per second. The best setting is the case's result. The
JSON also names the BLAS torch calls and its one-thread SGEMM GFLOP/s: Debian's torch uses the
system libblas.so.3, and netlib's reference BLAS there (~3 GFLOP/s) is no fair baseline.
Output: ONE JSON object on stdout, e.g.
  {"cql_updates_per_s": 17.6, "forward_dynamics_updates_per_s": ..., "dt_updates_per_s": ...,
   "threads": {"cql": {"1": ..., "2": ...}, ...}, "torch": "1.13.0", "blas": path,
   "sgemm_gflops_1thread": 80.0}

Usage: /usr/bin/python3 tools/torch_baseline.py [--cases cql,fd,dt[,gpt]] [--seconds 5]
"""
import argparse
import ctypes
import json
import math
import sys
import time
import warnings

import torch
import torch.nn as nn
import torch.nn.functional as F
from torch.distributions import Normal, TransformedDistribution
from torch.distributions.transforms import TanhTransform

OBS, ACT, HID, BATCH, N_ACT = 17, 6, 256, 256, 3  # HalfCheetah, paper networks and batch


# ------------------------------------------------------------------------------------------------
# CQL (sections 5 and 6.1)


class Critic(nn.Module):
    """concat(s, a) (.., 23) -> 256 -> 256 (ReLU) = h; Q head h -> 1, next-obs head h -> 17."""

    def __init__(self):
        super().__init__()
        self.fc0, self.fc1 = nn.Linear(OBS + ACT, HID), nn.Linear(HID, HID)
        self.last_fc_layer, self.hidden_to_next_obs = nn.Linear(HID, 1), nn.Linear(HID, OBS)
        for head in (self.last_fc_layer, self.hidden_to_next_obs):
            nn.init.xavier_uniform_(head.weight, gain=0.01)
            nn.init.zeros_(head.bias)

    def features(self, obs, act):
        if act.dim() == 3:  # obs (B, OBS) against act (B, n, ACT): repeat obs n times
            obs = obs.unsqueeze(1).expand(-1, act.shape[1], -1)
        return torch.relu(self.fc1(torch.relu(self.fc0(torch.cat([obs, act], dim=-1)))))

    def forward(self, obs, act):  # -> (B) or (B, n)
        return self.last_fc_layer(self.features(obs, act)).squeeze(-1)


class Policy(nn.Module):
    """obs (.., 17) -> 256 -> 256 -> (mean, raw log-std) (.., 2 x 6); tanh-Gaussian sample."""

    def __init__(self):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(OBS, HID), nn.ReLU(), nn.Linear(HID, HID), nn.ReLU(),
                                 nn.Linear(HID, 2 * ACT))
        nn.init.xavier_uniform_(self.net[-1].weight, gain=0.01)
        nn.init.zeros_(self.net[-1].bias)
        self.log_std_multiplier = nn.Parameter(torch.tensor(1.0))
        self.log_std_offset = nn.Parameter(torch.tensor(-1.0))

    def forward(self, obs, n=None):
        """Reparameterised sample: action (B, [n,] 6) and log pi (B, [n])."""
        if n is not None:
            obs = obs.unsqueeze(1).expand(-1, n, -1)
        mean, log_std = torch.split(self.net(obs), ACT, dim=-1)
        log_std = torch.clamp(self.log_std_multiplier * log_std + self.log_std_offset, -20.0, 2.0)
        dist = TransformedDistribution(Normal(mean, torch.exp(log_std)), TanhTransform(cache_size=1))
        action = dist.rsample()
        return action, dist.log_prob(action).sum(dim=-1)


def make_cql():
    """Returns a closure that performs one full CQL update on a fixed batch."""
    qf1, qf2, policy = Critic(), Critic(), Policy()
    tq1, tq2 = Critic(), Critic()
    tq1.load_state_dict(qf1.state_dict())
    tq2.load_state_dict(qf2.state_dict())
    log_alpha = nn.Parameter(torch.zeros(()))
    opt_alpha = torch.optim.Adam([log_alpha], lr=3e-4)
    opt_pi = torch.optim.Adam(policy.parameters(), lr=3e-4)
    opt_q = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), lr=3e-4)
    q_params = list(qf1.parameters()) + list(qf2.parameters())
    t_params = list(tq1.parameters()) + list(tq2.parameters())
    obs, nobs = torch.randn(BATCH, OBS), torch.randn(BATCH, OBS)  # (B, 17)
    act = torch.empty(BATCH, ACT).uniform_(-0.999, 0.999)  # (B, 6)
    rew, done = torch.rand(BATCH), torch.zeros(BATCH)  # (B)
    gamma, tau, q_max, min_q_weight, target_entropy = 0.99, 5e-3, 100.0, 5.0, -float(ACT)
    random_density = math.log(0.5 ** ACT)

    def update():
        new_act, log_pi = policy(obs)  # (B, 6), (B)
        alpha_loss = -(log_alpha * (log_pi + target_entropy).detach()).mean()
        alpha = log_alpha.exp()
        policy_loss = (alpha * log_pi - torch.min(qf1(obs, new_act), qf2(obs, new_act))).mean()
        q1_pred, q2_pred = qf1(obs, act), qf2(obs, act)  # (B)
        with torch.no_grad():  # Safe-Q clamped bootstrap target (B)
            next_act, _ = policy(nobs)
            y = torch.clamp(torch.min(tq1(nobs, next_act), tq2(nobs, next_act)), max=q_max)
            td = rew + (1.0 - done) * gamma * y
        with torch.no_grad():  # CQL actions: (B, n, 6) uniform, pi(s), pi(s'); log-probs (B, n)
            rand_act = torch.empty(BATCH, N_ACT, ACT).uniform_(-1.0, 1.0)
            cur_act, cur_lp = policy(obs, N_ACT)
            nxt_act, nxt_lp = policy(nobs, N_ACT)
        qf_loss = F.mse_loss(q1_pred, td) + F.mse_loss(q2_pred, td)
        for qf, pred in ((qf1, q1_pred), (qf2, q2_pred)):  # everything evaluated at s
            cat = torch.cat([qf(obs, rand_act) - random_density, qf(obs, nxt_act) - nxt_lp,
                             qf(obs, cur_act) - cur_lp], dim=1)  # (B, 3n)
            qf_loss = qf_loss + min_q_weight * (torch.logsumexp(cat, dim=1) - pred).mean()
        opt_alpha.zero_grad()
        alpha_loss.backward()
        opt_alpha.step()
        opt_pi.zero_grad()
        policy_loss.backward()
        opt_pi.step()
        opt_q.zero_grad()  # drops the policy loss's gradients in the critics
        qf_loss.backward()
        opt_q.step()
        with torch.no_grad():
            for pt, ps in zip(t_params, q_params):
                pt.mul_(1.0 - tau).add_(ps, alpha=tau)

    return update


def make_fd():
    """One forward-dynamics update: index triples (N = 100k) -> tables (100 x 17, 100 x 6)."""
    qf1, qf2 = Critic(), Critic()
    opt = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), lr=3e-4)
    n, n_s, n_a = 100000, 100, 100
    s_idx, a_idx, s2_idx = (torch.randint(k, (n,)) for k in (n_s, n_a, n_s))
    s_tab, a_tab = torch.rand(n_s, OBS) * 2 - 1, torch.rand(n_a, ACT) * 2 - 1

    def update():
        i = torch.randint(n, (BATCH,))  # uniform with replacement
        s, a, s2 = s_tab[s_idx[i]], a_tab[a_idx[i]], s_tab[s2_idx[i]]  # (B, 17), (B, 6), (B, 17)
        loss = (F.mse_loss(qf1.hidden_to_next_obs(qf1.features(s, a)), s2) +
                F.mse_loss(qf2.hidden_to_next_obs(qf2.features(s, a)), s2))
        opt.zero_grad()
        loss.backward()
        opt.step()

    return update


# ------------------------------------------------------------------------------------------------
# GPT-2 pre-LN stack (sections 2 and 3)

C, N_LAYER, N_POS = 128, 3, 1024


class Block(nn.Module):
    """x + Attn(LN1(x)); x + MLP(LN2(x)). Causal single-head attention, MLP C -> 4C -> C."""

    def __init__(self, resid_pdrop, act):
        super().__init__()
        self.ln_1, self.ln_2 = nn.LayerNorm(C, eps=1e-5), nn.LayerNorm(C, eps=1e-5)
        self.c_attn, self.c_proj = nn.Linear(C, 3 * C), nn.Linear(C, C)
        self.c_fc, self.mlp_proj = nn.Linear(C, 4 * C), nn.Linear(4 * C, C)
        self.attn_drop, self.resid_drop = nn.Dropout(0.1), nn.Dropout(resid_pdrop)
        self.act = act

    def forward(self, x, bias):
        """x (B, T, C); bias (B, T, T) or (T, T): 0 where attention is allowed, -1e4 elsewhere."""
        q, k, v = self.c_attn(self.ln_1(x)).split(C, dim=2)  # (B, T, C) each (one head)
        att = (q @ k.transpose(1, 2)) / math.sqrt(C) + bias  # (B, T, T)
        att = self.attn_drop(torch.softmax(att, dim=-1))
        x = x + self.resid_drop(self.c_proj(att @ v))
        return x + self.resid_drop(self.mlp_proj(self.act(self.c_fc(self.ln_2(x)))))


class Gpt(nn.Module):
    def __init__(self, resid_pdrop, act):
        super().__init__()
        self.wpe = nn.Embedding(N_POS, C)
        self.h = nn.ModuleList(Block(resid_pdrop, act) for _ in range(N_LAYER))
        self.ln_f = nn.LayerNorm(C, eps=1e-5)
        for m in self.modules():  # GPT-2 init
            if isinstance(m, (nn.Linear, nn.Embedding)):
                nn.init.normal_(m.weight, std=0.02)
            if isinstance(m, nn.Linear):
                nn.init.zeros_(m.bias)
        for b in self.h:
            for proj in (b.c_proj, b.mlp_proj):
                nn.init.normal_(proj.weight, std=0.02 / math.sqrt(2 * N_LAYER))

    def forward(self, x, bias):
        for block in self.h:
            x = block(x, bias)
        return self.ln_f(x)


def causal_bias(t):  # (T, T): 0 on and below the diagonal, -1e4 above
    return torch.triu(torch.full((t, t), -1e4), diagonal=1)


def warmup_scheduler(opt, warmup):
    return torch.optim.lr_scheduler.LambdaLR(opt, lambda k: min((k + 1) / warmup, 1.0))


def make_dt(act):
    """One DT update: sample 64 windows of K = 20 steps, forward, masked MSE, backward, clip, AdamW."""
    B, K, SD, AD = 64, 20, OBS, ACT
    gpt = Gpt(0.2, act)
    embed_return, embed_state, embed_action = nn.Linear(1, C), nn.Linear(SD, C), nn.Linear(AD, C)
    embed_ln, embd_drop = nn.LayerNorm(C), nn.Dropout(0.1)
    modules = [gpt, embed_return, embed_state, embed_action, embed_ln]
    params = [p for m in modules for p in m.parameters()] + [gpt.wpe.weight]  # wpe twice (quirk)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        opt = torch.optim.AdamW(params, lr=1e-4, weight_decay=1e-4, eps=1e-6)
    sched = warmup_scheduler(opt, 5000)
    unique = [p for m in modules for p in m.parameters()]
    # Data: 100 episodes x 1000 steps of random states (normalised), actions, RTG / 1000.
    n_ep, ep_len = 100, 1000
    states, actions = torch.randn(n_ep, ep_len, SD), torch.rand(n_ep, ep_len, AD) * 2 - 1
    rtg = torch.rand(n_ep, ep_len, 1)
    bias = causal_bias(3 * K)  # (3K, 3K)

    def update():
        ep = torch.randint(n_ep, (B,))  # equal lengths: length-weighted = uniform
        start = torch.randint(ep_len, (B,))  # window [si, si + K) clipped at the episode end
        t = start[:, None] + torch.arange(K)[None]  # (B, K) timesteps
        n = (ep_len - start).clamp(max=K)  # valid steps per window
        pad = K - n
        idx = (t - pad[:, None]).clamp(min=0, max=ep_len - 1)  # left-padded gather
        mask = (torch.arange(K)[None] >= pad[:, None]).float()  # (B, K)
        m = mask[..., None]
        s = states[ep[:, None], idx] * m  # (B, K, 17)
        a = actions[ep[:, None], idx] * m + (1 - m) * -10.0  # (B, K, 6)
        r = rtg[ep[:, None], idx] * m  # (B, K, 1)
        ts = ((t - pad[:, None]) * mask.long()).clamp(max=999)  # (B, K)
        tok = torch.stack((embed_return(r), embed_state(s), embed_action(a)), dim=2)  # (B, K, 3, C)
        tok = embed_ln(tok.reshape(B, 3 * K, C)) + gpt.wpe(ts).repeat_interleave(3, dim=1)
        key = (1.0 - mask.repeat_interleave(3, dim=1)) * -10000.0  # (B, 3K)
        h = gpt(embd_drop(tok), bias + key[:, None, :])  # (B, 3K, C)
        pred = torch.tanh(h.reshape(B, K, 3, C)[:, :, 1] @ embed_action.weight)  # (B, K, 6)
        sel = mask.reshape(-1) > 0
        loss = ((pred.reshape(-1, AD)[sel] - a.reshape(-1, AD)[sel]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(unique, 0.25)
        opt.step()
        sched.step()

    return update


def make_gpt(act, batch=8, seq=1024, vocab=100):
    """One next-token update on (batch, seq) tokens; tied head (V x C), AdamW eps 1e-6, wd 0.01."""
    gpt, wte = Gpt(0.1, act), nn.Embedding(vocab, C)
    nn.init.normal_(wte.weight, std=0.02)
    drop = nn.Dropout(0.1)
    opt = torch.optim.AdamW(list(gpt.parameters()) + [wte.weight], lr=3e-4, weight_decay=0.01,
                            eps=1e-6)
    sched = warmup_scheduler(opt, 5000)
    tokens = torch.randint(vocab, (batch, seq))  # (B, T)
    bias, pos = causal_bias(seq), torch.arange(seq)

    def update():
        h = gpt(drop(wte(tokens) + gpt.wpe(pos)[None]), bias)  # (B, T, C)
        logits = h @ wte.weight.t()  # (B, T, V)
        loss = F.cross_entropy(logits[:, :-1].reshape(-1, vocab), tokens[:, 1:].reshape(-1))
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()

    return update


# ------------------------------------------------------------------------------------------------


def blas_library():
    """Path of the BLAS that torch's matrix products call (Debian's torch uses the system
    libblas.so.3: netlib's reference BLAS unless OpenBLAS/BLIS is the selected alternative)."""
    with open("/proc/self/maps") as f:
        paths = {line.split()[-1] for line in f if "libblas" in line or "openblas" in line}
    return sorted(paths)[0] if paths else "unknown"


def set_threads(n_torch, n_blas, blas):
    """torch.set_num_threads does not reach a BLAS that torch was not built against (Debian's torch
    calls libblas.so.3), so OpenBLAS gets its own count. Returns False if the BLAS has no threads."""
    torch.set_num_threads(n_torch)
    try:
        ctypes.CDLL(blas).openblas_set_num_threads(n_blas)
        return True
    except (OSError, AttributeError):
        return False


def sgemm_gflops():
    """One thread, (1024 x 256) @ (256 x 256) float: tells a reference BLAS (~3) from a tuned one."""
    a, b = torch.randn(1024, 256), torch.randn(256, 256)
    for _ in range(3):
        a @ b
    t0 = time.perf_counter()
    for _ in range(20):
        a @ b
    return 2 * 1024 * 256 * 256 * 20 / (time.perf_counter() - t0) * 1e-9


def rate(update, seconds):
    """Warm up (>= 2 updates, >= 0.1 s), then time n updates sized to take about `seconds`."""
    t0, k = time.perf_counter(), 0
    while k < 2 or time.perf_counter() - t0 < min(0.1 * seconds, 1.0):
        update()
        k += 1
    n = max(2, int(round(seconds * k / (time.perf_counter() - t0))))
    t0 = time.perf_counter()
    for _ in range(n):
        update()
    return n / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default="cql,fd,dt", help="comma list of cql, fd, dt, gpt")
    ap.add_argument("--seconds", type=float, default=5.0, help="timed seconds per case and thread count")
    ap.add_argument("--threads", default="1,2", help="torch thread counts to try")
    ap.add_argument("--gelu", action="store_true", help="GELU in the MLP (default ReLU, as the paper)")
    args = ap.parse_args()
    makers = {"cql": make_cql, "fd": make_fd, "dt": lambda: make_dt(F.gelu if args.gelu else torch.relu),
              "gpt": lambda: make_gpt(F.gelu if args.gelu else torch.relu)}
    keys = {"cql": "cql_updates_per_s", "fd": "forward_dynamics_updates_per_s",
            "dt": "dt_updates_per_s", "gpt": "gpt_updates_per_s"}
    cases = [c for c in args.cases.split(",") if c]
    bad = [c for c in cases if c not in makers]
    if bad or args.seconds <= 0:
        sys.exit("torch_baseline: unknown case %s or --seconds <= 0 (got %s)" % (bad, args.seconds))
    threads = [int(t) for t in args.threads.split(",")]
    blas = blas_library()
    threaded_blas = set_threads(1, 1, blas)
    # Thread settings tried: "N" = torch and BLAS both N; with OpenBLAS also "1+blasN" (torch 1,
    # BLAS N), because OpenBLAS's threads and torch's OpenMP threads together oversubscribe 2 cores.
    configs = [(str(n), n, n) for n in threads]
    if threaded_blas and max(threads) > 1:
        configs.append(("1+blas%d" % max(threads), 1, max(threads)))
    out = {"threads": {}, "torch": torch.__version__, "seconds": args.seconds, "blas": blas,
           "sgemm_gflops_1thread": round(sgemm_gflops(), 2)}
    for case in cases:
        out["threads"][case] = {}
        for name, n_torch, n_blas in configs:
            set_threads(n_torch, n_blas, blas)
            torch.manual_seed(0)
            out["threads"][case][name] = round(rate(makers[case](), args.seconds), 4)
        out[keys[case]] = max(out["threads"][case].values())
    print(json.dumps(out))


if __name__ == "__main__":
    main()
