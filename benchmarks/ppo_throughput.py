"""PPO iterations per second on voxelgym's Carrier-v0 for 1, 5 and 25 controllers (issue 6).

One iteration of K controllers is K x 512 env steps plus K updates, run as one batched
program. Prints the time per iteration split into simulation, policy (forward + sampling)
and update, and env steps per second. Target: 25 bodies in under 1.5 s per iteration.

Run: python benchmarks/ppo_throughput.py [--iterations 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

import ppo_lite as pl
import voxelgym

BODY = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)


class TimedEnv:
    """Wraps a vector env and accumulates the wall time spent in ``step``/``reset``."""

    def __init__(self, env):
        self.env, self.seconds = env, 0.0

    def __getattr__(self, name):
        return getattr(self.env, name)

    def step(self, actions):
        t0 = time.perf_counter()
        out = self.env.step(actions)
        self.seconds += time.perf_counter() - t0
        return out

    def reset(self, **kw):
        t0 = time.perf_counter()
        out = self.env.reset(**kw)
        self.seconds += time.perf_counter() - t0
        return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    cfg = pl.PPOConfig()
    rng = np.random.default_rng(0)
    print(f"{'K':>3}{'s/iter':>9}{'sim':>8}{'policy+update':>15}{'env steps/s':>13}")
    for K in (1, 5, 25):
        bodies = [BODY] * K
        env = TimedEnv(
            voxelgym.VoxelVectorEnv(
                [b for b in bodies for _ in range(4)], "Carrier-v0", action_shift=True
            )
        )
        ev = voxelgym.VoxelVectorEnv(bodies, "Carrier-v0", action_shift=True)
        t = pl.PopulationTrainer(env, ev, K, cfg, seeds=list(rng.integers(0, 1000, K)))
        t.train(1)  # warm-up (compilation)
        env.seconds = 0.0
        t0 = time.perf_counter()
        t.train(args.iterations)
        total = (time.perf_counter() - t0) / args.iterations
        sim = env.seconds / args.iterations
        steps = K * cfg.num_envs * cfg.num_steps / total
        print(f"{K:>3}{total:>9.2f}{sim:>8.2f}{total - sim:>15.2f}{steps:>13,.0f}")


if __name__ == "__main__":
    main()
