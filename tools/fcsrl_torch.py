#!/usr/bin/env python3
"""PyTorch timing peer for the FCSRL update (spec algorithms §17), written for this project.

The same networks and one gradient step as rl/algo/fcsrl.hpp at the defaults (batch 256
windows of N = 10, unroll H = 4, 2x256 Linear(no bias)-LayerNorm-SiLU blocks, z 64, 63
buckets, 2-ensembles, actor every 2nd step), on random data, in float32 on the CPU:

  --dataflow ours       bootstrap rows only (one per window for the returns and one for the
                        feasibility chain): the FLOPs of our C++ update
  --dataflow reference  the FCSRL code's data flow: the target Q of all N x B next states,
                        once for the reward and once for the cost (each recomputing z_s, the
                        target action and z_sa), and the feasibility head on all N x B

Prints one JSON line: updates/s over >= --seconds of timed updates after a warm-up.
Run: /usr/bin/python3 tools/fcsrl_torch.py --threads 1 --dataflow ours
(the fastest BLAS of shared/peer: LD_LIBRARY_PATH=<openblas-openmp dir> and
GLIBC_TUNABLES=glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=268435456)
"""
import argparse
import copy
import json
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


def block(i, o, hidden=(256, 256), bias_out=True):
    layers, last = [], i
    for h in hidden:
        layers += [nn.Linear(last, h, bias=False), nn.LayerNorm(h), nn.SiLU()]
        last = h
    layers.append(nn.Linear(last, o, bias=bias_out))
    return nn.Sequential(*layers)


def avg_l1(v):
    return v / v.abs().mean(-1, keepdim=True).clamp(min=1e-8)


class Enc(nn.Module):
    def __init__(s, od, ad, z):
        super().__init__()
        s.zs_net, s.zsa_net = block(od, z), block(z + ad, z)

    def zs(s, x):
        return avg_l1(s.zs_net(x))

    def zsa(s, z, u):
        return s.zsa_net(torch.cat([z, u], 1))


class Actor(nn.Module):
    def __init__(s, od, ad, z):
        super().__init__()
        s.l0, s.net = nn.Linear(od, 256), block(256 + z, ad)

    def forward(s, x, z):
        return torch.tanh(s.net(torch.cat([avg_l1(s.l0(x)), z], 1)))


class Critic(nn.Module):
    def __init__(s, od, ad, z):
        super().__init__()
        s.l0, s.net = nn.Linear(od + ad, 256), block(256 + 2 * z, 1)

    def forward(s, x, u, z, zsa):
        return s.net(torch.cat([avg_l1(s.l0(torch.cat([x, u], 1))), z, zsa], 1))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--obs", type=int, default=60)
    p.add_argument("--act", type=int, default=2)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--dataflow", choices=["ours", "reference"], default="ours")
    p.add_argument("--seconds", type=float, default=5.0)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    od, ad, z, B, N, H, K = a.obs, a.act, 64, 256, 10, 4, 63
    enc, head, proj, post = Enc(od, ad, z), block(z, K), block(z, z // 2), nn.Linear(z // 2, z // 2, bias=False)
    actor = Actor(od, ad, z)
    qr, qc = nn.ModuleList([Critic(od, ad, z) for _ in range(2)]), nn.ModuleList([Critic(od, ad, z) for _ in range(2)])
    enc_t, actor_t, qr_t, qc_t = (copy.deepcopy(m) for m in (enc, actor, qr, qc))
    opt_e = torch.optim.Adam(enc.parameters(), 3e-4)
    opt_a = torch.optim.Adam(actor.parameters(), 3e-4)
    opt_r, opt_c = torch.optim.Adam(qr.parameters(), 3e-4), torch.optim.Adam(qc.parameters(), 3e-4)
    buckets = torch.linspace(-2, 4, K)
    # random windows (N, B, ...): no ends, so every entry is unmasked
    x0, x2 = torch.randn(B, od), torch.randn(N, B, od)
    u = torch.rand(N, B, ad) * 2 - 1
    r, c = torch.randn(N, B, 1), (torch.rand(N, B, 1) < 0.3).float()
    gam = 0.99 ** torch.arange(N, dtype=torch.float32).view(N, 1, 1)

    def next_q(xn, crit, reduce):
        zn = enc_t.zs(xn)
        an = (actor_t(xn, zn) + (0.2 * torch.randn(xn.shape[0], ad)).clamp(-0.5, 0.5)).clamp(-1, 1)
        zsan = enc_t.zsa(zn, an)
        v = torch.cat([q(xn, an, zn, zsan) for q in crit], 1)
        return v.min(1, keepdim=True)[0] if reduce == "min" else v.max(1, keepdim=True)[0]

    def fbar(zn):
        return torch.softmax(head(zn), -1) @ buckets  # symexp omitted: cost-free elementwise

    count = [0]

    def update():
        with torch.no_grad():
            if a.dataflow == "ours":
                vr, vc = next_q(x2[-1], qr_t, "min"), next_q(x2[-1], qc_t, "max")
                fb = fbar(enc_t.zs(x2[-1]))
                zt = enc_t.zs(torch.cat([x0, x2[:H].reshape(H * B, od)]))
                fz, dz = zt[:B], zt[B:]
            else:
                xf = x2.reshape(N * B, od)
                vr = next_q(xf, qr_t, "min").view(N, B, 1)[-1]
                vc = next_q(xf, qc_t, "max").view(N, B, 1)[-1]
                fb = fbar(enc_t.zs(xf)).view(N, B)[-1]
                fz, dz = enc_t.zs(x0), enc_t.zs(x2[:H].reshape(H * B, od))
            yr = (gam * r).sum(0) + 0.99 ** N * vr
            yc = (gam * c).sum(0) + 0.99 ** N * vc
            tgt = proj(dz)
            fzsa = enc_t.zsa(fz, u[0])
            y = c[:H].squeeze(-1).clone()
            y[-1] = torch.maximum(y[-1], 0.9 * fb)
            for h in range(H - 2, -1, -1):
                y[h] = torch.maximum(y[h], 0.9 * y[h + 1])
            xs = torch.log1p(y.abs()) * y.sign()
            below = ((buckets.view(1, 1, -1) <= xs.unsqueeze(-1)).sum(-1) - 1).clamp(0, K - 1)
            above = (below + 1).clamp(0, K - 1)
            step = 6.0 / (K - 1)
            wb = (buckets[above] - xs) / step
            wa = (xs - buckets[below]) / step
            two = F.one_hot(below, K) * wb.unsqueeze(-1) + F.one_hot(above, K) * wa.unsqueeze(-1)
        # encoder
        zh = [enc.zs(x0)]
        for h in range(H):
            zh.append(enc.zsa(zh[-1], u[h]))
        zp = torch.stack(zh[1:]).flatten(0, 1)
        pr = post(proj(zp))
        ldyn = -(F.normalize(pr, dim=-1, eps=1e-3) * F.normalize(tgt, dim=-1, eps=1e-3)).sum(-1).mean()
        lfeas = -(two.flatten(0, 1) * torch.log_softmax(head(zp), -1)).sum(-1).mean()
        opt_e.zero_grad()
        (0.5 * ldyn + lfeas).backward()
        opt_e.step()
        # critics
        for crit, opt, yy in ((qr, opt_r, yr), (qc, opt_c, yc)):
            v = torch.cat([q(x0, u[0], fz, fzsa) for q in crit], 1)
            loss = ((v - yy) ** 2).sum(-1).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
        # actor every 2nd step, then the targets
        if count[0] % 2 == 0:
            ap = actor(x0, fz)
            zsa = enc_t.zsa(fz, ap)
            lq = torch.cat([q(x0, ap, fz, zsa) for q in qr], 1).mean()
            lc = torch.cat([q(x0, ap, fz, zsa) for q in qc], 1).mean()
            opt_a.zero_grad()
            (-(lq - 0.3 * lc)).backward()
            opt_a.step()
            with torch.no_grad():
                for t, s, tau in ((actor_t, actor, 0.05), (qr_t, qr, 0.05), (qc_t, qc, 0.05), (enc_t, enc, 0.01)):
                    for pt, ps in zip(t.parameters(), s.parameters()):
                        pt.mul_(1 - tau).add_(ps, alpha=tau)
        count[0] += 1

    for _ in range(6):
        update()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < a.seconds:
        update()
        n += 1
    dt = time.perf_counter() - t0
    print(json.dumps({"bench": "fcsrl_update", "dataflow": a.dataflow, "threads": a.threads, "obs": od, "act": ad,
                      "updates_per_s": n / dt, "ms_per_update": 1e3 * dt / n, "torch": torch.__version__}))


if __name__ == "__main__":
    main()
