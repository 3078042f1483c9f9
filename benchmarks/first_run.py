"""What a newcomer waits for: compiling the engine from scratch, starting with the cache, and
the README's main command (`codesign run --preset quick`) with the cache warm.

Compile times are measured in fresh processes with an empty ``NUMBA_CACHE_DIR`` (the cold
start) and then with that cache filled (the cached start), each stepping every kernel once
(``codesign.engine.warm_up``). The quick preset runs ``--rounds`` times into temporary
folders with ``--workers`` workers; the median wall time is printed. Quote these figures with
the date and the machine; they move with the machine's load.

    python benchmarks/first_run.py [--rounds 3] [--workers 2]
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


def timed(cmd: list[str], env: dict | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, capture_output=True, text=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = timed([sys.executable, "-c", WARM_UP], env)
        cached = [timed([sys.executable, "-c", WARM_UP], env) for _ in range(args.rounds)]
    print(f"engine, cold compile (empty cache): {cold:.0f} s")
    print(f"engine, cached start: {statistics.median(cached):.1f} s (median of {args.rounds})")
    codesign = Path(sys.executable).parent / "codesign"
    base = [str(codesign)] if codesign.exists() else [sys.executable, "-m", "codesign"]
    walls = []
    for _ in range(args.rounds):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "quick"
            walls.append(timed([*base, "run", "--preset", "quick", "--out", str(out),
                                "--workers", str(args.workers), "--quiet"]))  # fmt: skip
    print(f"codesign run --preset quick, {args.workers} workers, cache warm: "
          f"{statistics.median(walls):.0f} s (median of {args.rounds}: "
          f"{', '.join(f'{w:.0f}' for w in walls)})")  # fmt: skip
    print(f"measured {time.strftime('%Y-%m-%d')}")


if __name__ == "__main__":
    main()
