"""Where segments run: in this process (``workers=1``) or in N spawned worker processes.

A training segment of the population is split into one shard per worker (one batched
trainer each, padded to the task's largest body so that the split never changes a result).
Workers are single-threaded (torch and numba), report after every PPO iteration, and exit
when the parent goes away (even after SIGKILL: their pipe closes).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import traceback
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from multiprocessing.connection import Connection, wait

from codesign.training import SegmentJob, run_segment

Progress = Callable[[int, int], None]  # (job index, iterations done)


class WorkerError(RuntimeError):
    """A worker failed: the message is one line, ``details`` the worker's traceback."""

    def __init__(self, message: str, details: str = "") -> None:
        super().__init__(message)
        self.details = details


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


def _worker_main(conn: Connection) -> None:
    import numba
    import torch

    numba.set_num_threads(1)  # in case the environment did not reach numba's import
    torch.set_num_threads(1)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        if msg == "threads":  # diagnostics: the thread pools this worker runs
            conn.send(("threads", -1, _thread_counts()))
            continue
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
    """Runs segments one after another in this process, on one torch thread like a worker
    (so results never depend on the number of workers)."""

    workers = 1

    def run(self, jobs: Sequence[SegmentJob], progress: Progress | None = None) -> list:
        import torch

        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            return [
                run_segment(job, None if progress is None else lambda n, i=i: progress(i, n))
                for i, job in enumerate(jobs)
            ]
        except Exception as exc:  # same report as a worker process gives
            raise WorkerError(
                f"training failed: {type(exc).__name__}: {exc}", traceback.format_exc()
            ) from exc
        finally:
            torch.set_num_threads(threads)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class ProcessExecutor(LocalExecutor):
    """N spawned worker processes, each with its own pipe."""

    def __init__(self, workers: int) -> None:
        ctx = mp.get_context("spawn")
        self.workers = int(workers)
        self.conns: list[Connection] = []
        self.procs = []
        with one_thread_environment():
            for _ in range(self.workers):
                parent, child = ctx.Pipe()
                p = ctx.Process(target=_worker_main, args=(child,), daemon=True)
                p.start()
                child.close()
                self.conns.append(parent)
                self.procs.append(p)

    def run(self, jobs: Sequence[SegmentJob], progress: Progress | None = None) -> list:
        results: list = [None] * len(jobs)
        pending = list(range(len(jobs)))
        idle = list(self.conns)
        busy: dict[Connection, int] = {}
        while pending or busy:
            while pending and idle:
                conn = idle.pop(0)
                i = pending.pop(0)
                conn.send((i, jobs[i]))
                busy[conn] = i
            for conn in wait(list(busy)):
                try:
                    kind, i, payload = conn.recv()
                except EOFError:
                    raise WorkerError("a worker process died (killed or out of memory)") from None
                if kind == "progress":
                    if progress is not None:
                        progress(i, payload)
                elif kind == "done":
                    results[i] = payload
                    del busy[conn]
                    idle.append(conn)
                else:
                    raise WorkerError(f"a worker failed: {payload[0]}", payload[1])
        return results

    def thread_counts(self) -> list[dict[str, int]]:
        """numba and torch thread counts of each worker (all 1 by design)."""
        counts = []
        for conn in self.conns:
            conn.send("threads")
            counts.append(conn.recv()[2])
        return counts

    def close(self) -> None:
        stop_workers(self.conns, self.procs)


def executor(workers: int) -> LocalExecutor:
    """In-process for one worker, spawned processes otherwise."""
    return LocalExecutor() if workers <= 1 else ProcessExecutor(workers)
