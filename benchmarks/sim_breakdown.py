"""Where a substep's time goes in voxelsim (issue 3): time with one part switched off.

This VM has no hardware counters and callgrind makes numba recompile, so the breakdown comes
from variant builds: the package source is copied to a temporary folder, one part of the
substep is removed from ``_kernels.py`` by a textual edit, and each variant steps the same
world in its own process (best of ``--repeats``). A part's cost is the time the full build
takes minus the time without it. The variants' physics is wrong on purpose; only their time
is used, and a variant's physics can change how much work the others do (a body without
projection moves differently), which the last line reports as interactions.

Run: python benchmarks/sim_breakdown.py [--task Carrier-v0] [--steps 400]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import voxelsim

SRC = Path(voxelsim.__file__).parent

# part -> (text in _kernels.py, replacement)
VARIANTS = {
    "contacts (boxes, broad and narrow phase)": [
        (
            "        for i in range(dsurf.shape[0]):\n            _cell_box(",
            "        for i in range(0):\n            _cell_box(",
        ),
        (
            "        for oi in range(o0, o1):\n            count = 0",
            "        for oi in range(o0, o0):\n            count = 0",
        ),
        ("        _narrow(cx, buf, n)\n        # 2.", "        # 2."),
    ],
    "  of which: terrain pairs (broad phase)": [
        (
            "                        n, resume = _static_pairs("
            "boxes, static, buf, n, ox, oj, oi, False, resume)\n",
            "                        resume = -1\n",
        ),
        (
            "                        n, resume = _static_pairs("
            "boxes, static, buf, n, ox, oi, oj, True, resume)\n",
            "                        resume = -1\n",
        ),
    ],
    "  of which: narrow phase": [
        ("        _narrow(cx, buf, n)\n        # 2.", "        # 2."),
        (
            "                        _narrow(cx, buf, n)\n                        n = 0\n",
            "                        n = 0\n",
        ),
    ],
    "rest-length relaxation": [
        ("            rest[i] = d + K.RELAX * (goal[aspr[i]] - d)\n", "            pass\n"),
    ],
    "RK4 (4 force evaluations)": [
        ("        _rk4(sp, pts, fixed, (pos, vel), scratch)\n", ""),
    ],
    "edge-length projection": [
        ("        _project(sp0, dyn, fixed, pos, st.delta, rigid)\n", ""),
    ],
}

TIMER = """
import sys, time
import numpy as np
sys.path.insert(0, {root!r})
import voxelsim as vs
assert vs.__file__.startswith({root!r}), vs.__file__
body = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)
sim = vs.Simulator([vs.worlds.TASK_WORLDS[{task!r}](body)])
rng = np.random.default_rng(12345)
acts = rng.uniform(0.6, 1.6, ({steps} + 20, 1, sim.max_actuators))
for a in acts[:20]:
    sim.step(a)
best = 1e9
for _ in range({repeats}):
    sim.reset()
    t0 = time.perf_counter()
    for a in acts[20:]:
        if sim.step(a).any() or sim.steps.max() >= 500:
            sim.reset()
    best = min(best, time.perf_counter() - t0)
print(best / {steps} / 30 * 1e6)
"""


def build(dest: Path, edits) -> Path:
    pkg = dest / "voxelsim"
    shutil.copytree(SRC, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    k = pkg / "_kernels.py"
    text = k.read_text()
    for old, new in edits:
        if old not in text:
            raise SystemExit(f"variant edit no longer matches _kernels.py: {old[:60]!r}")
        text = text.replace(old, new)
    k.write_text(text)
    return dest


def time_variant(root: Path, task: str, steps: int, repeats: int) -> float:
    code = TIMER.format(root=str(root), task=task, steps=steps, repeats=repeats)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="Carrier-v0")
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        full = time_variant(build(Path(tmp) / "full", []), args.task, args.steps, args.repeats)
        rate = 1e6 / (30 * full)
        print(f"{args.task}, one world: {full:.2f} us per substep ({rate:,.0f} env steps/s)")
        print(f"{'part':<44}{'us/substep':>11}{'share':>8}")
        rest = full
        for i, (name, edits) in enumerate(VARIANTS.items()):
            root = build(Path(tmp) / f"v{i}", edits)
            t = time_variant(root, args.task, args.steps, args.repeats)
            cost = full - t
            if not name.startswith(" "):  # sub-parts are already in their part
                rest -= cost
            print(f"{name:<44}{cost:>11.2f}{cost / full:>8.0%}")
        every = [e for n, v in VARIANTS.items() if not n.startswith(" ") for e in v]
        alone = time_variant(build(Path(tmp) / "none", every), args.task, args.steps, args.repeats)
        name = "bookkeeping (all parts off: actions, velocities)"
        print(f"{name:<44}{alone:>11.2f}{alone / full:>8.0%}")
        name = "interactions (full - parts - bookkeeping)"
        print(f"{name:<44}{rest - alone:>11.2f}{(rest - alone) / full:>8.0%}")


if __name__ == "__main__":
    main()
