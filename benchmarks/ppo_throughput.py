"""PPO iterations per second on voxelgym's Carrier-v0 for 1, 5 and 25 controllers (issue 6).

One iteration of K controllers is K x 512 env steps plus K updates, run as one batched
program. Prints the time per iteration split into simulation, policy (forward + sampling)
and update, and env steps per second. Target: 25 bodies in under 1.5 s per iteration.

``--workers N`` also times the way ``codesign`` trains a population: K bodies split into N
contiguous shards, one single-threaded process per shard, each padded to the task's largest
body; the figure is the wall time of one iteration of the whole population (all shards start
together, the slowest one counts). ``--bodies random`` draws the population with EvoGym's
body sampler (as a co-design run's first generation) instead of the benchmark body.

Run: python benchmarks/ppo_throughput.py [--iterations 3] [--workers 2] [--bodies random]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np

from codesign.workers import one_thread_environment

BODY = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)
TASK = "Carrier-v0"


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


def population(kind: str, K: int) -> list[np.ndarray]:
    if kind == "benchmark":
        return [BODY] * K
    import morph_evolve as me

    rng = np.random.default_rng(0)
    return [me.sample_body((5, 5), rng) for _ in range(K)]


def make_trainer(bodies: list[np.ndarray], pad: bool):
    import ppo_lite as pl
    import voxelgym

    cfg = pl.PPOConfig()
    kw = {"pad_to": voxelgym.max_dims(TASK, (5, 5))} if pad else {}
    env = TimedEnv(
        voxelgym.VoxelVectorEnv(
            [b for b in bodies for _ in range(cfg.num_envs)], TASK, action_shift=True, **kw
        )
    )
    ev = voxelgym.VoxelVectorEnv(bodies, TASK, action_shift=True, **kw)
    seeds = list(np.random.default_rng(0).integers(0, 1000, len(bodies)))
    return pl.PopulationTrainer(env, ev, len(bodies), cfg, seeds=seeds), env, cfg


def time_trainer(bodies, iterations: int, pad: bool, barrier=None) -> tuple[float, float]:
    """(seconds per iteration, simulation seconds per iteration) after one warm-up iteration."""
    trainer, env, _ = make_trainer(bodies, pad)
    trainer.train(1)  # warm-up (compilation, first episodes)
    if barrier is not None:
        barrier.wait()
    env.seconds = 0.0
    t0 = time.perf_counter()
    trainer.train(iterations)
    return (time.perf_counter() - t0) / iterations, env.seconds / iterations


def _shard(bodies, iterations, barrier, queue) -> None:
    import numba
    import torch

    numba.set_num_threads(1)
    torch.set_num_threads(1)
    queue.put(time_trainer(bodies, iterations, True, barrier))


def time_workers(bodies, iterations: int, workers: int) -> tuple[float, float]:
    """Wall seconds per iteration of the whole population in ``workers`` processes."""
    ctx = mp.get_context("spawn")
    barrier, queue = ctx.Barrier(workers), ctx.Queue()
    shards = np.array_split(np.arange(len(bodies)), workers)
    procs = [
        ctx.Process(target=_shard, args=([bodies[i] for i in s], iterations, barrier, queue))
        for s in shards
    ]
    with one_thread_environment():  # the pools codesign's workers run with
        for p in procs:
            p.start()
    results = [queue.get() for _ in procs]
    for p in procs:
        p.join()
    return max(r[0] for r in results), max(r[1] for r in results)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (one process)")
    parser.add_argument("--workers", type=int, default=0, help="also time K=25 in N processes")
    parser.add_argument("--bodies", choices=("benchmark", "random"), default="benchmark")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 5, 25])
    args = parser.parse_args()
    import torch

    torch.set_num_threads(args.threads)
    print(f"{TASK}, {args.bodies} bodies: mean of {args.iterations} iterations after a warm-up")
    print(f"{'K':>3}{'procs':>6}{'s/iter':>9}{'sim':>8}{'policy+update':>15}{'env steps/s':>13}")
    steps_per_body = 4 * 128
    for K in args.sizes:
        bodies = population(args.bodies, K)
        total, sim = time_trainer(bodies, args.iterations, pad=False)
        rate = K * steps_per_body / total
        print(f"{K:>3}{1:>6}{total:>9.2f}{sim:>8.2f}{total - sim:>15.2f}{rate:>13,.0f}")
    if args.workers > 1:
        K = max(args.sizes)
        total, sim = time_workers(population(args.bodies, K), args.iterations, args.workers)
        rate = K * steps_per_body / total
        print(f"{K:>3}{args.workers:>6}{total:>9.2f}{sim:>8.2f}{total - sim:>15.2f}{rate:>13,.0f}")


if __name__ == "__main__":
    main()
