#!/usr/bin/python3
"""Independent PyTorch (float64) oracle for synthrl's GPT language model and Decision Transformer.

Written from the project's specification (docs/reference.md sections 2 and 3), not from synthrl's
C++ code.
It builds small models with given weights, runs a few optimiser updates on given batches with dropout
off, and writes every number the C++ tests compare against:

  tests/data/dt/gpt_step.txt        GPT-2 LM (pre-LN, causal attention, relu MLP, tied head),
                                    next-token cross-entropy, transformers.AdamW (eps 1e-6, decay on all
                                    parameters, applied after the update), 2 updates.
  tests/data/dt/dt_pretrained.txt   Decision Transformer built from the GPT above: its blocks, ln_f and
                                    wpe (as the timestep embedding) plus new embed_{return,state,action}
                                    and embed_ln; action head tanh(h W_a) tied to embed_action.weight;
                                    masked action MSE, clip_grad_norm 0.25, torch.optim.AdamW
                                    (wd 1e-4, eps 1e-6) with the timestep table listed twice, 2 updates.
  tests/data/dt/dt_baseline.txt     Baseline DT: fresh transformer, own timestep Embedding, untied
                                    Linear action head + tanh, AdamW eps 1e-8, 2 updates.

File format (plain text): for every tensor one header line "<name> <rows> <cols>" followed by one
line with rows*cols values in row-major order (%.17g). Integer tensors (tokens, timesteps, masks) are
written as exact floating values. Linear weights are stored as (out, in), like torch.nn.Linear.

Run with Debian's /usr/bin/python3 (numpy + torch):  /usr/bin/python3 tools/dt_oracle.py [--out DIR]
(default DIR: tests/data/dt; the ctest `dt.oracle_reproducible`, label python, regenerates into a
temporary directory and compares with the committed files).
"""
import math
import os
import sys

import numpy as np
import torch

torch.set_default_dtype(torch.float64)

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "dt")

# Sizes shared by the three cases (tiny, so the C++ double-precision run is instant).
V, C, NL, NH, P, NI = 11, 16, 2, 2, 12, 64  # vocab, width, layers, heads, positions, MLP inner
B, T = 3, 8  # GPT batch
SD, AD, K = 5, 3, 4  # DT state dim, action dim, context
LN_EPS = 1e-5


class Writer:
    def __init__(self, path):
        self.path = path
        self.lines = []

    def add(self, name, t):
        a = t.detach().cpu().numpy() if isinstance(t, torch.Tensor) else np.asarray(t)
        a = np.asarray(a, dtype=np.float64)
        if a.ndim == 0:
            a = a.reshape(1, 1)
        elif a.ndim == 1:
            a = a.reshape(1, -1)
        elif a.ndim > 2:
            a = a.reshape(a.shape[0], -1)
        self.lines.append("%s %d %d" % (name, a.shape[0], a.shape[1]))
        self.lines.append(" ".join("%.17g" % v for v in a.ravel()))

    def save(self):
        tmp = self.path + ".tmp"
        with open(tmp, "w") as f:
            f.write("\n".join(self.lines) + "\n")
        os.replace(tmp, self.path)


# ---------------------------------------------------------------------------------------------
# Model pieces written directly in torch (autograd gives the gradients).


def layer_norm(x, w, b):
    mu = x.mean(-1, keepdim=True)
    var = ((x - mu) ** 2).mean(-1, keepdim=True)  # biased variance, as torch.nn.LayerNorm
    return (x - mu) / torch.sqrt(var + LN_EPS) * w + b


def linear(x, w, b=None):
    y = x @ w.t()
    return y if b is None else y + b


def attention(x, p, pre, nh, key_mask):
    """x: (B, T, C). HF GPT-2 semantics: scores / sqrt(hd), causal entries replaced by -1e4,
    then (1 - key_mask) * -10000 added, softmax, weighted values, output projection."""
    bsz, t, c = x.shape
    hd = c // nh
    qkv = linear(x, p[pre + "c_attn.weight"], p[pre + "c_attn.bias"])  # (B, T, 3C)
    q, k, v = qkv.split(c, dim=2)
    q = q.reshape(bsz, t, nh, hd).permute(0, 2, 1, 3)
    k = k.reshape(bsz, t, nh, hd).permute(0, 2, 1, 3)
    v = v.reshape(bsz, t, nh, hd).permute(0, 2, 1, 3)
    s = q @ k.transpose(-1, -2) / math.sqrt(hd)  # (B, H, T, T)
    causal = torch.tril(torch.ones(t, t, dtype=torch.bool))
    s = torch.where(causal, s, torch.tensor(-1e4))
    if key_mask is not None:
        s = s + ((1.0 - key_mask) * -10000.0)[:, None, None, :]
    a = torch.softmax(s, dim=-1)
    y = (a @ v).permute(0, 2, 1, 3).reshape(bsz, t, c)
    return linear(y, p[pre + "c_proj.weight"], p[pre + "c_proj.bias"])


def gpt_stack(x, p, pre, key_mask=None):
    """Pre-LN blocks + ln_f. x: (B, T, C) embeddings already summed."""
    for i in range(NL):
        b = "%sh.%d." % (pre, i)
        x = x + attention(layer_norm(x, p[b + "ln_1.weight"], p[b + "ln_1.bias"]), p, b + "attn.", NH,
                          key_mask)
        h = layer_norm(x, p[b + "ln_2.weight"], p[b + "ln_2.bias"])
        h = torch.relu(linear(h, p[b + "mlp.c_fc.weight"], p[b + "mlp.c_fc.bias"]))
        x = x + linear(h, p[b + "mlp.c_proj.weight"], p[b + "mlp.c_proj.bias"])
    return layer_norm(x, p[pre + "ln_f.weight"], p[pre + "ln_f.bias"])


def stack_param_shapes(pre):
    shapes = {}
    for i in range(NL):
        b = "%sh.%d." % (pre, i)
        shapes[b + "ln_1.weight"] = (1, C)
        shapes[b + "ln_1.bias"] = (1, C)
        shapes[b + "attn.c_attn.weight"] = (3 * C, C)
        shapes[b + "attn.c_attn.bias"] = (1, 3 * C)
        shapes[b + "attn.c_proj.weight"] = (C, C)
        shapes[b + "attn.c_proj.bias"] = (1, C)
        shapes[b + "ln_2.weight"] = (1, C)
        shapes[b + "ln_2.bias"] = (1, C)
        shapes[b + "mlp.c_fc.weight"] = (NI, C)
        shapes[b + "mlp.c_fc.bias"] = (1, NI)
        shapes[b + "mlp.c_proj.weight"] = (C, NI)
        shapes[b + "mlp.c_proj.bias"] = (1, C)
    shapes[pre + "ln_f.weight"] = (1, C)
    shapes[pre + "ln_f.bias"] = (1, C)
    return shapes


def random_params(shapes, rng):
    """Generic random values (not an initialiser): weights ~ N(0, 0.3^2 / fan_in)*..., LayerNorm
    gains around 1, small biases; enough signal that every gradient entry is non-trivial."""
    p = {}
    for name, (r, c) in shapes.items():
        if name.endswith("ln_1.weight") or name.endswith("ln_2.weight") or name.endswith("ln_f.weight") \
                or name == "embed_ln.weight":
            a = 1.0 + 0.1 * rng.standard_normal((r, c))
        elif name.endswith(".bias"):
            a = 0.1 * rng.standard_normal((r, c))
        elif name.endswith("wte.weight") or name.endswith("wpe.weight") or name == "embed_timestep.weight":
            a = 0.3 * rng.standard_normal((r, c))
        else:
            a = rng.standard_normal((r, c)) * (1.0 / math.sqrt(c))
        if r == 1 and not name.endswith("wte.weight"):
            a = a.reshape(c)
        p[name] = torch.tensor(a, requires_grad=True)
    return p


# ---------------------------------------------------------------------------------------------
# Optimisers, written from their documented formulas.


def hf_adamw_step(params, state, lr, wd, eps=1e-6, b1=0.9, b2=0.999):
    """transformers.AdamW (4.12, correct_bias=True): eps outside the bias correction, decay after."""
    with torch.no_grad():
        for name, p in params.items():
            g = p.grad
            st = state.setdefault(name, {"step": 0, "m": torch.zeros_like(p), "v": torch.zeros_like(p)})
            st["step"] += 1
            st["m"].mul_(b1).add_(g, alpha=1 - b1)
            st["v"].mul_(b2).addcmul_(g, g, value=1 - b2)
            denom = st["v"].sqrt().add_(eps)
            step_size = lr * math.sqrt(1 - b2 ** st["step"]) / (1 - b1 ** st["step"])
            p.addcdiv_(st["m"], denom, value=-step_size)
            p.add_(p, alpha=-lr * wd)


# ---------------------------------------------------------------------------------------------
# Case 1: GPT LM, two transformers.AdamW updates.


def gpt_case(rng):
    shapes = {"wte.weight": (V, C), "wpe.weight": (P, C)}
    shapes.update(stack_param_shapes(""))
    p = random_params(shapes, rng)
    init = {k: v.detach().clone() for k, v in p.items()}
    lrs = [1e-3, 2e-3]
    wd = 0.01
    w = Writer(os.path.join(OUT, "gpt_step.txt"))
    w.add("config", [V, C, NL, NH, P, NI, B, T])
    w.add("lrs", lrs)
    w.add("weight_decay", wd)
    for k, v in init.items():
        w.add("init." + k, v)
    state = {}
    for step in range(2):
        tokens = torch.tensor(rng.integers(0, V, size=(B, T)))
        for v in p.values():
            v.grad = None
        pos = torch.arange(T)
        x = p["wte.weight"][tokens] + p["wpe.weight"][pos][None]
        h = gpt_stack(x, p, "")
        logits = h @ p["wte.weight"].t()  # tied head (B, T, V)
        loss = torch.nn.functional.cross_entropy(logits[:, :-1].reshape(-1, V), tokens[:, 1:].reshape(-1))
        loss.backward()
        w.add("step%d.tokens" % step, tokens)
        w.add("step%d.loss" % step, loss)
        if step == 0:
            w.add("step0.logits", logits.reshape(B * T, V))
            for k, v in p.items():
                w.add("step0.grad." + k, v.grad)
        hf_adamw_step(p, state, lrs[step], wd)
    for k, v in p.items():
        w.add("final." + k, v)
    w.save()
    return init


# ---------------------------------------------------------------------------------------------
# Cases 2 and 3: Decision Transformer updates.


def dt_batch(rng, pads):
    """Left-padded batch with the reference conventions: padded states are what normalising a zero
    state gives (-mean/std), padded actions -10, padded RTG 0, timesteps 0, mask 0."""
    bsz = len(pads)
    mean = rng.standard_normal(SD) * 0.5
    std = 0.5 + rng.random(SD)
    states = np.zeros((bsz, K, SD))
    actions = np.full((bsz, K, AD), -10.0)
    rtg = np.zeros((bsz, K, 1))
    ts = np.zeros((bsz, K), dtype=np.int64)
    mask = np.zeros((bsz, K))
    for b, pad in enumerate(pads):
        n = K - pad
        start = int(rng.integers(0, P - n + 1))
        states[b] = (np.zeros(SD) - mean) / std
        states[b, pad:] = rng.standard_normal((n, SD))
        actions[b, pad:] = rng.uniform(-0.9, 0.9, size=(n, AD))
        rtg[b, pad:, 0] = rng.uniform(0.0, 3.0, size=n)
        ts[b, pad:] = np.arange(start, start + n)
        mask[b, pad:] = 1.0
    return (torch.tensor(states), torch.tensor(actions), torch.tensor(rtg), torch.tensor(ts),
            torch.tensor(mask))


def dt_forward(p, batch, tied, stack_pre):
    states, actions, rtg, ts, mask = batch
    bsz = states.shape[0]
    r = linear(rtg, p["embed_return.weight"], p["embed_return.bias"])
    s = linear(states, p["embed_state.weight"], p["embed_state.bias"])
    a = linear(actions, p["embed_action.weight"], p["embed_action.bias"])
    tok = torch.stack((r, s, a), dim=2).reshape(bsz, 3 * K, C)  # (R_1, s_1, a_1, R_2, ...)
    tok = layer_norm(tok, p["embed_ln.weight"], p["embed_ln.bias"])  # LN first (Reid order)
    time = p["embed_timestep.weight"][ts]  # (B, K, C)
    tok = tok + time.repeat_interleave(3, dim=1)  # then the timestep embedding
    m3 = mask.repeat_interleave(3, dim=1)
    h = gpt_stack(tok, p, stack_pre, key_mask=m3)
    hs = h.reshape(bsz, K, 3, C)[:, :, 1]  # outputs at the state tokens (B, K, C)
    if tied:
        pred = torch.tanh(hs @ p["embed_action.weight"])  # W_a: (C, act_dim)
    else:
        pred = torch.tanh(linear(hs, p["predict_action.weight"], p["predict_action.bias"]))
    sel = mask.reshape(-1) > 0
    diff = pred.reshape(-1, AD)[sel] - actions.reshape(-1, AD)[sel]
    return pred, (diff ** 2).mean()


def dt_case(rng, name, tied, gpt_init):
    shapes = {
        "embed_return.weight": (C, 1), "embed_return.bias": (1, C),
        "embed_state.weight": (C, SD), "embed_state.bias": (1, C),
        "embed_action.weight": (C, AD), "embed_action.bias": (1, C),
        "embed_ln.weight": (1, C), "embed_ln.bias": (1, C),
    }
    if not tied:
        shapes.update(stack_param_shapes("transformer."))
        shapes["embed_timestep.weight"] = (P, C)
        shapes["predict_action.weight"] = (AD, C)
        shapes["predict_action.bias"] = (1, AD)
    p = random_params(shapes, rng)
    if tied:  # transfer: blocks, ln_f and wpe of the GPT; wte is dropped.
        for k, v in gpt_init.items():
            if k == "wte.weight":
                continue
            key = "embed_timestep.weight" if k == "wpe.weight" else "transformer." + k
            p[key] = v.detach().clone().requires_grad_(True)
    init = {k: v.detach().clone() for k, v in p.items()}
    eps = 1e-6 if tied else 1e-8
    wd = 1e-4
    lrs = [2e-3, 4e-3]  # = 6e-3 * min((k + 1) / 3, 1): LambdaLR warm-up over 3 updates
    # torch.optim.AdamW; with the pretrained model the timestep table (= the transformer's wpe) is
    # listed twice, so torch applies two updates per step to it (docs/reference.md section 3 quirk).
    names = list(p.keys())
    plist = [p[k] for k in names]
    if tied:
        plist.append(p["embed_timestep.weight"])
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        opt = torch.optim.AdamW(plist, lr=lrs[0], betas=(0.9, 0.999), eps=eps, weight_decay=wd,
                                foreach=False)
    w = Writer(os.path.join(OUT, name + ".txt"))
    w.add("config", [C, NL, NH, P, NI, SD, AD, K, 3])
    w.add("lrs", lrs)
    w.add("weight_decay", wd)
    w.add("eps", eps)
    for k, v in init.items():
        w.add("init." + k, v)
    for step in range(2):
        batch = dt_batch(rng, [0, 2, 3] if step == 0 else [1, 0, 3])
        for g in opt.param_groups:
            g["lr"] = lrs[step]
        opt.zero_grad(set_to_none=True)
        pred, loss = dt_forward(p, batch, tied, "transformer.")
        loss.backward()
        gnorm = torch.nn.utils.clip_grad_norm_(list(p.values()), 0.25)  # parameters() de-duplicates
        for nm, t in zip(("states", "actions", "rtg", "timesteps", "mask"), batch):
            w.add("step%d.%s" % (step, nm), t)
        w.add("step%d.loss" % step, loss)
        w.add("step%d.grad_norm" % step, gnorm)
        if step == 0:
            w.add("step0.pred", pred.reshape(-1, AD))
            # gradients after clipping (the pre-clip gradient is these / clip coefficient)
            for k, v in p.items():
                w.add("step0.grad." + k, v.grad)
        opt.step()
    for k, v in p.items():
        w.add("final." + k, v)
    w.save()


def main():
    global OUT
    if len(sys.argv) == 3 and sys.argv[1] == "--out":
        OUT = sys.argv[2]
    elif len(sys.argv) != 1:
        sys.exit("usage: dt_oracle.py [--out DIR]")
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(20240117)
    gpt_init = gpt_case(rng)
    dt_case(rng, "dt_pretrained", True, gpt_init)
    dt_case(rng, "dt_baseline", False, None)
    print("wrote", os.path.normpath(OUT), file=sys.stderr)


if __name__ == "__main__":
    main()
