"""voxelgym.evogym.EvoSim.step() against EvoGym 2.0.0's own EvoSim.step(), same world, one run.

Both sides build the same world (a task's world file with EvoGym's benchmark body at the
task's cell), set uniform actions in [0.6, 1.6] from default_rng(12345) and step, resetting
at the task's step limit or when a step is unstable; EvoGym runs in its own interpreter
(``--evogym``, e.g. the venv shared/evogym-ref/setup.sh makes) as a subprocess and is never
imported here. Rounds alternate the two sides; the medians and their ratio are printed
(issue 30's bar: at least 5x).

    python benchmarks/evosim_compat.py --evogym /tmp/evogym-ref-venv/bin/python
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

import voxelgym

BODY = [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]

# The same script runs on both sides: only the import differs.
PROBE = r"""
import json, sys, time, contextlib, io
import numpy as np
with contextlib.redirect_stdout(io.StringIO()):
    if sys.argv[1] == "evogym":
        from evogym import EvoSim, EvoWorld
    else:
        from voxelgym.evogym import EvoSim, EvoWorld
world_file, x, y, limit, steps, body = sys.argv[2:8]
world = EvoWorld.from_json(world_file)
world.add_from_array("robot", np.array(json.loads(body)), int(x), int(y))
with contextlib.redirect_stdout(io.StringIO()):
    sim = EvoSim(world)
n = sim.get_dim_action_space("robot")
acts = np.random.default_rng(12345).uniform(0.6, 1.6, (int(steps) + 20, n))
for a in acts[:20]:
    sim.set_action("robot", a)
    sim.step()
sim.reset()
t0 = time.perf_counter()
for k, a in enumerate(acts[20:]):
    sim.set_action("robot", a)
    if sim.step() or (k + 1) % int(limit) == 0:
        sim.reset()
print(json.dumps(int(steps) / (time.perf_counter() - t0)))
"""


def rate(python: str, side: str, task: str, steps: int) -> float:
    spec = voxelgym.task(task)
    world = str(Path(voxelgym.__file__).parent / "worlds" / spec.world)
    x, y = spec.robot_at
    cmd = [python, "-c", PROBE, side, world, str(x), str(y), str(spec.max_episode_steps),
           str(steps), json.dumps(BODY)]  # fmt: skip
    one = dict.fromkeys(("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS"), "1")
    out = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **one})
    if out.returncode != 0:
        raise SystemExit(f"{side} on {task} failed:\n{out.stderr[-2000:]}")
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--evogym", metavar="PYTHON", help="EvoGym's interpreter (else voxelgym's side alone)"
    )
    ap.add_argument("--tasks", nargs="+", default=["Walker-v0", "Carrier-v0", "Climber-v0"])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    print(f"{'task':<16}{'EvoGym EvoSim':>15}{'voxelgym.evogym':>17}{'ratio':>8}  (steps/s, "
          f"median of {args.rounds} alternating rounds, one thread)")  # fmt: skip
    if not args.evogym:
        print("(no --evogym interpreter given: EvoGym's column and the ratio are left out)")
    for task in args.tasks:
        theirs, ours = [], []
        for r in range(args.rounds):
            order = ("evogym", "ours") if r % 2 == 0 else ("ours", "evogym")
            for side in order if args.evogym else ("ours",):
                python = args.evogym if side == "evogym" else sys.executable
                (theirs if side == "evogym" else ours).append(rate(python, side, task, args.steps))
        o = statistics.median(ours)
        if not theirs:
            print(f"{task:<16}{'-':>15}{o:>17,.0f}{'-':>8}", flush=True)
            continue
        t = statistics.median(theirs)
        print(f"{task:<16}{t:>15,.0f}{o:>17,.0f}{o / t:>7.1f}x", flush=True)


if __name__ == "__main__":
    main()
