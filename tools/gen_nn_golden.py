#!/usr/bin/python3
"""Golden values for synthrl's nn layers from PyTorch (CPU, float64, autograd).

Written from the layer definitions (PyTorch / HF GPT-2 semantics), independent of the C++ code.
Writes tests/data/nn/*.txt: for every tensor a header line "<name> <rows> <cols>" and one line of
rows*cols values (row-major, %.17g). Linear weights are (out, in) like torch.nn.Linear.

  mlp.txt    nn.Sequential(Linear 5->7, ReLU, Linear 7->6, ReLU, Linear 6->3, Tanh), MSE loss:
             weights, x, target, y, loss, dx and every parameter gradient.
  gpt.txt    2-layer pre-LN GPT-2 stack (C=8, 2 heads, n_inner 32, relu, final LN, no dropout):
             case "plain"  B=2, T=5, L = sum(R * y);
             case "padded" the same weights with a left-padding key mask (HF: causal entries
             replaced by -1e4, then (1 - mask) * -10000 added), L = sum over unpadded rows of R * y.
             Outputs, dx and all parameter gradients.
  misc.txt   GELU (tanh approximation), LayerNorm, cross-entropy with ignore_index, and the
             tanh-Gaussian log-prob (torch.distributions TanhTransform) with its gradients.

Run: /usr/bin/python3 tools/gen_nn_golden.py
"""
import math
import os

import numpy as np
import torch
import torch.nn.functional as F
from torch.distributions import Normal, TransformedDistribution
from torch.distributions.transforms import TanhTransform

torch.set_default_dtype(torch.float64)
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "nn")


class Writer:
    def __init__(self, name):
        self.path = os.path.join(OUT, name)
        self.lines = []

    def add(self, name, t):
        a = t.detach().numpy() if isinstance(t, torch.Tensor) else np.asarray(t)
        a = np.asarray(a, dtype=np.float64)
        if a.ndim == 0:
            a = a.reshape(1, 1)
        elif a.ndim == 1:
            a = a.reshape(1, -1)
        elif a.ndim > 2:
            a = a.reshape(-1, a.shape[-1])
        self.lines.append("%s %d %d" % (name, a.shape[0], a.shape[1]))
        self.lines.append(" ".join("%.17g" % v for v in a.ravel()))

    def save(self):
        os.makedirs(OUT, exist_ok=True)
        tmp = self.path + ".tmp"
        with open(tmp, "w") as f:
            f.write("\n".join(self.lines) + "\n")
        os.replace(tmp, self.path)


def mlp_case(rng):
    w = Writer("mlp.txt")
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(5, 7), torch.nn.ReLU(), torch.nn.Linear(7, 6),
                              torch.nn.ReLU(), torch.nn.Linear(6, 3), torch.nn.Tanh())
    with torch.no_grad():
        for p in net.parameters():
            p.copy_(torch.tensor(rng.standard_normal(tuple(p.shape)) * 0.6))
    x = torch.tensor(rng.standard_normal((8, 5)), requires_grad=True)
    target = torch.tensor(rng.uniform(-0.9, 0.9, (8, 3)))
    y = net(x)
    loss = F.mse_loss(y, target)
    loss.backward()
    for name, p in net.named_parameters():
        w.add(name, p)
    w.add("x", x)
    w.add("target", target)
    w.add("y", y)
    w.add("loss", loss)
    w.add("dx", x.grad)
    for name, p in net.named_parameters():
        w.add("grad." + name, p.grad)
    w.save()


C, NH, NI, NL, B, T = 8, 2, 32, 2, 2, 5


def layer_norm(x, g, b):
    return F.layer_norm(x, (x.shape[-1],), g, b, 1e-5)


def attention(x, p, pre, key_mask):
    bsz, t, c = x.shape
    hd = c // NH
    qkv = x @ p[pre + "c_attn.weight"].t() + p[pre + "c_attn.bias"]
    q, k, v = qkv.split(c, dim=2)
    q, k, v = [z.reshape(bsz, t, NH, hd).permute(0, 2, 1, 3) for z in (q, k, v)]
    s = q @ k.transpose(-1, -2) / math.sqrt(hd)
    causal = torch.tril(torch.ones(t, t, dtype=torch.bool))
    s = torch.where(causal, s, torch.tensor(-1e4))
    if key_mask is not None:
        s = s + ((1.0 - key_mask) * -10000.0)[:, None, None, :]
    a = torch.softmax(s, dim=-1)
    y = (a @ v).permute(0, 2, 1, 3).reshape(bsz, t, c)
    return y @ p[pre + "c_proj.weight"].t() + p[pre + "c_proj.bias"]


def stack(x, p, key_mask):
    for i in range(NL):
        b = "h.%d." % i
        x = x + attention(layer_norm(x, p[b + "ln_1.weight"], p[b + "ln_1.bias"]), p, b + "attn.",
                          key_mask)
        h = layer_norm(x, p[b + "ln_2.weight"], p[b + "ln_2.bias"])
        h = torch.relu(h @ p[b + "mlp.c_fc.weight"].t() + p[b + "mlp.c_fc.bias"])
        x = x + h @ p[b + "mlp.c_proj.weight"].t() + p[b + "mlp.c_proj.bias"]
    return layer_norm(x, p["ln_f.weight"], p["ln_f.bias"])


def gpt_case(rng):
    w = Writer("gpt.txt")
    shapes = []
    for i in range(NL):
        b = "h.%d." % i
        shapes += [(b + "ln_1.weight", (C,)), (b + "ln_1.bias", (C,)),
                   (b + "attn.c_attn.weight", (3 * C, C)), (b + "attn.c_attn.bias", (3 * C,)),
                   (b + "attn.c_proj.weight", (C, C)), (b + "attn.c_proj.bias", (C,)),
                   (b + "ln_2.weight", (C,)), (b + "ln_2.bias", (C,)),
                   (b + "mlp.c_fc.weight", (NI, C)), (b + "mlp.c_fc.bias", (NI,)),
                   (b + "mlp.c_proj.weight", (C, NI)), (b + "mlp.c_proj.bias", (C,))]
    shapes += [("ln_f.weight", (C,)), ("ln_f.bias", (C,))]
    p = {}
    for name, shp in shapes:
        if "ln_" in name and name.endswith("weight"):
            a = 1.0 + 0.2 * rng.standard_normal(shp)
        elif name.endswith("bias"):
            a = 0.2 * rng.standard_normal(shp)
        else:
            a = rng.standard_normal(shp) / math.sqrt(shp[1])
        p[name] = torch.tensor(a, requires_grad=True)
        w.add(name, p[name])
    w.add("config", [C, NH, NI, NL, B, T])
    x0 = rng.standard_normal((B, T, C))
    R = torch.tensor(rng.standard_normal((B, T, C)))
    mask = torch.tensor([[0.0, 0.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0]])
    w.add("x", torch.tensor(x0))
    w.add("R", R)
    w.add("key_mask", mask)
    for case, km in (("plain", None), ("padded", mask)):
        for v in p.values():
            v.grad = None
        x = torch.tensor(x0, requires_grad=True)
        y = stack(x, p, km)
        rows = torch.ones(B, T) if km is None else km
        loss = (y * R * rows[:, :, None]).sum()
        loss.backward()
        w.add(case + ".y", y)
        w.add(case + ".loss", loss)
        w.add(case + ".dx", x.grad)
        for name, _ in shapes:
            w.add(case + ".grad." + name, p[name].grad)
    w.save()


def misc_case(rng):
    w = Writer("misc.txt")
    # GELU, tanh approximation (HF gelu_new).
    x = torch.tensor(rng.standard_normal((4, 6)) * 2.5, requires_grad=True)
    Rg = torch.tensor(rng.standard_normal((4, 6)))
    y = F.gelu(x, approximate="tanh")
    (y * Rg).sum().backward()
    w.add("gelu.x", x)
    w.add("gelu.R", Rg)
    w.add("gelu.y", y)
    w.add("gelu.dx", x.grad)
    # LayerNorm with affine parameters.
    ln = torch.nn.LayerNorm(6, eps=1e-5)
    with torch.no_grad():
        ln.weight.copy_(torch.tensor(1.0 + 0.3 * rng.standard_normal(6)))
        ln.bias.copy_(torch.tensor(0.3 * rng.standard_normal(6)))
    x = torch.tensor(rng.standard_normal((5, 6)) * 3.0 + 1.0, requires_grad=True)
    Rl = torch.tensor(rng.standard_normal((5, 6)))
    y = ln(x)
    (y * Rl).sum().backward()
    for k, v in (("x", x), ("R", Rl), ("weight", ln.weight), ("bias", ln.bias), ("y", y),
                 ("dx", x.grad), ("dweight", ln.weight.grad), ("dbias", ln.bias.grad)):
        w.add("ln." + k, v)
    # Cross-entropy with ignore_index -100.
    z = torch.tensor(rng.standard_normal((7, 9)) * 3.0, requires_grad=True)
    tgt = torch.tensor([3, -100, 0, 8, 8, -100, 5])
    loss = F.cross_entropy(z, tgt, ignore_index=-100)
    loss.backward()
    w.add("ce.logits", z)
    w.add("ce.targets", tgt)
    w.add("ce.loss", loss)
    w.add("ce.dlogits", z.grad)
    # Tanh-Gaussian: a = tanh(mu + std * eps), log-prob of a through TanhTransform.
    mu = torch.tensor(rng.standard_normal((6, 3)), requires_grad=True)
    ls = torch.tensor(rng.standard_normal((6, 3)) * 0.7, requires_grad=True)
    eps = torch.tensor(rng.standard_normal((6, 3)))
    Ra = torch.tensor(rng.standard_normal((6, 3)))
    Rp = torch.tensor(rng.standard_normal(6))
    std = torch.exp(torch.clamp(ls, -20.0, 2.0))
    dist = TransformedDistribution(Normal(mu, std), TanhTransform(cache_size=1))
    pre = mu + std * eps
    a = torch.tanh(pre)
    logp = (Normal(mu, std).log_prob(pre) - TanhTransform().log_abs_det_jacobian(pre, a)).sum(-1)
    ref = dist.log_prob(a.detach().clamp(-1 + 1e-12, 1 - 1e-12)).sum(-1)  # sanity: same formula
    assert torch.allclose(logp, ref, atol=1e-6), (logp, ref)
    ((a * Ra).sum() + (logp * Rp).sum()).backward()
    for k, v in (("mean", mu), ("log_std", ls), ("eps", eps), ("Ra", Ra), ("Rlogp", Rp),
                 ("action", a), ("log_prob", logp), ("dmean", mu.grad), ("dlog_std", ls.grad)):
        w.add("tg." + k, v)
    w.save()


def main():
    rng = np.random.default_rng(20240501)
    mlp_case(rng)
    gpt_case(rng)
    misc_case(rng)


if __name__ == "__main__":
    main()
