"""Env steps per second through gymnasium.make and through VoxelVectorEnv (issue 4).

For each task: one env through ``gymnasium.make`` and the vector env with 4, 25 and 100 envs,
next to the raw batched engine with the same number of worlds; the last column is the
vector env's loss against the raw engine (target: below 20 %). Benchmark body and actions as
in sim_throughput.py. Best of ``--repeats`` runs (the VM's neighbours add noise).

Run: python benchmarks/env_throughput.py [--steps 400]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import voxelgym
import voxelsim as vs

BODY = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)


def best_rate(run, n_steps: int, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t0)
    return n_steps / best


def best_rates(runs, n_steps: int, repeats: int) -> list[float]:
    """Like :func:`best_rate` for several runs, alternated so that noise hits them alike."""
    best = [np.inf] * len(runs)
    for _ in range(repeats):
        for k, run in enumerate(runs):
            t0 = time.perf_counter()
            run()
            best[k] = min(best[k], time.perf_counter() - t0)
    return [n_steps / b for b in best]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(12345)
    print(
        f"{'task':<17}{'make(1)':>9}"
        + "".join(f"{f'vec({b})':>10}{f'raw({b})':>10}{'loss':>7}" for b in (4, 25, 100))
    )
    for task in sorted(voxelgym.TASKS):
        env = gym.make(voxelgym.env_id(task), body=BODY)
        env.reset(seed=0)
        acts = rng.uniform(0.6, 1.6, (args.steps, 11))

        def single(env=env, acts=acts):
            for a in acts:
                _, _, term, trunc, _ = env.step(a)
                if term or trunc:
                    env.reset()

        row = f"{task:<17}{best_rate(single, args.steps, args.repeats):>9,.0f}"
        for b in (4, 25, 100):
            steps = max(args.steps // (b // 4), 20)
            vec = voxelgym.VoxelVectorEnv([BODY] * b, task)
            vec.reset(seed=0)
            sim = vs.Simulator([voxelgym.task_world(task, BODY)] * b)
            va = rng.uniform(0.6, 1.6, (steps, b, 11))

            def vector(vec=vec, va=va):
                for a in va:
                    vec.step(a)

            def raw(sim=sim, va=va):
                for a in va:
                    unstable = sim.step(a)
                    if unstable.any():
                        sim.reset(unstable)

            v, r = best_rates((vector, raw), steps * b, args.repeats)
            row += f"{v:>10,.0f}{r:>10,.0f}{1 - v / r:>7.0%}"
        print(row)


if __name__ == "__main__":
    main()
