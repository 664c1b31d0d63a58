"""The FNN SAC update of learner/sac.cc in Python PyTorch, same shapes and order, for timing.

Usage: /usr/bin/python3 tests/benchmarks/sac_update.py --rows 2048 --threads 1 --iters 30
Prints the median milliseconds per update.
"""
import argparse
import math
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class Actor(nn.Module):
    def __init__(self, d, h=256):
        super().__init__()
        self.fc1, self.fc2 = nn.Linear(d, h), nn.Linear(h, h)
        self.mu, self.log_std = nn.Linear(h, 2), nn.Linear(h, 2)

    def forward(self, x):
        h = F.relu(self.fc2(F.relu(self.fc1(x))))
        mu = torch.tanh(self.mu(h))
        log_std = -20.0 + 11.0 * (torch.tanh(self.log_std(h)) + 1.0)
        z = mu + log_std.exp() * torch.randn_like(mu)
        normal = -0.5 * ((z - mu) * torch.exp(-log_std)) ** 2 - log_std - 0.5 * math.log(2 * math.pi)
        log_det = 2.0 * (math.log(2.0) - z - F.softplus(-2.0 * z))
        return torch.tanh(z), (normal - log_det).sum(-1, keepdim=True)


class Critic(nn.Module):
    def __init__(self, d, h=256):
        super().__init__()
        self.fc1, self.fc2, self.out = nn.Linear(d + 2, h), nn.Linear(h, h), nn.Linear(h, 1)

    def forward(self, x, a):
        return self.out(F.relu(self.fc2(F.relu(self.fc1(torch.cat([x, a], -1))))))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--rows", type=int, default=2048)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--iters", type=int, default=30)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    d, r = 18, args.rows
    actor, q1, q2 = Actor(d), Critic(d), Critic(d)
    q1t, q2t = Critic(d), Critic(d)
    q1t.load_state_dict(q1.state_dict())
    q2t.load_state_dict(q2.state_dict())
    for p_ in list(q1t.parameters()) + list(q2t.parameters()):
        p_.requires_grad_(False)
    log_alpha = torch.zeros(1, requires_grad=True)
    opt_a = torch.optim.Adam(actor.parameters(), lr=3e-4)
    opt_c = torch.optim.Adam(list(q1.parameters()) + list(q2.parameters()), lr=3e-3)
    opt_al = torch.optim.Adam([log_alpha], lr=3e-4)
    s, s2 = torch.randn(r, d), torch.randn(r, d)
    a, rew, nd = torch.rand(r, 2) * 2 - 1, -torch.rand(r, 1), torch.ones(r, 1)

    def update():
        alpha = log_alpha.exp().detach()
        with torch.no_grad():
            a2, lp2 = actor(s2)
            y = rew + 1.0 * nd * (torch.min(q1t(s2, a2), q2t(s2, a2)) - alpha * lp2)
        loss_c = F.mse_loss(q1(s, a), y) + F.mse_loss(q2(s, a), y)
        opt_c.zero_grad()
        loss_c.backward()
        opt_c.step()
        an, lp = actor(s)
        critic_params = list(q1.parameters()) + list(q2.parameters())
        for p_ in critic_params:  # as learner/sac.cc: input gradients only
            p_.requires_grad_(False)
        loss_a = (alpha * lp - torch.min(q1(s, an), q2(s, an))).mean()
        opt_a.zero_grad()
        loss_a.backward()
        for p_ in critic_params:
            p_.requires_grad_(True)
        opt_a.step()
        loss_al = -(log_alpha * (lp.detach() - 2.0)).mean()
        opt_al.zero_grad()
        loss_al.backward()
        opt_al.step()
        with torch.no_grad():
            for t, src in ((q1t, q1), (q2t, q2)):
                for pt, ps in zip(t.parameters(), src.parameters()):
                    pt.mul_(1 - 5e-3).add_(ps, alpha=5e-3)

    update()
    times = []
    for _ in range(args.iters):
        t0 = time.perf_counter()
        update()
        times.append((time.perf_counter() - t0) * 1e3)
    print(f"python_fnn_update rows={r} threads={args.threads} median_ms={statistics.median(times):.2f}")


if __name__ == "__main__":
    main()
