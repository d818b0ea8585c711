#!/usr/bin/python3
"""Golden trajectories for synthrl's optimisers, schedules and gradient clipping.

Runs 20 updates of torch.optim.Adam / torch.optim.AdamW (torch 1.13) and of transformers.AdamW
4.12 (correct_bias=True; written here in numpy from its update rule, since torch has no such
class) on a tiny parameter set with synthetic gradients, in float64 and float32, and writes
the parameters after every update to tests/data/optim/<case>_<dtype>.txt.

Parameters (module order q = 0, 1, 2):  fc.weight (3, 4), fc.bias (1, 4), emb.weight (5, 2)
  init[q][j]   = ((3 j + 11 q) % 13 - 6) / 10                     (j = flat row-major index)
Gradient at update k (computed from the current parameters p, in the parameter dtype):
  grad[q][j]   = 0.5 (p[j] - target[q][j]) + s_k noise[k][q][j]
  target[q][j] = ((5 j + 3 q) % 7 - 3) / 4
  noise[k][q][j] = ((7 j + 13 k + 5 q) % 17 - 8) / 16,  s_k = 1 for even k, 1/8 for odd k
Every one of these operations is exact or a single rounding, so the C++ test recomputes the
same gradients bit for bit from its own parameters.

File format, one record per line, keyword first:
  case NAME / dtype float32|float64 / optimizer adam|adamw_torch|adamw_hf
  hyper lr beta1 beta2 eps weight_decay / decay all|weights / order q0 q1 ... (update list,
  repeats allowed) / schedule KIND [ARGS...] per_update P / clip none|MAX_NORM / steps N
  param q name rows cols init...      initial values
  lr k value                          learning rate used by update k
  norm k value                        total grad norm returned by clipping at update k
  after k q values...                 parameter q after update k
Run with Debian's /usr/bin/python3 (torch, numpy). Output is deterministic.
"""
import math
import os

import numpy as np
import torch

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "optim")
STEPS = 20
SHAPES = [("fc.weight", 3, 4), ("fc.bias", 1, 4), ("emb.weight", 5, 2)]

# name: optimizer, hyper (lr, b1, b2, eps, wd), decay, order, schedule, per_update, clip
CASES = {
    "adam": ("adam", (1e-2, 0.9, 0.999, 1e-8, 0.0), "all", [0, 1, 2], ("constant",), 1, None),
    "adam_l2_cosine": ("adam", (1e-2, 0.9, 0.999, 1e-8, 0.1), "all", [0, 1, 2],
                       ("cosine_warmup", 3, 20, 0.5), 1, None),
    "adamw_torch": ("adamw_torch", (1e-2, 0.9, 0.999, 1e-8, 0.1), "all", [0, 1, 2],
                    ("constant",), 1, None),
    "adamw_torch_mask_clip": ("adamw_torch", (1e-2, 0.8, 0.99, 1e-8, 0.5), "weights", [0, 1, 2],
                              ("constant",), 1, 1.5),
    "adamw_hf_linear": ("adamw_hf", (1e-2, 0.9, 0.999, 1e-6, 0.1), "all", [0, 1, 2],
                        ("linear_warmup_decay", 4, 16), 1, None),
    "adamw_hf_accelerate": ("adamw_hf", (1e-2, 0.9, 0.999, 1e-6, 0.1), "all", [0, 1, 2],
                            ("linear_warmup_decay", 6, 30), 2, None),
    "adamw_dt_repeat": ("adamw_torch", (1e-2, 0.9, 0.999, 1e-6, 0.1), "all", [0, 1, 2, 2],
                        ("warmup_constant", 5), 1, 0.25),
    "adam_repeat_interleaved": ("adam", (1e-2, 0.9, 0.999, 1e-8, 0.1), "all", [2, 0, 2, 1],
                                ("constant",), 1, None),
    "adamw_hf_repeat": ("adamw_hf", (1e-2, 0.9, 0.999, 1e-6, 0.1), "all", [0, 2, 1, 2],
                        ("constant",), 1, None),
}


def factor(sched, k):
    """Schedule multipliers written from torch LambdaLR / transformers' schedule functions."""
    kind = sched[0]
    if kind == "constant":
        return 1.0
    if kind == "warmup_constant":
        return min((k + 1) / sched[1], 1)
    if kind == "linear_warmup_decay":
        w, n = sched[1], sched[2]
        if k < w:
            return float(k) / float(max(1, w))
        return max(0.0, float(n - k) / float(max(1, n - w)))
    if kind == "cosine_warmup":
        w, n, c = sched[1], sched[2], sched[3]
        if k < w:
            return float(k) / float(max(1, w))
        progress = float(k - w) / float(max(1, n - w))
        return max(0.0, 0.5 * (1.0 + math.cos(math.pi * float(c) * 2.0 * progress)))
    raise ValueError(kind)


def init_values():
    out = []
    for q, (_, r, c) in enumerate(SHAPES):
        out.append([((3 * j + 11 * q) % 13 - 6) / 10 for j in range(r * c)])
    return out


def grad_consts(k, dtype_np):
    tg, nz = [], []
    s = 1.0 if k % 2 == 0 else 0.125
    for q, (_, r, c) in enumerate(SHAPES):
        n = r * c
        tg.append(np.array([((5 * j + 3 * q) % 7 - 3) / 4 for j in range(n)], dtype=dtype_np))
        nz.append(np.array([s * (((7 * j + 13 * k + 5 * q) % 17 - 8) / 16) for j in range(n)],
                           dtype=dtype_np))
    return tg, nz


class HfAdamW:
    """transformers.AdamW 4.12 (correct_bias=True) in numpy, per-tensor integer step."""

    def __init__(self, params, lr, b1, b2, eps, wd, dtype):
        self.params, self.lr, self.b1, self.b2, self.eps, self.wd = params, lr, b1, b2, eps, wd
        self.dt = dtype
        self.state = {}

    def step(self, grads):  # params: list of (key, array view); grads: key -> array
        T = self.dt
        for key, p, wd in self.params:
            st = self.state.setdefault(key, {"step": 0, "m": np.zeros_like(p), "v": np.zeros_like(p)})
            st["step"] += 1
            g = grads[key]
            m, v = st["m"], st["v"]
            m[:] = m * T(self.b1)
            m[:] = m + T(1.0 - self.b1) * g
            v[:] = v * T(self.b2)
            v[:] = v + T(1.0 - self.b2) * g * g
            denom = np.sqrt(v) + T(self.eps)
            bc1 = 1.0 - self.b1 ** st["step"]
            bc2 = 1.0 - self.b2 ** st["step"]
            step_size = self.lr * math.sqrt(bc2) / bc1
            p[:] = p + (T(-step_size) * m) / denom
            if wd > 0.0:
                p[:] = p + T(-self.lr * wd) * p


def fmt(x):
    return repr(float(x))


def run(name, spec, dtype):
    opt_kind, (lr, b1, b2, eps, wd), decay, order, sched, per_update, clip = spec
    tdt = torch.float64 if dtype == "float64" else torch.float32
    ndt = np.float64 if dtype == "float64" else np.float32
    init = init_values()
    decays = [decay == "all" or SHAPES[q][0].endswith(".weight") for q in range(len(SHAPES))]
    lines = [
        "# generated by tools/gen_optim_golden.py; do not edit",
        f"case {name}", f"dtype {dtype}", f"optimizer {opt_kind}",
        "hyper " + " ".join(fmt(x) for x in (lr, b1, b2, eps, wd)),
        f"decay {decay}", "order " + " ".join(str(q) for q in order),
        "schedule " + " ".join(str(x) for x in sched) + f" per_update {per_update}",
        "clip " + ("none" if clip is None else fmt(clip)), f"steps {STEPS}",
    ]
    for q, (pname, r, c) in enumerate(SHAPES):
        vals = np.array(init[q], dtype=ndt)
        lines.append(f"param {q} {pname} {r} {c} " + " ".join(fmt(x) for x in vals))

    if opt_kind == "adamw_hf":
        arrays = [np.array(init[q], dtype=ndt) for q in range(len(SHAPES))]
        opt = HfAdamW([(q, arrays[q], wd if decays[q] else 0.0) for q in order],
                      lr, b1, b2, eps, wd, ndt)
        for k in range(STEPS):
            opt.lr = lr * factor(sched, k * per_update)
            lines.append(f"lr {k} {fmt(opt.lr)}")
            tg, nz = grad_consts(k, ndt)
            grads = {q: (arrays[q] - tg[q]) * ndt(0.5) + nz[q] for q in range(len(SHAPES))}
            if clip is not None:
                raise ValueError("clip not used with the numpy optimiser")
            opt.step(grads)
            for q in range(len(SHAPES)):
                lines.append(f"after {k} {q} " + " ".join(fmt(x) for x in arrays[q]))
    else:
        tens = [torch.tensor(init[q], dtype=tdt, requires_grad=True) for q in range(len(SHAPES))]
        # Parameter groups keep the update list's order; repeats stay repeats (same tensor).
        if decay == "all":
            groups = [{"params": [tens[q] for q in order], "weight_decay": wd}]
        else:
            groups = [{"params": [tens[q] for q in order if decays[q]], "weight_decay": wd},
                      {"params": [tens[q] for q in order if not decays[q]], "weight_decay": 0.0}]
        cls = torch.optim.Adam if opt_kind == "adam" else torch.optim.AdamW
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # torch warns about repeated parameters
            opt = cls(groups, lr=lr, betas=(b1, b2), eps=eps, weight_decay=wd, foreach=False)
        lam = lambda k: factor(sched, k)  # noqa: E731
        lrs = torch.optim.lr_scheduler.LambdaLR(opt, lam)
        for k in range(STEPS):
            lines.append(f"lr {k} {fmt(opt.param_groups[0]['lr'])}")
            tg, nz = grad_consts(k, ndt)
            with torch.no_grad():
                for q in range(len(SHAPES)):
                    g = (tens[q].detach() - torch.from_numpy(tg[q])) * 0.5 + torch.from_numpy(nz[q])
                    tens[q].grad = g.clone()
            if clip is not None:
                total = torch.nn.utils.clip_grad_norm_(tens, clip)  # each tensor once
                lines.append(f"norm {k} {fmt(total.item())}")
            opt.step()
            for _ in range(per_update):  # accelerate: one scheduler step per process
                lrs.step()
            for q in range(len(SHAPES)):
                lines.append(f"after {k} {q} " + " ".join(fmt(x) for x in tens[q].detach().numpy()))
    path = os.path.join(OUT, f"{name}_{dtype}.txt")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)


def main():
    os.makedirs(OUT, exist_ok=True)
    torch.set_num_threads(1)
    for name, spec in CASES.items():
        for dtype in ("float64", "float32"):
            run(name, spec, dtype)
    print(f"wrote {2 * len(CASES)} files to {os.path.normpath(OUT)}")


if __name__ == "__main__":
    main()
