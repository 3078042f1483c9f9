"""Alternating A/B timing of voxelsim (or another package): this checkout against another
commit, in one run.

This VM's speed drifts by up to 2x between days and by several per cent within minutes, so
an engine change is judged only by rounds that alternate the two versions (A B, then B A, ...)
and by the median of each side. The other commit is checked out once as a git worktree (its
numba cache compiles there on first use) and each side runs in its own interpreter with its
``packages/voxelsim/src`` first on ``PYTHONPATH`` (``--package voxelgym`` swaps voxelgym's
instead, for a change of the envs); everything else comes from this checkout.

Modes:
- ``sim`` (default): env steps per second, one numba thread, for each task and world count in
  ``--worlds``, each timing ``--chunk`` world-steps but at least 300 steps (copies of the
  benchmark body of sim_throughput.py, uniform actions in [0.6, 1.6] from default_rng(12345),
  unstable worlds reset).
- ``ppo``: PPO iterations per second of 25 Carrier bodies (benchmarks/ppo_throughput.py
  --sizes 25: sampling, simulation and update), the other packages from this checkout.

The rule it serves (docs/design.md): an exact shortcut stays only if it pays at least 3 % on
the one-world or the 100-world figure of some task, as the median of alternating runs.

Run: python benchmarks/ab_engine.py --base HEAD~1 [--this REV] [--rounds 9] [--mode sim|ppo]
         [--tasks Carrier-v0 ...] [--worlds 1 100] [--chunk 3000] [--package voxelgym]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASKS = ("Walker-v0", "Carrier-v0", "Pusher-v0", "BridgeWalker-v0")

# A worker per side and round: builds every case once, then times one case per request, so the
# two sides alternate case by case in short chunks (most of the VM's drift is slower than that)
# and each round gets a fresh interpreter (the JIT code's layout changes a figure by a few %).
SIM_WORKER = r"""
import json, sys, time
import numba, numpy as np
import voxelsim as vs
numba.set_num_threads(1)
body = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)
cases, chunk = json.loads(sys.argv[1]), int(sys.argv[2])
sims, acts = {}, {}
for task, n_worlds in cases:
    key, steps = f"{task} x{n_worlds}", max(300, chunk // n_worlds)
    sims[key] = vs.Simulator([vs.worlds.TASK_WORLDS[task](body)] * n_worlds)
    rng = np.random.default_rng(12345)
    acts[key] = rng.uniform(0.6, 1.6, (steps, n_worlds, sims[key].max_actuators))
    for a in acts[key][:20]:
        sims[key].reset(sims[key].step(a))
print("ready", flush=True)
for line in sys.stdin:
    key = line.strip()
    sim = sims[key]
    t0 = time.perf_counter()
    for a in acts[key]:
        sim.reset(sim.step(a))
    seconds = time.perf_counter() - t0
    print(json.dumps(acts[key].shape[0] * acts[key].shape[1] / seconds), flush=True)
"""


def worktree(rev: str) -> Path:
    """A checkout of ``rev`` (made once, kept between runs so its numba cache survives)."""
    sha = subprocess.run(
        ["git", "rev-parse", rev], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.strip()
    path = Path(tempfile.gettempdir()) / f"voxelsim-ab-{sha[:12]}"
    if not path.exists():
        print(f"checking out {rev} ({sha[:12]}) at {path}", flush=True)
        # a registered worktree whose folder was deleted (a cleaned /tmp) blocks a new one
        subprocess.run(["git", "worktree", "prune"], cwd=ROOT, check=True, capture_output=True)
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(path), sha],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
    return path


SWAPPED = ["voxelsim"]  # the package whose source each side takes from its own tree


def side_env(tree: Path) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(tree / "packages" / SWAPPED[0] / "src"))
    env.update(NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    return env


class SimSide:
    """A worker interpreter with one side's voxelsim, timing one case per call."""

    def __init__(self, tree: Path, cases: list[list], chunk: int) -> None:
        cmd = [sys.executable, "-c", SIM_WORKER, json.dumps(cases), str(chunk)]
        self.proc = subprocess.Popen(
            cmd, env=side_env(tree), stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )
        if self.proc.stdout.readline().strip() != "ready":
            raise SystemExit(f"the worker for {tree} did not start")

    def time(self, case: str) -> float:
        self.proc.stdin.write(case + "\n")
        self.proc.stdin.flush()
        return float(self.proc.stdout.readline())

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def ppo_rate(tree: Path, iterations: int) -> float:
    """PPO iterations per second of 25 Carrier bodies with ``tree``'s voxelsim."""
    cmd = [sys.executable, str(ROOT / "benchmarks" / "ppo_throughput.py"), "--sizes", "25"]
    cmd += ["--iterations", str(iterations)]
    result = subprocess.run(cmd, env=side_env(tree), check=True, capture_output=True, text=True)
    return 1.0 / float(result.stdout.strip().splitlines()[-1].split()[2])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", default="HEAD", help="the commit to compare with")
    parser.add_argument(
        "--this",
        default=None,
        help="a commit instead of this checkout (edits then cannot leak in)",
    )
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--mode", choices=("sim", "ppo"), default="sim")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), choices=TASKS)
    parser.add_argument("--worlds", nargs="+", type=int, default=[1, 100])
    parser.add_argument(
        "--chunk", type=int, default=3000, help="world-steps per timing (at least 300 steps)"
    )
    parser.add_argument("--iterations", type=int, default=3, help="PPO iterations (ppo)")
    parser.add_argument(
        "--package",
        default="voxelsim",
        choices=("voxelsim", "voxelgym"),
        help="whose source the two sides differ in (the rest is this checkout's)",
    )
    args = parser.parse_args()
    SWAPPED[0] = args.package

    trees = {"base": worktree(args.base), "this": worktree(args.this) if args.this else ROOT}
    print("starting both sides (a cold numba cache compiles first, about a minute)", flush=True)
    if args.mode == "sim":
        cases = [[task, n] for task in args.tasks for n in args.worlds]
        names = [f"{task} x{n}" for task, n in cases]
        for tree in trees.values():  # compile or load the cache before timing
            SimSide(tree, [cases[0]], 20).close()
    else:
        names = ["iterations/s, 25 Carrier bodies"]
        for tree in trees.values():
            ppo_rate(tree, 1)
        timer = {
            name: (lambda _c, t=tree: ppo_rate(t, args.iterations)) for name, tree in trees.items()
        }
    runs = {side: {case: [] for case in names} for side in trees}
    for r in range(args.rounds):
        order = ("base", "this") if r % 2 == 0 else ("this", "base")
        if args.mode == "sim":  # new interpreters each round: code layout varies run to run
            sides = {name: SimSide(tree, cases, args.chunk) for name, tree in trees.items()}
            timer = {name: side.time for name, side in sides.items()}
        for case in names:  # each case's two sides back to back
            for side in order:
                runs[side][case].append(timer[side](case))
        if args.mode == "sim":
            for side in sides.values():
                side.close()
        print(f"round {r + 1}/{args.rounds} done", flush=True)
    this = args.this or "this checkout"
    print(
        f"\nmedian of {args.rounds} alternating rounds (higher is faster); "
        f"base {args.base}, this: {this}"
    )
    print(f"{'case':<34}{'base':>11}{'this':>11}{'this/base':>10}  median ratio, quartiles")
    for case in names:
        base, this = runs["base"][case], runs["this"][case]
        ratios = sorted(t / b for b, t in zip(base, this, strict=True))
        q1, q2, q3 = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
        mb, mt = statistics.median(base), statistics.median(this)
        fmt = ",.0f" if mb >= 100 else ".3f"
        spread = f"{q2:.3f} [{q1:.3f}, {q3:.3f}]"
        print(f"{case:<34}{mb:>11{fmt}}{mt:>11{fmt}}{mt / mb:>10.3f}  {spread}")


if __name__ == "__main__":
    main()
