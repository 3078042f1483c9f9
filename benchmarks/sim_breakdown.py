"""Where an env step's time goes in voxelsim (issue 3), from the CPU's cycle counter.

Each task world runs in its own process with ``VOXELSIM_PROFILE=1``, which compiles the kernels
with a time-stamp-counter read between the phases of a substep (``voxelsim._pack.PHASES``) and
adds the cycles to ``State.prof``. The physics is the normal build's: the same bodies do the
same work, and the counter reads (a few tens of cycles each, ~13 per substep) are the only
extra. Times are converted with the counter's frequency, measured against ``perf_counter``;
"outside the kernel" is the wall time not spent in any phase (the Python call, argument
unboxing and the thread-pool launch).

Run: python benchmarks/sim_breakdown.py [--tasks Carrier-v0 BridgeWalker-v0] [--worlds 1]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

PROBE = r"""
import json, sys, time
import numba
import numpy as np
import voxelgym
import voxelsim as vs
from voxelsim._jit import PROFILE, cycle_counter
from voxelsim._pack import PHASES

assert PROFILE, "VOXELSIM_PROFILE=1 must be set before voxelsim is imported"
BODY = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)
task, B, steps, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
counter = numba.njit(lambda: cycle_counter())
counter()
c0, t0 = counter(), time.perf_counter()
time.sleep(0.3)
hz = (counter() - c0) / (time.perf_counter() - t0)

sim = vs.Simulator([voxelgym.task_world(task, BODY)] * B)
rng = np.random.default_rng(12345)
acts = rng.uniform(0.6, 1.6, (steps + 20, B, sim.max_actuators))
for a in acts[:20]:
    sim.step(a)
best = None
for _ in range(repeats):
    sim.reset()
    sim._state.prof[:] = 0
    t = time.perf_counter()
    for a in acts[20:]:
        unstable = sim.step(a)
        done = unstable | (sim.steps >= 500)
        if done.any():
            sim.reset(done)
    wall = time.perf_counter() - t
    if best is None or wall < best[0]:
        best = (wall, sim._state.prof.sum(axis=0).astype(float))
wall, cycles = best
print(json.dumps({"hz": hz, "wall": wall, "cycles": cycles.tolist(), "phases": PHASES}))
"""


def profile(task: str, worlds: int, steps: int, repeats: int) -> dict:
    env = dict(os.environ, VOXELSIM_PROFILE="1", NUMBA_NUM_THREADS="1")
    cmd = [sys.executable, "-c", PROBE, task, str(worlds), str(steps), str(repeats)]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if out.returncode:
        raise SystemExit(f"profiling {task} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--tasks", nargs="+", default=["Walker-v0", "Carrier-v0", "Pusher-v0", "BridgeWalker-v0"]
    )
    parser.add_argument("--worlds", type=int, default=1, help="worlds stepped together")
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    args = parser.parse_args()
    results = {t: profile(t, args.worlds, args.steps, args.repeats) for t in args.tasks}
    phases = next(iter(results.values()))["phases"]
    substeps = args.steps * 30 * args.worlds
    print(
        f"us per substep and world ({args.worlds} world(s), one thread, best of {args.repeats} "
        f"runs of {args.steps} env steps; share of the wall time in brackets)"
    )
    print(f"{'phase':<32}" + "".join(f"{t:>20}" for t in args.tasks))

    def row(name: str, values: list[tuple[float, float]]) -> None:
        print(f"{name:<32}" + "".join(f"{us:>12.3f} ({share:>4.0%})" for us, share in values))

    for i, name in enumerate(phases):
        row(
            name,
            [
                (r["cycles"][i] / r["hz"] / substeps * 1e6, r["cycles"][i] / r["hz"] / r["wall"])
                for r in results.values()
            ],
        )
    outside = [r["wall"] - sum(r["cycles"]) / r["hz"] for r in results.values()]
    row(
        "outside the kernel",
        [
            (o / substeps * 1e6, o / r["wall"])
            for o, r in zip(outside, results.values(), strict=True)
        ],
    )
    row("total", [(r["wall"] / substeps * 1e6, 1.0) for r in results.values()])
    print(
        f"{'env steps/s (profiling build)':<32}"
        + "".join(f"{args.steps * args.worlds / r['wall']:>20,.0f}" for r in results.values())
    )


if __name__ == "__main__":
    main()
