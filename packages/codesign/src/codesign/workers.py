"""Where segments run: the :class:`Executor` interface, this process, and the worker process.

A training segment of the population is split into one shard per worker (one batched
trainer each, padded to the task's largest body so that the split never changes a result).
Shards run in this process (:class:`LocalExecutor`, ``workers=1``) or in spawned worker
processes, whose main loop is :func:`worker_main`; the one engine that spawns and drives
them is :class:`codesign.pool.LocalPool`, used by a run's own workers and by a study alike.
Workers are single-threaded (torch and numba), report after every PPO iteration, and exit
when the parent goes away (even after SIGKILL: their pipe closes).
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from multiprocessing.connection import Connection
from typing import Protocol

from codesign.errors import WorkerError
from codesign.training import SegmentJob, run_segment, split_timing

Progress = Callable[[int, int], None]  # (job index, iterations done)

__all__ = ["Executor", "LocalExecutor", "Progress", "WorkerError", "worker_main"]


class Executor(Protocol):
    """What a run's trainer needs: run shards (in any order, anywhere) and return their
    results in job order; ``workers`` is how many shards it runs at once."""

    workers: int

    def run(self, jobs: Sequence[SegmentJob], progress: Progress | None = None) -> list: ...


# Thread pools a worker must not start: numba, OpenMP (torch, libgomp) and BLAS each default to
# one thread per core, so N workers would run N x cores busy threads on N cores (two processes
# stepping 50 Carrier worlds each on this 2-core VM: 18 % less throughput with two numba threads
# per process than with one). Set in the environment, which the child has before any import.
ONE_THREAD = dict.fromkeys(
    ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"), "1"
)


@contextmanager
def one_thread_environment():
    """Processes spawned inside start with one-thread pools (the environment is restored)."""
    saved = {name: os.environ.get(name) for name in ONE_THREAD}
    os.environ.update(ONE_THREAD)  # a spawned child inherits the environment at start()
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _thread_counts() -> dict[str, int]:
    import numba
    import torch

    return {"numba": numba.get_num_threads(), "torch": torch.get_num_threads()}


def worker_main(conn: Connection) -> None:
    """A worker process: say its thread counts, then run ``(index, job)`` shards from the
    pipe, reporting progress, until it reads None or the parent is gone."""
    import numba
    import torch

    numba.set_num_threads(1)  # in case the environment did not reach numba's import
    torch.set_num_threads(1)
    try:
        conn.send(("threads", -1, _thread_counts()))
    except (BrokenPipeError, OSError):
        return
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        index, job = msg
        try:
            result = run_segment(job, lambda n, i=index: conn.send(("progress", i, n)))
            conn.send(("done", index, result))
        except (BrokenPipeError, EOFError, OSError):
            return
        except Exception as exc:  # reported to the parent, which raises WorkerError
            conn.send(("error", index, (f"{type(exc).__name__}: {exc}", traceback.format_exc())))


def stop_workers(conns: Sequence[Connection], procs: Sequence) -> None:
    """Ask worker processes to exit (None on their pipe), wait 5 s, then terminate them."""
    for conn in conns:
        try:
            conn.send(None)
            conn.close()
        except OSError:
            pass
    for p in procs:
        p.join(timeout=5)
        if p.is_alive():
            p.terminate()


class LocalExecutor:
    """Runs segments one after another in this process (each on one thread, as in a worker:
    see :func:`~codesign.training.run_segment`), so results never depend on the number of
    workers."""

    workers = 1

    def run(self, jobs: Sequence[SegmentJob], progress: Progress | None = None) -> list:
        try:
            return [
                split_timing(run_segment(
                    job, None if progress is None else lambda n, i=i: progress(i, n)))[0]
                for i, job in enumerate(jobs)
            ]  # fmt: skip
        except Exception as exc:  # same report as a worker process gives
            raise WorkerError(
                f"training failed: {type(exc).__name__}: {exc}", traceback.format_exc()
            ) from exc

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
