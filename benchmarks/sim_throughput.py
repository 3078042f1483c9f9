"""Env steps per second per core of voxelsim on the four task worlds (issue 3).

The benchmark body is the one EvoGym 2.0.0 was timed with (shared/evogym-ref/README.md) and
actions are uniform in [0.6, 1.6] from numpy.random.default_rng(12345). Worlds that become
unstable are reset, as an env would. Prints steps/s for B = 1, 25 and 100 worlds stepped
together (copies of one body: lane groups of four), with 1 and 2 numba threads, the 100 worlds
also stepped one by one (``lanes=False``), next to EvoGym's single-thread figures measured on this
machine, plus numba compile/cache-load time (sim_breakdown.py splits a substep into its parts).

Run: python benchmarks/sim_throughput.py [--steps 1000] [--tasks Carrier-v0 ...]
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

import voxelsim as vs

BENCH_BODY = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)
# EvoGym 2.0.0 env.step()/s, one thread, this machine (shared/evogym-ref/data/bench.json)
EVOGYM = {"Walker-v0": 631, "Carrier-v0": 565, "Pusher-v0": 573, "BridgeWalker-v0": 326}


def throughput(
    task: str, n_worlds: int, steps: int, threads: int, repeats: int, lanes: bool = True
) -> float:
    """Env steps per second (all worlds together): best of ``repeats`` runs of ``steps``.

    The best run is reported because this VM's other tenants make single runs vary by up to
    2x; the best is the figure least disturbed by them.
    """
    numba.set_num_threads(threads)
    sim = vs.Simulator([vs.worlds.TASK_WORLDS[task](BENCH_BODY)] * n_worlds, lanes=lanes)
    rng = np.random.default_rng(12345)
    acts = rng.uniform(0.6, 1.6, (steps + 20, n_worlds, sim.max_actuators))
    for a in acts[:20]:  # warm-up
        sim.step(a)
    best = np.inf
    for _ in range(repeats):
        sim.reset()
        t0 = time.perf_counter()
        for a in acts[20:]:
            unstable = sim.step(a)
            if sim.steps.max() >= 500 or unstable.any():
                sim.reset(unstable | (sim.steps >= 500))
        best = min(best, time.perf_counter() - t0)
    return n_worlds * steps / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--tasks", nargs="*", default=list(EVOGYM))
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    t0 = time.perf_counter()
    vs.Simulator([vs.worlds.walker(BENCH_BODY)]).step(np.ones((1, 11)))
    print(
        f"voxelsim {vs.__version__}, numba {numba.__version__}; first step (compile or cache "
        f"load) {time.perf_counter() - t0:.1f} s; {numba.config.NUMBA_NUM_THREADS} threads max"
    )
    # (worlds, threads, lane groups): the worlds are copies of one body, so they step in lane
    # groups of four; the "alone" column steps the same 100 worlds one by one
    cols = [(1, 1, True), (25, 1, True), (100, 1, True), (100, 1, False), (25, 2, True)]
    cols += [(100, 2, True)]
    head = "".join(f"{f'B={b} t={t}' + ('' if ln else ' alone'):>19}" for b, t, ln in cols)
    print(f"\nenv steps/s per core{'':<3}{'EvoGym':>8}{head}   best x EvoGym")
    for task in args.tasks:
        row, ratios = [], []
        for b, t, lanes in cols:
            steps = max(args.steps // max(1, b // 5), 40)
            per_core = throughput(task, b, steps, t, args.repeats, lanes) / t
            row.append(f"{per_core:>19,.0f}")
            ratios.append(per_core / EVOGYM[task])
        print(f"{task:<23}{EVOGYM[task]:>8}{''.join(row)}   {max(ratios):>6.1f}x")
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


if __name__ == "__main__":
    main()
