"""This machine's training throughput per task, measured once and kept in the user's cache.

A study's estimate of core-hours needs the seconds one core spends on one PPO iteration of
one body and on one evaluation episode. Both are measured in a spawned single-threaded
process, on four random bodies trained by the workers' own segment code (which also compiles
the engine there once, so the study's workers start from numba's cache), and stored in
``$XDG_CACHE_HOME/codesign/throughput.json`` (default ``~/.cache``) with the date.
"""

from __future__ import annotations

import datetime as dt
import json
import multiprocessing as mp
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from codesign.workers import one_thread_environment

MEASURE_BODIES = 4
MEASURE_ITERATIONS = 3


def cache_path() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root) / "codesign" / "throughput.json"


@dataclass(frozen=True)
class Throughput:
    """Seconds on one core for one body: a PPO iteration, and an evaluation episode."""

    task: str
    iteration_seconds: float
    evaluation_seconds: float
    measured: str  # ISO date of the measurement

    def body_iteration_seconds(self, eval_interval: int, checkpoint_every: int) -> float:
        """One body-iteration of a run, evaluations included: a curve point every
        ``eval_interval`` iterations and an evaluation episode after every segment."""
        evals_per_iteration = 1.0 / eval_interval + 1.0 / checkpoint_every
        return self.iteration_seconds + self.evaluation_seconds * evals_per_iteration

    def core_seconds(self, cfg, body_iterations: float) -> float:
        """The one estimate of work's cost: core-seconds that ``body_iterations`` of a run
        with settings ``cfg`` (a RunConfig) take on this machine."""
        return body_iterations * self.body_iteration_seconds(
            cfg.eval_interval, cfg.checkpoint_every
        )


def _measure(task: str, task_module: str = "") -> dict:
    """In a worker process: one training segment of random bodies through
    :func:`~codesign.training.run_segment`, exactly as a worker trains them, timed from its
    progress reports (the first iteration, which compiles or loads the engine, is left out;
    the time after the last iteration is the evaluation episode)."""
    import numpy as np

    import morph_evolve as me
    from codesign.training import SegmentJob, member_seed, run_segment

    rng = np.random.default_rng(0)
    bodies = [me.sample_body((5, 5), rng) for _ in range(MEASURE_BODIES)]
    job = SegmentJob(
        task=task,
        ids=list(range(len(bodies))),
        bodies=bodies,
        seeds=[member_seed(0, "run", k) for k in range(len(bodies))],
        keys=[f"measure-{k}" for k in range(len(bodies))],
        states=[None] * len(bodies),
        start=-1,
        target=MEASURE_ITERATIONS,  # iterations 0..target: the first one warms up
        ppo={"eval_interval": 10**9},  # no curve point after the first iteration
        task_module=task_module,
    )
    done_at: dict[int, float] = {}
    run_segment(job, lambda done: done_at.__setitem__(done, time.perf_counter()))
    finished = time.perf_counter()
    last = job.iterations
    return {
        "iteration_seconds": (done_at[last] - done_at[1]) / ((last - 1) * len(bodies)),
        "evaluation_seconds": (finished - done_at[last]) / len(bodies),
    }


def measure(task: str, task_module: str = "") -> Throughput:
    """Measure ``task`` in a spawned single-threaded process (as a study's worker runs)."""
    ctx = mp.get_context("spawn")
    with one_thread_environment(), ctx.Pool(1) as pool:
        values = pool.apply(_measure, (task, task_module))
    return Throughput(task, measured=dt.date.today().isoformat(), **values)


def _load_cache() -> dict:
    try:
        return json.loads(cache_path().read_text())
    except (OSError, ValueError):
        return {}


def known(task: str) -> Throughput | None:
    """The stored measurement of ``task``, if any."""
    entry = _load_cache().get(task)
    try:
        return Throughput(**entry) if entry else None
    except TypeError:  # written by another version
        return None


def throughput(task: str, on_measure=None, task_module: str = "") -> Throughput:
    """The stored measurement of ``task``, or a new one (``on_measure(task)`` is called first,
    e.g. to say that the engine may compile)."""
    found = known(task)
    if found is not None:
        return found
    if on_measure is not None:
        on_measure(task)
    found = measure(task, task_module)
    data = _load_cache()
    data[task] = asdict(found)
    path = cache_path()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(data, indent=1, sort_keys=True))
        tmp.replace(path)
    except OSError:
        pass  # a read-only cache only costs a new measurement next time
    return found
