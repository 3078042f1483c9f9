"""The worker engine: one pool of single-threaded training workers, for a study's runs or a
single run's own workers (:func:`executor`).

Runs hand their training shards to the pool with a priority (the run's place in the plan);
whenever a worker is free it takes the queued shard of lowest priority, so the earliest runs
finish first and later runs fill the cores the earlier ones leave idle (an AdaControl run
waits for its fits between pseudo steps). A shard is a pure function of its
:class:`~codesign.training.SegmentJob`, so a shard whose worker died is simply run again
and gives the same bytes. Two backends share this behaviour:

- :class:`LocalPool`: spawned worker processes on this machine (a killed worker is replaced
  and its shard retried, up to ``RETRIES`` times);
- :class:`RayPool`: every shard a Ray task with one CPU (Ray retries tasks whose worker died).
"""

from __future__ import annotations

import contextlib
import heapq
import itertools
import multiprocessing as mp
import os
import socket
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait

from codesign.errors import WorkerError
from codesign.training import SegmentJob, run_segment, split_timing
from codesign.workers import (
    ONE_THREAD,
    Executor,
    LocalExecutor,
    one_thread_environment,
    stop_workers,
    worker_main,
)

RETRIES = 3  # runs of a shard after the first whose worker died, before the run fails
ShardProgress = Callable[[int], None]  # iterations done of this shard


@dataclass(order=True)
class _Queued:
    priority: int
    order: int
    job: SegmentJob = field(compare=False)
    future: Future = field(compare=False)
    progress: ShardProgress | None = field(compare=False)
    tries: int = field(default=0, compare=False)


@dataclass
class PoolStats:
    """What the pool has done since it started (for the live display and the benchmark)."""

    started: float = field(default_factory=time.perf_counter)
    shards: int = 0
    body_iterations: int = 0
    busy_seconds: float = 0.0  # summed over workers: a shard's time on its worker
    retried: int = 0
    # the shards' own phases, summed over workers (training.py's per-member "seconds"):
    # rollout (env steps and the policy's sampling), update, evaluation episodes
    phase_seconds: dict[str, float] = field(default_factory=dict)
    # wall seconds with no shard queued or running, since the first shard: every worker idle
    # while the runs fit curves and decide (and store) between their shards
    idle_seconds: float = 0.0

    first_shard: float | None = None  # when the first shard was submitted

    def utilisation(self, workers: int) -> float:
        wall = time.perf_counter() - self.started
        return self.busy_seconds / max(wall * workers, 1e-9)

    def time_shares(self, workers: int) -> dict[str, float]:
        """Where the workers' time went since the first shard, as shares of workers x wall:
        the shards' rollouts, updates and evaluation episodes, the rest of their time (envs
        built, controllers loaded and saved, the engine's first compile), workers idle while
        others finished a step's last shards, and every worker idle while the runs fitted,
        decided and stored (no shard queued or running)."""
        if self.first_shard is None:
            return {}
        total = max((time.perf_counter() - self.first_shard) * workers, 1e-9)
        phases = {k: self.phase_seconds.get(k, 0.0) for k in ("rollout", "update", "evaluation")}
        shares = {k: v / total for k, v in phases.items()}
        shares["shard setup"] = max(self.busy_seconds - sum(phases.values()), 0.0) / total
        shares["all idle"] = min(self.idle_seconds * workers / total, 1.0)
        shares["partly idle"] = max(1.0 - sum(shares.values()), 0.0)
        return shares

    def time_text(self, workers: int) -> str:
        """:meth:`time_shares` in one line; empty until a shard has finished (a resumed study
        replays its stored generations first, and shares of no work say nothing)."""
        if self.shards == 0:
            return ""
        shares = self.time_shares(workers)
        return ", ".join(f"{name} {share:.0%}" for name, share in shares.items())


class ShardPool:
    """Common queue and bookkeeping; backends implement ``_dispatch`` (run in a thread)."""

    backend = "pool"
    workers = 1

    def __init__(self) -> None:
        self._queue: list[_Queued] = []
        self._order = itertools.count()
        self._cond = threading.Condition()
        self._closed = False
        self.stats = PoolStats()
        self._thread: threading.Thread | None = None
        self._open = 0  # shards submitted and not yet done
        self._idle_since: float | None = None
        self._open_lock = threading.Lock()

    def _start(self) -> None:
        self._thread = threading.Thread(target=self._guarded, name="shard-pool", daemon=True)
        self._thread.start()

    def _guarded(self) -> None:
        try:
            self._dispatch()
        except BaseException as exc:  # fail every waiting shard instead of hanging the study
            with self._cond:
                self._closed = True
                pending, self._queue = self._queue, []
            for item in pending:
                item.future.set_exception(WorkerError(f"the worker pool failed: {exc}"))
            self._fail_running(exc)

    def _fail_running(self, exc: BaseException) -> None: ...

    def submit(self, job: SegmentJob, priority: int, progress: ShardProgress | None = None):
        """Queue a shard; the future's result is :func:`run_segment`'s list of member dicts."""
        future: Future = Future()
        with self._cond:
            if self._closed:
                raise WorkerError("the worker pool is closed")
            item = _Queued(priority, next(self._order), job, future, progress)
            heapq.heappush(self._queue, item)
            self._opened()
            self._cond.notify_all()
        future.add_done_callback(self._closed_one)
        self._wake()
        return future

    def _opened(self) -> None:
        with self._open_lock:
            if self.stats.first_shard is None:
                self.stats.first_shard = time.perf_counter()
            if self._open == 0 and self._idle_since is not None:
                self.stats.idle_seconds += time.perf_counter() - self._idle_since
            self._open += 1

    def _closed_one(self, _future: Future) -> None:
        with self._open_lock:
            self._open -= 1
            if self._open == 0:
                self._idle_since = time.perf_counter()

    def _wake(self) -> None: ...

    def _take(self) -> _Queued | None:
        with self._cond:
            return heapq.heappop(self._queue) if self._queue else None

    def _requeue(self, item: _Queued) -> None:
        with self._cond:
            heapq.heappush(self._queue, item)

    def _finished(self, item: _Queued, result: list, seconds: float) -> None:
        self.stats.shards += 1
        self.stats.busy_seconds += seconds
        self.stats.body_iterations += item.job.iterations * len(item.job.ids)
        result, phases = split_timing(result)
        for phase, value in phases.items():
            self.stats.phase_seconds[phase] = self.stats.phase_seconds.get(phase, 0.0) + value
        item.future.set_result(result)

    def _retry_or_fail(self, item: _Queued, why: str) -> None:
        """A shard's worker died: run the shard again (it is pure) or give up on it."""
        item.tries += 1
        self.stats.retried += 1
        if item.tries > RETRIES:
            item.future.set_exception(WorkerError(f"{why}; the shard failed {item.tries} times"))
        else:
            self._requeue(item)

    def client(self, priority: int) -> PoolClient:
        """The executor a run's trainer uses: its shards queue with this priority."""
        return PoolClient(self, priority)

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._wake()
        if self._thread is not None:
            self._thread.join(timeout=30)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class PoolClient:
    """The :class:`~codesign.workers.Executor` a run's trainer uses, over a pool: its shards
    queue with the run's priority."""

    def __init__(self, pool: ShardPool, priority: int) -> None:
        self.pool, self.priority = pool, priority
        self.workers = pool.workers

    def run(self, jobs: Sequence[SegmentJob], progress=None) -> list:
        futures = [
            self.pool.submit(
                job, self.priority, None if progress is None else (lambda n, i=i: progress(i, n))
            )
            for i, job in enumerate(jobs)
        ]
        return [f.result() for f in futures]


class _Slot:
    """One worker process of a :class:`LocalPool` and the shard it runs."""

    def __init__(self, ctx) -> None:
        parent, child = ctx.Pipe()
        self.proc = ctx.Process(target=worker_main, args=(child,), daemon=True)
        self.proc.start()
        child.close()
        self.conn: Connection = parent
        self.item: _Queued | None = None
        self.since = 0.0
        self.threads: dict[str, int] | None = None  # the worker's first message says them


class LocalPool(ShardPool):
    """``workers`` spawned single-threaded processes on this machine."""

    backend = "local"

    def __init__(self, workers: int) -> None:
        super().__init__()
        self.workers = int(workers)
        self._ctx = mp.get_context("spawn")
        self._wake_r, self._wake_w = self._ctx.Pipe(duplex=False)
        with one_thread_environment():
            self._slots = [_Slot(self._ctx) for _ in range(self.workers)]
        self._start()

    def _wake(self) -> None:
        with contextlib.suppress(OSError):
            self._wake_w.send_bytes(b".")

    def worker_pids(self) -> list[int]:
        return [slot.proc.pid for slot in self._slots]

    def thread_counts(self, timeout: float = 300.0) -> list[dict[str, int]]:
        """numba and torch thread counts of each worker (all 1 by design), as each worker
        reported them when it started."""
        deadline = time.perf_counter() + timeout
        while any(slot.threads is None for slot in self._slots):
            if time.perf_counter() > deadline:
                raise WorkerError("the workers did not report their thread counts")
            time.sleep(0.05)
        return [dict(slot.threads) for slot in self._slots]

    def _replace(self, slot: _Slot) -> _Slot:
        with contextlib.suppress(OSError):
            slot.conn.close()
        slot.proc.join(timeout=1)
        with one_thread_environment():
            fresh = _Slot(self._ctx)
        self._slots[self._slots.index(slot)] = fresh
        return fresh

    def _fail_running(self, exc: BaseException) -> None:
        for slot in self._slots:
            if slot.item is not None:
                slot.item.future.set_exception(WorkerError(f"the worker pool failed: {exc}"))
                slot.item = None

    def _dispatch(self) -> None:
        while True:
            with self._cond:
                closed = self._closed
            if closed:
                break
            for slot in self._slots:
                if slot.item is None:
                    item = self._take()
                    if item is None:
                        break
                    slot.item, slot.since = item, time.perf_counter()
                    try:
                        slot.conn.send((0, item.job))
                    except OSError:
                        self._lost(slot)
            busy = {  # a worker that has not said its thread counts yet is listened to too
                slot.conn: slot
                for slot in self._slots
                if slot.item is not None or slot.threads is None
            }
            for conn in wait([self._wake_r, *busy], timeout=1.0):
                if conn is self._wake_r:
                    while self._wake_r.poll():
                        self._wake_r.recv_bytes()
                    continue
                slot = busy[conn]
                try:
                    kind, _, payload = conn.recv()
                except (EOFError, OSError):
                    self._lost(slot)
                    continue
                if kind == "threads":
                    slot.threads = payload
                elif kind == "progress":
                    if slot.item.progress is not None:
                        slot.item.progress(payload)
                elif kind == "done":
                    item, slot.item = slot.item, None
                    self._finished(item, payload, time.perf_counter() - slot.since)
                else:
                    item, slot.item = slot.item, None
                    error = WorkerError(f"a worker failed: {payload[0]}", payload[1])
                    item.future.set_exception(error)
        stop_workers([slot.conn for slot in self._slots], [slot.proc for slot in self._slots])

    def _lost(self, slot: _Slot) -> None:
        item, slot.item = slot.item, None
        code = slot.proc.exitcode
        self._replace(slot)
        if item is not None:
            self._retry_or_fail(
                item, f"a worker process died (exit code {code}: killed or out of memory)"
            )


def _ray_shard(job: SegmentJob):
    """A shard as a Ray task: the member results and the seconds the worker spent."""
    t0 = time.perf_counter()
    return run_segment(job), time.perf_counter() - t0


def _check_address(address: str) -> None:
    """Fail fast with one line when a ``host:port`` cluster address does not answer."""
    if address in ("auto", "local") or address.startswith("ray://"):
        target = address[len("ray://") :] if address.startswith("ray://") else None
    else:
        target = address
    if not target:
        return
    host, _, port = target.rpartition(":")
    if not host or not port.isdigit():
        raise WorkerError(f"--address {address!r}: expected HOST:PORT of a Ray head node")
    try:
        socket.create_connection((host, int(port)), timeout=5).close()
    except OSError as exc:
        raise WorkerError(
            f"no Ray cluster answers at {address} ({exc.strerror or exc}); start one with "
            "`ray start --head` or check the address"
        ) from None


def ray_module():
    """``ray``, or one line saying how to install it."""
    try:
        import ray
    except ImportError:
        raise WorkerError(
            'the ray backend needs Ray: pip install "codesign[ray]" (or pip install ray)'
        ) from None
    return ray


class RayPool(ShardPool):
    """Shards as Ray tasks of one CPU each, at most one per CPU of the cluster in flight.

    Without ``address`` a local Ray instance is started (``num_cpus=workers`` when given);
    with one, the study connects to that cluster (whose nodes must have codesign installed).
    Worker processes run numba and torch on one thread (the job's environment says so)."""

    backend = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        super().__init__()
        ray = ray_module()
        self._ray = ray
        self._owns = False
        env = {"env_vars": dict(ONE_THREAD)}
        if not ray.is_initialized():
            if address:
                _check_address(address)
            try:
                ray.init(
                    address=address,
                    num_cpus=None if address else workers,
                    runtime_env=env,
                    include_dashboard=False,
                    log_to_driver=False,
                    configure_logging=False,
                )
            except (ConnectionError, RuntimeError, ValueError) as exc:
                text = str(exc).strip()
                first = text.splitlines()[0] if text else type(exc).__name__
                raise WorkerError(f"could not start or reach Ray: {first}") from None
            self._owns = True
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.workers = max(1, min(cpus, int(workers)) if workers and address else cpus)
        self._remote = ray.remote(num_cpus=1, max_retries=RETRIES, retry_exceptions=False)(
            _ray_shard
        ).options(runtime_env=env)
        self._running: dict = {}
        self._start()

    def _wake(self) -> None:
        with self._cond:
            self._cond.notify_all()

    def _fail_running(self, exc: BaseException) -> None:
        for item in self._running.values():
            item.future.set_exception(WorkerError(f"the worker pool failed: {exc}"))
        self._running.clear()

    def _dispatch(self) -> None:
        ray = self._ray
        while True:
            with self._cond:
                while not self._closed and not self._queue and not self._running:
                    self._cond.wait()
                if self._closed:
                    break
            while len(self._running) < self.workers:
                item = self._take()
                if item is None:
                    break
                self._running[self._remote.remote(item.job)] = item
            if not self._running:
                continue
            ready, _ = ray.wait(list(self._running), num_returns=1, timeout=0.5)
            for ref in ready:
                item = self._running.pop(ref)
                try:
                    result, seconds = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:
                    cause = exc.cause if exc.cause is not None else exc
                    message = f"a Ray worker failed: {type(cause).__name__}: {cause}"
                    item.future.set_exception(WorkerError(message, str(exc)))
                    continue
                except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError) as exc:
                    self._retry_or_fail(item, f"a Ray worker died ({type(exc).__name__})")
                    continue
                if item.progress is not None:
                    item.progress(item.job.iterations)
                self._finished(item, result, seconds)
        for ref in list(self._running):
            ray.cancel(ref, force=True)
        if self._owns:
            ray.shutdown()


class RunPool(PoolClient):
    """A single run's own worker processes: a :class:`LocalPool` for this run alone, so that
    a run replaces a dead worker and retries its shard exactly as a study does."""

    def __init__(self, workers: int) -> None:
        super().__init__(LocalPool(workers), priority=0)

    def thread_counts(self) -> list[dict[str, int]]:
        return self.pool.thread_counts()

    def close(self) -> None:
        self.pool.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def executor(workers: int) -> Executor:
    """Where a run's shards go: this process for one worker, its own pool otherwise."""
    return LocalExecutor() if workers <= 1 else RunPool(workers)


def make_pool(backend: str, workers: int | None, address: str | None = None) -> ShardPool:
    """The pool a study runs on: ``local`` (default) or ``ray``."""
    if backend == "local":
        if address:
            raise WorkerError("--address is for --backend ray")
        return LocalPool(workers or os.cpu_count() or 1)
    if backend == "ray":
        return RayPool(workers, address)
    raise WorkerError(f"unknown backend {backend!r}; use local or ray")
