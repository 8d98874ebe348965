#!/usr/bin/env python3
"""PyTorch CPU reference for the `pasac` benches: one SAC-v1 update and one deterministic act.

The same problem as `benches/pasac.rs`: observation 10, actor output 3 (1 continuous parameter +
2 discrete weights), batch 128, replay buffer 10,000, two hidden ReLU layers of width H, a state
value network V with a Polyak target, twin Q networks, a tanh-squashed Gaussian actor, Adam
(lr 1e-4 actor, 1e-3 critics), alpha 0.05, one thread.

Two update styles are timed:
  standard  the usual PyTorch ordering (SB3's SAC, with the V network of SAC-v1): critic
            losses backward and step, then the actor loss through a fresh forward of the updated
            critics, backward (also into the Q parameters, discarded) and step.
  fused     one backward of the summed losses, the actor term through a frozen copy of the Q
            parameters (torch.func.functional_call on detached tensors), as `pasac` does.
Each prints the median of --repeats timing windows of --iters updates.

Usage: python3 scripts/pytorch_sac_bench.py [--hidden 256 64] [--iters 300] [--repeats 7]
"""
import argparse
import statistics
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

OBS, ACT, BATCH, CAP = 10, 3, 128, 10_000
GAMMA, TAU, ALPHA = 0.99, 0.005, 0.05
LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def mlp(i, h, o):
    return nn.Sequential(nn.Linear(i, h), nn.ReLU(), nn.Linear(h, h), nn.ReLU(), nn.Linear(h, o))


class Actor(nn.Module):
    def __init__(self, h):
        super().__init__()
        self.net = mlp(OBS, h, 2 * ACT)

    def forward(self, s):
        mean, ls = self.net(s).chunk(2, dim=-1)
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (torch.tanh(ls) + 1)
        return mean, log_std

    def sample(self, s):
        mean, log_std = self(s)
        std = log_std.exp()
        x = mean + std * torch.randn_like(mean)
        u = torch.tanh(x)
        logp = (-0.5 * ((x - mean) / std) ** 2 - log_std - 0.5 * np.log(2 * np.pi)).sum(-1, keepdim=True)
        logp = logp - torch.log(1 - u.pow(2) + 1e-6).sum(-1, keepdim=True)
        return u, logp


class Sac:
    def __init__(self, h):
        self.actor = Actor(h)
        self.q1, self.q2 = mlp(OBS + ACT, h, 1), mlp(OBS + ACT, h, 1)
        self.v, self.v_targ = mlp(OBS, h, 1), mlp(OBS, h, 1)
        self.v_targ.load_state_dict(self.v.state_dict())
        for p in self.v_targ.parameters():
            p.requires_grad_(False)
        self.opt_pi = torch.optim.Adam(self.actor.parameters(), lr=1e-4)
        self.opt_v = torch.optim.Adam(self.v.parameters(), lr=1e-3)
        self.opt_q = torch.optim.Adam(list(self.q1.parameters()) + list(self.q2.parameters()), lr=1e-3)
        rng = np.random.default_rng(0)
        self.buf = {
            "s": rng.standard_normal((CAP, OBS), dtype=np.float32),
            "a": rng.uniform(-1, 1, (CAP, ACT)).astype(np.float32),
            "r": rng.standard_normal((CAP, 1), dtype=np.float32),
            "s2": rng.standard_normal((CAP, OBS), dtype=np.float32),
            "d": (rng.uniform(size=(CAP, 1)) < 0.01).astype(np.float32),
        }
        self.rng = rng

    def batch(self):
        idx = self.rng.integers(0, CAP, BATCH)
        return [torch.from_numpy(self.buf[k][idx]) for k in ("s", "a", "r", "s2", "d")]

    def polyak(self):
        with torch.no_grad():
            for p, tp in zip(self.v.parameters(), self.v_targ.parameters()):
                tp.mul_(1 - TAU).add_(p, alpha=TAU)

    def update_standard(self):
        s, a, r, s2, d = self.batch()
        sa = torch.cat([s, a], 1)
        with torch.no_grad():
            y = r + GAMMA * (1 - d) * self.v_targ(s2)
        q1, q2 = self.q1(sa), self.q2(sa)
        u, logp = self.actor.sample(s)
        su = torch.cat([s, u], 1)
        with torch.no_grad():
            v_target = torch.min(self.q1(su), self.q2(su)) - ALPHA * logp
        v = self.v(s)
        critic_loss = 0.5 * F.mse_loss(q1, y) + 0.5 * F.mse_loss(q2, y) + 0.5 * F.mse_loss(v, v_target)
        self.opt_q.zero_grad(); self.opt_v.zero_grad()
        critic_loss.backward()
        self.opt_q.step(); self.opt_v.step()
        # SB3 order: the actor loss through the just-updated critics (a fresh forward).
        q_pi = torch.min(self.q1(su), self.q2(su))
        pi_loss = (ALPHA * logp - q_pi).mean()
        self.opt_pi.zero_grad()
        pi_loss.backward()
        self.opt_pi.step()
        self.polyak()

    def update_fused(self):
        s, a, r, s2, d = self.batch()
        sa = torch.cat([s, a], 1)
        with torch.no_grad():
            y = r + GAMMA * (1 - d) * self.v_targ(s2)
        q1, q2 = self.q1(sa), self.q2(sa)
        u, logp = self.actor.sample(s)
        su = torch.cat([s, u], 1)
        f1 = {k: p.detach() for k, p in self.q1.named_parameters()}
        f2 = {k: p.detach() for k, p in self.q2.named_parameters()}
        q_pi = torch.min(torch.func.functional_call(self.q1, f1, (su,)),
                         torch.func.functional_call(self.q2, f2, (su,)))
        v = self.v(s)
        loss = (0.5 * F.mse_loss(q1, y) + 0.5 * F.mse_loss(q2, y)
                + 0.5 * F.mse_loss(v, (q_pi - ALPHA * logp).detach())
                + (ALPHA * logp - q_pi).mean())
        self.opt_q.zero_grad(); self.opt_v.zero_grad(); self.opt_pi.zero_grad()
        loss.backward()
        self.opt_q.step(); self.opt_v.step(); self.opt_pi.step()
        self.polyak()


def median_rate(fn, iters, repeats):
    for _ in range(max(20, iters // 10)):
        fn()
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(iters):
            fn()
        rates.append(iters / (time.perf_counter() - t0))
    return statistics.median(rates), min(rates), max(rates)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hidden", type=int, nargs="+", default=[256, 64])
    ap.add_argument("--iters", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--act-hidden", type=int, nargs="+", default=[256, 128, 64])
    args = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}")
    for h in args.hidden:
        sac = Sac(h)
        for style in ("standard", "fused"):
            fn = getattr(sac, f"update_{style}")
            med, lo, hi = median_rate(fn, args.iters, args.repeats)
            print(f"update h{h} {style:8s}: median {med:7.1f} updates/s "
                  f"({1e3 / med:.2f} ms/update; range {lo:.1f}-{hi:.1f})")
    for h in args.act_hidden:
        actor = Actor(h)
        obs_np = np.random.default_rng(1).standard_normal(OBS, dtype=np.float32)

        def act():  # observation from a host array in, host array out, as `Agent::act_deterministic`
            with torch.no_grad():
                mean, _ = actor(torch.from_numpy(obs_np).unsqueeze(0))
                return torch.tanh(mean)[0].numpy()

        med, _, _ = median_rate(act, 20_000, args.repeats)
        print(f"act_deterministic h{h}: median {1e6 / med:.1f} us/call")


if __name__ == "__main__":
    main()
