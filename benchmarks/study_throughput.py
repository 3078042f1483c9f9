"""A small study through the local and the Ray backend on this machine, alternating.

Prints, per backend and round: wall time (pool start excluded), PPO body-iterations per
second, and the share of the workers' time spent in training shards (busy / (wall x
workers)). The issue's goals: Ray within 10 % of local on one machine; workers busy >= 90 %
of the study's wall time while work remains. Every round is a fresh study folder with the
same plan, so every round computes the same results (checked: equal exports).

    python benchmarks/study_throughput.py [--rounds 2] [--workers 2] [--no-ray] [--budget 10]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

PLAN = """
[base]
preset = "quick"
budget = 10
population = 5

[[grid]]
schedule = ["fixed:20", "adacontrol"]
seed = [0, 1]

[reevaluate]
iterations = 30
top = 0.2
"""


def one_study(backend: str, workers: int, folder: Path, budget: int = 10) -> dict:
    from codesign import plan as plans
    from codesign import study
    from codesign.pool import make_pool
    from codesign.study_progress import QuietStudyReporter

    mapping = __import__("tomllib").loads(PLAN)
    mapping["base"]["budget"] = budget
    plan = plans.from_mapping(mapping)
    study.create(folder, plan)
    t_pool = time.perf_counter()
    with make_pool(backend, workers) as pool:
        started = time.perf_counter()
        pool.stats.started = started
        study.execute(folder, pool, QuietStudyReporter())
        wall = time.perf_counter() - started
        stats = pool.stats
        busy = stats.busy_seconds / (wall * pool.workers)
        n = pool.workers
    return {
        "pool_start": started - t_pool,
        "wall": wall,
        "body_iterations": stats.body_iterations,
        "rate": stats.body_iterations / wall,
        "busy": busy,
        "workers": n,
        "exports": _exports(folder),
    }


def _exports(folder: Path) -> dict:
    from codesign.inspect_run import export
    from codesign.store import RunStore

    out = {}
    for run in sorted((folder / "runs").iterdir()):
        with RunStore.open(run) as store:
            out[run.name] = {t: export(store, t) for t in ("bodies", "curves", "steps")}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--no-ray", action="store_true", help="local backend only")
    parser.add_argument("--budget", type=int, default=10, help="bodies per run of the plan")
    args = parser.parse_args()
    backends = ["local"] if args.no_ray else ["local", "ray"]
    if "ray" in backends:
        # A local Ray instance on loopback only (it would bind the machine's address).
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    results: dict[str, list[dict]] = {b: [] for b in backends}
    with tempfile.TemporaryDirectory() as tmp:
        # the numba cache and the throughput cache warmed first
        one_study("local", args.workers, Path(tmp) / "warm", args.budget)
        for r in range(args.rounds):
            for backend in backends if r % 2 == 0 else backends[::-1]:
                res = one_study(backend, args.workers, Path(tmp) / f"{backend}-{r}", args.budget)
                results[backend].append(res)
                print(
                    f"round {r} {backend:>5}: {res['wall']:6.1f} s wall (pool start "
                    f"{res['pool_start']:.1f} s not counted), {res['body_iterations']} "
                    f"body-iterations, {res['rate']:.2f}/s, workers busy {res['busy']:.0%}",
                    flush=True,
                )
    reference = results["local"][0]["exports"]
    same = all(res["exports"] == reference for runs in results.values() for res in runs)
    print(f"\n{args.workers} workers, {args.rounds} rounds; every study's exports equal: {same}")
    print("| backend | body-iterations/s (median) | workers busy (median) |")
    print("| --- | --- | --- |")
    for backend, runs in results.items():
        rate = statistics.median(r["rate"] for r in runs)
        busy = statistics.median(r["busy"] for r in runs)
        print(f"| {backend} | {rate:.2f} | {busy:.0%} |")
    if "ray" in results:
        ratio = statistics.median(r["rate"] for r in results["ray"]) / statistics.median(
            r["rate"] for r in results["local"]
        )
        print(f"\nray / local throughput: {ratio:.3f}")


if __name__ == "__main__":
    main()
