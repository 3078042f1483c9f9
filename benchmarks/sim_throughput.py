"""Env steps per second per core of voxelsim on EvoGym's task worlds (issues 3 and 29).

The benchmark body is the one EvoGym 2.0.0 was timed with (shared/evogym-ref/README.md) and
actions are uniform in [0.6, 1.6] from numpy.random.default_rng(12345). Worlds that become
unstable are reset, as an env would. Prints steps/s for B = 1, 25 and 100 worlds stepped
together (copies of one body: lane groups of four), with 1 and 2 numba threads, the 100 worlds
also stepped one by one (``lanes=False``), next to EvoGym's single-thread figures measured on this
machine, plus numba compile/cache-load time (sim_breakdown.py splits a substep into its parts).

With ``--evogym PYTHON`` (an interpreter that has ``evogym`` installed, e.g. the venv that
shared/evogym-ref/setup.sh makes), EvoGym itself is timed in the same run, task by task right
before voxelsim, and the ratios are taken against those figures instead of the stored ones.
EvoGym is only run as a subprocess, through its public API; it is never imported here.

Run: python benchmarks/sim_throughput.py [--steps 1000] [--tasks Carrier-v0 ... | --tasks all]
         [--evogym /tmp/evogym-ref-venv/bin/python]
(the default tasks are the four with stored EvoGym figures; ``all`` is every registered task,
which needs ``--evogym``). A task EvoGym crashes on is shown without its figure.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import time

import numba
import numpy as np

import voxelgym
import voxelsim as vs

BENCH_BODY = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)
# EvoGym 2.0.0 env.step()/s, one thread, this machine (shared/evogym-ref/data/bench.json)
EVOGYM = {"Walker-v0": 631, "Carrier-v0": 565, "Pusher-v0": 573, "BridgeWalker-v0": 326}


# Timed in EvoGym's interpreter: gymnasium env.step() and the bare EvoSim.step() per second,
# one thread, the benchmark body, actions from default_rng(12345), reset at episode end.
EVOGYM_PROBE = r"""
import contextlib, io, json, sys, time, warnings
import numpy as np
import gymnasium as gym
with contextlib.redirect_stdout(io.StringIO()):
    import evogym.envs  # registers the tasks
    from evogym import get_full_connectivity
task, steps, repeats, body = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
body = np.array(json.loads(body), dtype=float)
with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
    warnings.simplefilter("ignore")
    env = gym.make(task, body=body, connections=get_full_connectivity(body))
env.reset(seed=0)
acts = np.random.default_rng(12345).uniform(0.6, 1.6, (steps + 20, env.action_space.shape[0]))
for a in acts[:20]:
    env.step(a)
best_env = best_sim = float("inf")
sim, cap = env.unwrapped.simulator, env.spec.max_episode_steps
for _ in range(repeats):
    env.reset()
    t0 = time.perf_counter()
    for a in acts[20:]:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    best_env = min(best_env, time.perf_counter() - t0)
    env.reset()
    t0 = time.perf_counter()
    for k, a in enumerate(acts[20:]):
        sim.set_action("robot", a)
        if sim.step() or (k + 1) % cap == 0:
            sim.reset()
    best_sim = min(best_sim, time.perf_counter() - t0)
print(json.dumps({"env": steps / best_env, "sim": steps / best_sim}))
"""


def evogym_throughput(python: str, task: str, steps: int, repeats: int) -> dict | None:
    """EvoGym's env.step() and EvoSim.step() per second, one thread, timed in ``python``;
    None when EvoGym crashes on the task (a signal, as its simulator does on Traverser-v0)."""
    one = dict.fromkeys(("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"), "1")
    body = json.dumps(BENCH_BODY.tolist())
    cmd = [python, "-c", EVOGYM_PROBE, task, str(steps), str(repeats), body]
    try:
        out = subprocess.run(
            cmd, capture_output=True, text=True, check=True, env={**os.environ, **one}
        )
    except subprocess.CalledProcessError as err:
        if err.returncode < 0:
            return None
        detail = err.stderr or str(err)
        raise SystemExit(
            f"--evogym {python}: could not time EvoGym on {task}:\n{detail}"
        ) from None
    except OSError as err:
        detail = str(err)
        msg = f"--evogym {python}: could not time EvoGym on {task}:\n{detail}"
        raise SystemExit(msg) from None
    return json.loads(out.stdout.strip().splitlines()[-1])


def throughput(
    task: str, n_worlds: int, steps: int, threads: int, repeats: int, lanes: bool = True
) -> float:
    """Env steps per second (all worlds together): best of ``repeats`` runs of ``steps``.

    The best run is reported because this VM's other tenants make single runs vary by up to
    2x; the best is the figure least disturbed by them.
    """
    numba.set_num_threads(threads)
    sim = vs.Simulator([voxelgym.task_world(task, BENCH_BODY)] * n_worlds, lanes=lanes)
    limit = voxelgym.task(task).max_episode_steps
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
            if sim.steps.max() >= limit or unstable.any():
                sim.reset(unstable | (sim.steps >= limit))
        best = min(best, time.perf_counter() - t0)
    return n_worlds * steps / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--tasks", nargs="*", default=list(EVOGYM))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--evogym", metavar="PYTHON", help="time EvoGym in this interpreter in the same run"
    )
    parser.add_argument(
        "--brief",
        action="store_true",
        help="only one world and 100 worlds, one thread (the table of every task)",
    )
    args = parser.parse_args()
    if args.tasks == ["all"]:
        if args.evogym is None:
            raise SystemExit("--tasks all needs --evogym PYTHON (no stored EvoGym figures)")
        args.tasks = list(voxelgym.TASKS)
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
    if args.brief:
        cols = [(1, 1, True), (100, 1, True)]
    raw: dict[str, float] = {}
    head = "".join(f"{f'B={b} t={t}' + ('' if ln else ' alone'):>19}" for b, t, ln in cols)
    which = "EvoGym" if args.evogym is None else "EvoGym*"
    print(f"\nenv steps/s per core{'':<3}{which:>8}{head}   best x EvoGym")
    for task in args.tasks:
        row, ratios = [], []
        ref = EVOGYM.get(task)
        if args.evogym is not None:
            measured = evogym_throughput(args.evogym, task, args.steps, args.repeats)
            ref = round(measured["env"]) if measured else None
            if measured:
                raw[task] = measured["sim"]
        for b, t, lanes in cols:
            steps = max(args.steps // max(1, b // 5), 40)
            per_core = throughput(task, b, steps, t, args.repeats, lanes) / t
            row.append(f"{per_core:>19,.0f}")
            ratios.append(per_core / ref if ref else float("nan"))
        shown = f"{ref:>8}" if ref else f"{'crash':>8}"
        best = f"{max(ratios):>6.1f}x" if ref else "  (EvoGym crashed)"
        print(f"{task:<23}{shown}{''.join(row)}   {best}")
    if args.evogym is None:
        print("EvoGym: stored single-thread env.step()/s (shared/evogym-ref/data/bench.json)")
    else:
        sims = ", ".join(f"{t} {v:,.0f}" for t, v in raw.items())
        print(f"EvoGym*: env.step()/s timed in this run ({args.evogym}); EvoSim.step()/s {sims}")
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


if __name__ == "__main__":
    main()
