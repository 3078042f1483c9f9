"""What a newcomer waits for: compiling the engine from scratch, starting with the cache, and
the README's main command (`codesign run --preset quick`) with the cache warm.

Compile times are measured in fresh processes with an empty ``NUMBA_CACHE_DIR`` (the cold
start) and then with that cache filled (the cached start), each stepping every kernel once
(``codesign.engine.warm_up``, as a worker steps: one numba thread). The cold start also
prints where its time goes: every compiled kernel's own compile time (its span minus the
kernels compiled inside it, from numba's compile events), largest first. The quick preset
runs ``--rounds`` times into temporary folders with ``--workers`` workers; the median wall
time is printed. Quote these figures with the date and the machine; they move with the
machine's load.

    python benchmarks/first_run.py [--rounds 3] [--workers 2] [--kernels 12]

``--base-tree DIR`` (a checkout of another commit, e.g. ``git worktree add DIR REV``) instead
times cold compiles of that checkout's engine and of this one alternately, ``--cold-rounds``
of each (base, this, this, base, ...), each in a fresh process with an empty cache and that
side's voxelsim, voxelgym and codesign first on ``PYTHONPATH``, and prints both medians and
their ratio: how a change moved the first run, measured side by side. With ``--whole`` each
round is instead the whole cold first run of the README's main command, compile included:
``codesign run --preset quick`` with ``--workers`` workers and an empty cache.

    python benchmarks/first_run.py --base-tree DIR [--cold-rounds 2] [--whole]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

WARM_UP = "from codesign import engine; engine.warm_up('Walker-v0')"
# the warm-up under numba's compile events: prints {kernel: [own seconds, compiles]} as JSON
PER_KERNEL = """
import json
from numba.core import event
from codesign import engine
with event.install_recorder("numba:compile") as rec:
    engine.warm_up("Walker-v0")
stack, own = [], {}
for ts, ev in rec.buffer:
    f = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
    name = f"{f.__module__}.{f.__qualname__}" if f else "?"
    if ev.is_start:
        stack.append([name, ts, 0.0])
        continue
    name, start, inner = stack.pop()
    if stack:
        stack[-1][2] += ts - start
    entry = own.setdefault(name, [0.0, 0])
    entry[0] += ts - start - inner
    entry[1] += 1
print(json.dumps(own))
"""


def per_kernel(env: dict) -> tuple[float, dict]:
    """Wall seconds of a cold warm-up and each kernel's own compile seconds and count."""
    import json

    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", PER_KERNEL], check=True, env=env, capture_output=True, text=True
    )
    return time.perf_counter() - t0, json.loads(out.stdout.strip().splitlines()[-1])


def timed(cmd: list[str], env: dict | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, capture_output=True, text=True)
    return time.perf_counter() - t0


def side_env(tree: Path, cache: str) -> dict:
    """The environment of one side of an A/B: its packages first, its own empty cache."""
    paths = [str(tree / "packages" / p / "src") for p in ("voxelsim", "voxelgym", "codesign")]
    old = os.environ.get("PYTHONPATH")
    return dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=os.pathsep.join(
        paths + ([old] if old else [])))  # fmt: skip


def quick_run(workers: int, folder: Path) -> list[str]:
    """The README's main command, run into ``folder``."""
    codesign = Path(sys.executable).parent / "codesign"
    base = [str(codesign)] if codesign.exists() else [sys.executable, "-m", "codesign"]
    return [*base, "run", "--preset", "quick", "--out", str(folder), "--workers", str(workers),
            "--quiet"]  # fmt: skip


def cold_ab(base: Path, rounds: int, whole: bool, workers: int) -> None:
    """Alternating cold compiles (or, ``whole``, cold first quick runs) of ``base``'s engine
    and this checkout's."""
    this = Path(__file__).resolve().parents[1]
    times: dict[str, list[float]] = {"base": [], "this": []}
    for k in range(rounds):
        order = ("base", "this") if k % 2 == 0 else ("this", "base")
        for side in order:
            with tempfile.TemporaryDirectory() as cache:
                env = side_env(base if side == "base" else this, cache)
                command = quick_run(workers, Path(cache) / "quick") if whole else [
                    sys.executable, "-c", WARM_UP]  # fmt: skip
                times[side].append(timed(command, env))
            print(f"round {k + 1}: {side} {times[side][-1]:.0f} s", flush=True)
    b, t = statistics.median(times["base"]), statistics.median(times["this"])
    what = f"cold first run (codesign run --preset quick, {workers} workers)" if whole else (
        "cold compile")  # fmt: skip
    print(f"{what}: base {b:.0f} s, this {t:.0f} s (medians of {rounds}); base / this "
          f"{b / t:.2f}; measured {time.strftime('%Y-%m-%d')}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--kernels", type=int, default=12, help="kernels listed (largest first)")
    ap.add_argument("--base-tree", type=Path, help="another checkout: alternate cold compiles")
    ap.add_argument("--cold-rounds", type=int, default=2)
    ap.add_argument("--whole", action="store_true", help="A/B the whole cold first quick run")
    args = ap.parse_args()
    if args.base_tree:
        cold_ab(args.base_tree, args.cold_rounds, args.whole, args.workers)
        return
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold, kernels = per_kernel(env)
        cached = [timed([sys.executable, "-c", WARM_UP], env) for _ in range(args.rounds)]
    print(f"engine, cold compile (empty cache): {cold:.0f} s")
    total = sum(seconds for seconds, _ in kernels.values())
    engine_compiles = sum(count for name, (_, count) in kernels.items()
                          if name.startswith(("voxelsim.", "voxelgym.")))  # fmt: skip
    print(f"  {engine_compiles} compiles of the engine's own kernels (codesign.engine."
          f"COLD_KERNELS, the progress display's 'of about')")  # fmt: skip
    print(f"  where it goes ({len(kernels)} kernels, {total:.0f} s of compiling):")
    for name, (seconds, count) in sorted(kernels.items(), key=lambda kv: -kv[1][0])[
        : args.kernels
    ]:
        print(f"  {seconds:7.1f} s {100 * seconds / total:5.1f} %  x{count:<3d} {name}")
    print(f"engine, cached start: {statistics.median(cached):.1f} s (median of {args.rounds})")
    walls = []
    for _ in range(args.rounds):
        with tempfile.TemporaryDirectory() as tmp:
            walls.append(timed(quick_run(args.workers, Path(tmp) / "quick")))
    print(f"codesign run --preset quick, {args.workers} workers, cache warm: "
          f"{statistics.median(walls):.0f} s (median of {args.rounds}: "
          f"{', '.join(f'{w:.0f}' for w in walls)})")  # fmt: skip
    print(f"measured {time.strftime('%Y-%m-%d')}")


if __name__ == "__main__":
    main()
