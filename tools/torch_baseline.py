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
and tiny sizes, so they are not reused). Eager PyTorch, float32, no TorchScript (torch.compile
only as the variant compile).

Every case is timed at every thread setting and variant (--threads, --variants). Thread settings:
  default  the counts torch and OpenBLAS start with in this environment (OMP_NUM_THREADS,
           OPENBLAS_NUM_THREADS or their own defaults); torch.set_num_threads does not reach a
           BLAS torch was not built against (Debian's torch calls libblas.so.3), so OpenBLAS's
           count is set through openblas_set_num_threads
  N        torch N threads, OpenBLAS N threads
  N+blasM  torch N threads, OpenBLAS M threads (only with OpenBLAS under torch)
Variants, all doing the same update (same losses, gradients and optimizer arithmetic):
  eager         the update as written above (torch's default optimizer code, one tensor at a time)
  foreach       Adam/AdamW(foreach=True) and the soft target update as torch._foreach_* calls
  lean          zero_grad(set_to_none=True); torch.inference_mode instead of no_grad where its
                tensors are not saved for backward (CQL's sampled actions; the bootstrap target
                is saved by mse_loss, so it stays under no_grad); random draws and batch gathers
                into preallocated contiguous buffers (out=, in place)
  foreach+lean  both
  fused, fused+lean  Adam/AdamW(fused=True), where this torch has fused optimizers on the CPU
  compile       torch.compile of the eager update, where torch.compile works here (offline)
A variant this torch cannot run is not timed; the JSON says why ("unavailable"). The foreach and
fused kernels step a whole tensor list at once, so DT's wpe, listed twice in its AdamW (the
reference's quirk: two steps per update, one after the other), goes to a second optimizer that
shares the first one's state and steps after it, which is the same arithmetic in the same order.
For each setting the script warms up, then times a fixed number of updates chosen to take about
--seconds, and reports updates per second (a setting whose warm-up runs at under a quarter of the
case's best so far is not timed further: its warm-up rate is reported); a case's result is its
best setting. --interop N calls torch.set_num_interop_threads(N) first. The JSON also names the
BLAS torch calls, OpenBLAS's core type (the kernel set it chose, or the one OPENBLAS_CORETYPE
forced) and its one-thread SGEMM GFLOP/s: Debian's torch uses the system libblas.so.3, and
netlib's reference BLAS there (~3 GFLOP/s) is no fair baseline.
Output: ONE JSON object on stdout, e.g.
  {"cql_updates_per_s": 17.6, "forward_dynamics_updates_per_s": ..., "dt_updates_per_s": ...,
   "rates": {"cql": {"eager@1": ..., "foreach+lean@1+blas2": ..., ...}, ...},
   "threads_default": {"torch": 1, "blas": 2, "interop": 1, "same_as": "1+blas2"},
   "unavailable": {"fused": "...", "compile": "..."}, "torch": "1.13.0", "blas": path,
   "blas_core": "SkylakeX", "sgemm_gflops_1thread": 80.0, "seconds": 5.0}
--probe prints only {"torch", "torch_threads" (torch's thread count at start), "blas", "blas_core",
"sgemm_gflops_1thread"} (blas_core null when the BLAS is not OpenBLAS).

Usage: /usr/bin/python3 tools/torch_baseline.py [--cases cql,fd,dt[,gpt]] [--seconds 5]
           [--threads default,1,2,2+blas1,1+blas2] [--variants all] [--interop N] [--probe]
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


class Variant:
    """How an update is run (not what it computes): opt "default" (torch's one-tensor-at-a-time
    optimizer code), "foreach" or "fused"; lean: set_to_none, inference_mode where legal and
    preallocated buffers (module docstring)."""

    def __init__(self, opt="default", lean=False):
        self.opt, self.lean = opt, lean


EAGER = Variant()


def optimizers(cls, params, variant, **kw):
    """[cls(params, **kw)] for the default code; with foreach/fused kernels one optimizer per
    listing of a tensor listed more than once (the k-th listings go to the k-th optimizer, all
    sharing the first one's state), so that stepping them in order repeats the default code's
    arithmetic: it steps the list one tensor after the other."""
    if variant.opt == "default":
        return [cls(params, **kw)]
    lists, seen = [], {}
    for p in params:  # tensors hash by identity
        k = seen.get(p, 0)
        seen[p] = k + 1
        if k == len(lists):
            lists.append([])
        lists[k].append(p)
    opts = [cls(ps, **kw, **{variant.opt: True}) for ps in lists]
    for o in opts[1:]:
        o.state = opts[0].state
    return opts


def step(opts):
    for o in opts:
        o.step()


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
        dist = TransformedDistribution(Normal(mean, torch.exp(log_std)),
                                       TanhTransform(cache_size=1))
        action = dist.rsample()
        return action, dist.log_prob(action).sum(dim=-1)


def make_cql(variant=EAGER):
    """Returns a closure that performs one full CQL update on a fixed batch."""
    qf1, qf2, policy = Critic(), Critic(), Policy()
    tq1, tq2 = Critic(), Critic()
    tq1.load_state_dict(qf1.state_dict())
    tq2.load_state_dict(qf2.state_dict())
    log_alpha = nn.Parameter(torch.zeros(()))
    opt_alpha = optimizers(torch.optim.Adam, [log_alpha], variant, lr=3e-4)
    opt_pi = optimizers(torch.optim.Adam, list(policy.parameters()), variant, lr=3e-4)
    opt_q = optimizers(torch.optim.Adam, list(qf1.parameters()) + list(qf2.parameters()), variant,
                       lr=3e-4)
    q_params = list(qf1.parameters()) + list(qf2.parameters())
    t_params = list(tq1.parameters()) + list(tq2.parameters())
    obs, nobs = torch.randn(BATCH, OBS), torch.randn(BATCH, OBS)  # (B, 17)
    act = torch.empty(BATCH, ACT).uniform_(-0.999, 0.999)  # (B, 6)
    rew, done = torch.rand(BATCH), torch.zeros(BATCH)  # (B)
    gamma, tau, q_max, min_q_weight, target_entropy = 0.99, 5e-3, 100.0, 5.0, -float(ACT)
    random_density = math.log(0.5 ** ACT)
    lean, foreach = variant.lean, variant.opt != "default"
    # lean: the sampled CQL actions are only concatenated and subtracted (nothing saves them for
    # backward), so inference mode is legal there; the target td is saved by mse_loss.
    sample_mode = torch.inference_mode if lean else torch.no_grad
    rand_buf = torch.empty(BATCH, N_ACT, ACT)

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
        with sample_mode():  # CQL actions: (B, n, 6) uniform, pi(s), pi(s'); log-probs (B, n)
            if lean:
                rand_act = rand_buf.uniform_(-1.0, 1.0)
            else:
                rand_act = torch.empty(BATCH, N_ACT, ACT).uniform_(-1.0, 1.0)
            cur_act, cur_lp = policy(obs, N_ACT)
            nxt_act, nxt_lp = policy(nobs, N_ACT)
        qf_loss = F.mse_loss(q1_pred, td) + F.mse_loss(q2_pred, td)
        for qf, pred in ((qf1, q1_pred), (qf2, q2_pred)):  # everything evaluated at s
            cat = torch.cat([qf(obs, rand_act) - random_density, qf(obs, nxt_act) - nxt_lp,
                             qf(obs, cur_act) - cur_lp], dim=1)  # (B, 3n)
            qf_loss = qf_loss + min_q_weight * (torch.logsumexp(cat, dim=1) - pred).mean()
        opt_alpha[0].zero_grad(set_to_none=lean)
        alpha_loss.backward()
        step(opt_alpha)
        opt_pi[0].zero_grad(set_to_none=lean)
        policy_loss.backward()
        step(opt_pi)
        opt_q[0].zero_grad(set_to_none=lean)  # drops the policy loss's gradients in the critics
        qf_loss.backward()
        step(opt_q)
        with torch.no_grad():
            if foreach:
                torch._foreach_mul_(t_params, 1.0 - tau)
                torch._foreach_add_(t_params, q_params, alpha=tau)
            else:
                for pt, ps in zip(t_params, q_params):
                    pt.mul_(1.0 - tau).add_(ps, alpha=tau)

    return update


def make_fd(variant=EAGER):
    """One forward-dynamics update: index triples (N = 100k) -> tables (100 x 17, 100 x 6)."""
    qf1, qf2 = Critic(), Critic()
    opt = optimizers(torch.optim.Adam, list(qf1.parameters()) + list(qf2.parameters()), variant,
                     lr=3e-4)
    n, n_s, n_a = 100000, 100, 100
    s_idx, a_idx, s2_idx = (torch.randint(k, (n,)) for k in (n_s, n_a, n_s))
    s_tab, a_tab = torch.rand(n_s, OBS) * 2 - 1, torch.rand(n_a, ACT) * 2 - 1
    lean = variant.lean
    i_buf, si_buf, ai_buf, s2i_buf = (torch.empty(BATCH, dtype=torch.long) for _ in range(4))
    s_buf, a_buf, s2_buf = torch.empty(BATCH, OBS), torch.empty(BATCH, ACT), torch.empty(BATCH, OBS)

    def update():
        if lean:  # the same draws and rows, gathered into the buffers
            i = torch.randint(n, (BATCH,), out=i_buf)
            s = torch.index_select(s_tab, 0, torch.index_select(s_idx, 0, i, out=si_buf), out=s_buf)
            a = torch.index_select(a_tab, 0, torch.index_select(a_idx, 0, i, out=ai_buf), out=a_buf)
            s2 = torch.index_select(s_tab, 0, torch.index_select(s2_idx, 0, i, out=s2i_buf),
                                    out=s2_buf)
        else:
            i = torch.randint(n, (BATCH,))  # uniform with replacement
            s, a, s2 = s_tab[s_idx[i]], a_tab[a_idx[i]], s_tab[s2_idx[i]]  # (B, 17/6/17)
        loss = (F.mse_loss(qf1.hidden_to_next_obs(qf1.features(s, a)), s2) +
                F.mse_loss(qf2.hidden_to_next_obs(qf2.features(s, a)), s2))
        opt[0].zero_grad(set_to_none=lean)
        loss.backward()
        step(opt)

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


def make_dt(act, variant=EAGER):
    """One DT update: 64 windows of K = 20 steps, forward, masked MSE, backward, clip, AdamW."""
    B, K, SD, AD = 64, 20, OBS, ACT
    gpt = Gpt(0.2, act)
    embed_return, embed_state, embed_action = nn.Linear(1, C), nn.Linear(SD, C), nn.Linear(AD, C)
    embed_ln, embd_drop = nn.LayerNorm(C), nn.Dropout(0.1)
    modules = [gpt, embed_return, embed_state, embed_action, embed_ln]
    params = [p for m in modules for p in m.parameters()] + [gpt.wpe.weight]  # wpe twice (quirk)
    with warnings.catch_warnings():  # torch warns about the duplicate
        warnings.simplefilter("ignore")
        opt = optimizers(torch.optim.AdamW, params, variant, lr=1e-4, weight_decay=1e-4, eps=1e-6)
    scheds = [warmup_scheduler(o, 5000) for o in opt]
    unique = [p for m in modules for p in m.parameters()]
    # Data: 100 episodes x 1000 steps of random states (normalised), actions, RTG / 1000.
    n_ep, ep_len = 100, 1000
    states, actions = torch.randn(n_ep, ep_len, SD), torch.rand(n_ep, ep_len, AD) * 2 - 1
    rtg = torch.rand(n_ep, ep_len, 1)
    bias = causal_bias(3 * K)  # (3K, 3K)
    lean = variant.lean
    steps = torch.arange(K)
    ep_buf, start_buf = torch.empty(B, dtype=torch.long), torch.empty(B, dtype=torch.long)
    flat = [x.reshape(n_ep * ep_len, -1) for x in (states, actions, rtg)]
    bufs = [torch.empty(B * K, x.shape[1]) for x in flat]

    def update():
        if lean:
            ep = torch.randint(n_ep, (B,), out=ep_buf)
            start = torch.randint(ep_len, (B,), out=start_buf)
        else:
            ep = torch.randint(n_ep, (B,))  # equal lengths: length-weighted = uniform
            start = torch.randint(ep_len, (B,))  # window [si, si + K) clipped at the episode end
        t = start[:, None] + (steps if lean else torch.arange(K))[None]  # (B, K) timesteps
        n = (ep_len - start).clamp(max=K)  # valid steps per window
        pad = K - n
        idx = (t - pad[:, None]).clamp(min=0, max=ep_len - 1)  # left-padded gather
        mask = ((steps if lean else torch.arange(K))[None] >= pad[:, None]).float()  # (B, K)
        m = mask[..., None]
        if lean:  # the same rows into the buffers; masked in place (m is 0 or 1: same values)
            rows = (ep[:, None] * ep_len + idx).reshape(-1)
            s, a, r = (torch.index_select(x, 0, rows, out=buf).view(B, K, -1)
                       for x, buf in zip(flat, bufs))
            s.mul_(m)
            a.mul_(m).add_((1 - m) * -10.0)
            r.mul_(m)
        else:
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
        opt[0].zero_grad(set_to_none=lean)
        loss.backward()
        nn.utils.clip_grad_norm_(unique, 0.25)
        step(opt)
        for sched in scheds:
            sched.step()

    return update


def make_gpt(act, variant=EAGER, batch=8, seq=1024, vocab=100):
    """One next-token update on (batch, seq) tokens; tied head (V x C), AdamW eps 1e-6, wd 0.01."""
    gpt, wte = Gpt(0.1, act), nn.Embedding(vocab, C)
    nn.init.normal_(wte.weight, std=0.02)
    drop = nn.Dropout(0.1)
    opt = optimizers(torch.optim.AdamW, list(gpt.parameters()) + [wte.weight], variant, lr=3e-4,
                     weight_decay=0.01, eps=1e-6)
    scheds = [warmup_scheduler(o, 5000) for o in opt]
    lean = variant.lean
    tokens = torch.randint(vocab, (batch, seq))  # (B, T)
    bias, pos = causal_bias(seq), torch.arange(seq)

    def update():
        h = gpt(drop(wte(tokens) + gpt.wpe(pos)[None]), bias)  # (B, T, C)
        logits = h @ wte.weight.t()  # (B, T, V)
        loss = F.cross_entropy(logits[:, :-1].reshape(-1, vocab), tokens[:, 1:].reshape(-1))
        opt[0].zero_grad(set_to_none=lean)
        loss.backward()
        step(opt)
        for sched in scheds:
            sched.step()

    return update


# ------------------------------------------------------------------------------------------------


def blas_library():
    """Path of the BLAS that torch's matrix products call (Debian's torch uses the system
    libblas.so.3: netlib's reference BLAS unless OpenBLAS/BLIS is the selected alternative)."""
    with open("/proc/self/maps") as f:
        paths = {line.split()[-1] for line in f if "libblas" in line or "openblas" in line}
    return sorted(paths)[0] if paths else "unknown"


def openblas_core(blas):
    """OpenBLAS's core type ("SkylakeX", "Haswell", ...), or None for another BLAS."""
    try:
        name = ctypes.CDLL(blas).openblas_get_corename
    except (OSError, AttributeError):
        return None
    name.restype = ctypes.c_char_p
    return name().decode()


def openblas(blas):
    """The OpenBLAS library torch's BLAS is, or None."""
    try:
        lib = ctypes.CDLL(blas)
    except OSError:
        return None
    ok = hasattr(lib, "openblas_set_num_threads") and hasattr(lib, "openblas_get_num_threads")
    return lib if ok else None


def set_threads(n_torch, n_blas, blas):
    """torch.set_num_threads does not reach a BLAS that torch was not built against (Debian's torch
    calls libblas.so.3), so OpenBLAS gets its own count (n_blas None: left as it is)."""
    torch.set_num_threads(n_torch)
    lib = openblas(blas)
    if lib is not None and n_blas is not None:
        lib.openblas_set_num_threads(n_blas)


def parse_threads(name, default, threaded_blas):
    """"default" | "N" | "N+blasM" -> (torch threads, BLAS threads), or None if not applicable."""
    if name == "default":
        return default
    torch_n, _, blas_n = name.partition("+blas")
    if not torch_n.isdigit() or int(torch_n) < 1 or (blas_n and not blas_n.isdigit()):
        sys.exit("torch_baseline: --threads wants default, N or N+blasM (got %s)" % name)
    if blas_n and not threaded_blas:
        return None  # another BLAS than OpenBLAS: its thread count is not ours to set
    return int(torch_n), int(blas_n or torch_n) if threaded_blas else None


def first_line(e):
    return str(e).splitlines()[0] if str(e) else type(e).__name__


def fused_unavailable():
    """None if Adam and AdamW run with fused=True on CPU tensors here, else why not."""
    why = []
    for cls in (torch.optim.Adam, torch.optim.AdamW):
        p = nn.Parameter(torch.zeros(4))
        try:
            opt = cls([p], fused=True)
            p.grad = torch.ones(4)
            opt.step()
        except Exception as e:  # noqa: BLE001 (TypeError: no such argument, RuntimeError: CUDA)
            why.append("%s: %s" % (cls.__name__, first_line(e)))
    return "; ".join(why) or None


def compile_unavailable():
    """None if torch.compile compiles and runs a function here (offline), else why not."""
    if not hasattr(torch, "compile"):
        return "torch %s has no torch.compile (PyTorch 2.0 added it)" % torch.__version__
    try:
        f = torch.compile(lambda x: torch.relu(x) * 2.0 + 1.0)
        f(torch.randn(64))
    except Exception as e:  # noqa: BLE001 (no backend or no compiler: any failure counts)
        return "torch.compile fails here: %s" % first_line(e)
    return None


VARIANTS = {"eager": ("default", False), "foreach": ("foreach", False), "lean": ("default", True),
            "foreach+lean": ("foreach", True), "fused": ("fused", False),
            "fused+lean": ("fused", True), "compile": ("default", False)}


def sgemm_gflops():
    """One thread, (1024 x 256) @ (256 x 256) float, best of 5 x 10 products: a reference BLAS
    (~3) or a tuned one."""
    a, b = torch.randn(1024, 256), torch.randn(256, 256)
    for _ in range(3):
        a @ b
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(10):
            a @ b
        best = min(best, time.perf_counter() - t0)
    return 2 * 1024 * 256 * 256 * 10 / best * 1e-9


def rate(update, seconds, floor=0.0, compiled=False):
    """Warm up (>= 2 updates, >= 0.1 s; a compiled update first compiles, untimed), then time n
    updates sized to take about `seconds`. A setting whose warm-up runs below `floor` updates/s
    is hopeless and returns its warm-up rate at once (on a loaded machine torch's spinning
    OpenMP threads can make an update 50x slower)."""
    if compiled:
        update()
    t0, k = time.perf_counter(), 0
    while k < 2 or time.perf_counter() - t0 < min(0.1 * seconds, 1.0):
        update()
        k += 1
        if k / (time.perf_counter() - t0) < floor:
            return k / (time.perf_counter() - t0)
    n = max(2, int(round(seconds * k / (time.perf_counter() - t0))))
    t0 = time.perf_counter()
    for _ in range(n):
        update()
    return n / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default="cql,fd,dt", help="comma list of cql, fd, dt, gpt")
    ap.add_argument("--seconds", type=float, default=5.0, help="timed seconds per case and setting")
    ap.add_argument("--threads", default="default,1,2,2+blas1,1+blas2",
                    help="thread settings to try: default, N (torch and BLAS), N+blasM")
    ap.add_argument("--variants", default="all",
                    help="comma list of %s, or all (those this torch runs)" % ", ".join(VARIANTS))
    ap.add_argument("--interop", type=int, help="torch.set_num_interop_threads first")
    ap.add_argument("--gelu", action="store_true",
                    help="GELU in the MLP (default ReLU, as the paper)")
    ap.add_argument("--probe", action="store_true",
                    help="print torch, BLAS, OpenBLAS core type and one-thread SGEMM only")
    args = ap.parse_args()
    act = F.gelu if args.gelu else torch.relu
    makers = {"cql": make_cql, "fd": make_fd, "dt": lambda v: make_dt(act, v),
              "gpt": lambda v: make_gpt(act, v)}
    keys = {"cql": "cql_updates_per_s", "fd": "forward_dynamics_updates_per_s",
            "dt": "dt_updates_per_s", "gpt": "gpt_updates_per_s"}
    cases = [c for c in args.cases.split(",") if c]
    bad = [c for c in cases if c not in makers]
    if bad or not cases or not args.seconds > 0:
        sys.exit("torch_baseline: unknown case %s or --seconds <= 0 (got %s)" % (bad, args.seconds))
    wanted = list(VARIANTS) if args.variants == "all" else args.variants.split(",")
    if [v for v in wanted if v not in VARIANTS] or not wanted:
        sys.exit("torch_baseline: --variants wants a comma list of %s or all (got %s)"
                 % (", ".join(VARIANTS), args.variants))
    if args.interop is not None:
        if args.interop < 1:
            sys.exit("torch_baseline: --interop wants N >= 1 (got %d)" % args.interop)
        torch.set_num_interop_threads(args.interop)
    blas = blas_library()
    lib = openblas(blas)
    if args.probe:
        torch_threads = torch.get_num_threads()
        set_threads(1, 1 if lib else None, blas)
        print(json.dumps({"torch": torch.__version__, "torch_threads": torch_threads,
                          "blas": blas, "blas_core": openblas_core(blas),
                          "sgemm_gflops_1thread": round(sgemm_gflops(), 2)}))
        return
    # The counts this process started with, before anything below sets them.
    default = (torch.get_num_threads(), lib.openblas_get_num_threads() if lib else None)
    unavailable = {"fused": fused_unavailable(), "compile": compile_unavailable()}
    unavailable = {k: v for k, v in unavailable.items() if v}
    variants = [v for v in wanted
                if not ("fused" in v and "fused" in unavailable)
                and not (v == "compile" and "compile" in unavailable)]
    configs = {}  # name -> (torch threads, BLAS threads)
    for name in [t for t in args.threads.split(",") if t]:
        pair = parse_threads(name, default, lib is not None)
        if pair is not None:
            configs[name] = pair
    if not configs:
        sys.exit("torch_baseline: no thread setting applies (got --threads %s)" % args.threads)
    # "default" equal to another setting is timed once, under the other's name.
    same_as = next((n for n, pair in configs.items() if n != "default" and pair == default), None)
    if same_as and "default" in configs:
        del configs["default"]
    set_threads(1, 1 if lib else None, blas)  # the SGEMM probe is one thread
    out = {"torch": torch.__version__, "seconds": args.seconds, "blas": blas,
           "blas_core": openblas_core(blas), "sgemm_gflops_1thread": round(sgemm_gflops(), 2),
           "threads_default": {"torch": default[0], "blas": default[1],
                               "interop": torch.get_num_interop_threads(), "same_as": same_as},
           "unavailable": unavailable, "variants": variants, "rates": {}}
    for case in cases:
        rates = out["rates"][case] = {}
        for name, (n_torch, n_blas) in configs.items():
            set_threads(n_torch, n_blas, blas)
            for v in variants:
                torch.manual_seed(0)
                update = makers[case](Variant(*VARIANTS[v]))
                if v == "compile":
                    update = torch.compile(update)
                floor = max(rates.values(), default=0.0) / 4  # under a quarter of the best: cut
                rates["%s@%s" % (v, name)] = round(rate(update, args.seconds, floor,
                                                        v == "compile"), 4)
        out[keys[case]] = max(rates.values())
    print(json.dumps(out))


if __name__ == "__main__":
    main()
