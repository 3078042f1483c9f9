"""A study's cache of segment results: what two runs share is trained once.

A training segment is a pure function of its inputs (task, body, controller seed and key,
starting controller state, start and target budgets, PPO settings) and of the code, and a
member's result does not depend on its batch-mates (every batch is padded to the task's
largest body). So a member-segment whose inputs equal one already trained in the study, such
as generation 0 of every schedule with one seed and task, or AdaControl beside fixed:500 for
as long as AdaControl stays at L, is read back instead of trained. Entries are files named by
a SHA-256 of those inputs and a fingerprint of the code that trains (the installed
voxelsim, voxelgym and ppo-lite, codesign's training module, and numpy, torch and numba),
written atomically, so a kill at any moment leaves only whole entries. Results with and
without the cache are the same bytes; deleting ``cache/`` only costs time.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata as metadata
import json
import os
import pickle
import platform
import threading
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from codesign.training import SegmentJob

CACHE_DIR = "cache"
STATS_FILE = "stats.json"
TRAINING_PACKAGES = ("voxelsim", "voxelgym", "ppo_lite")
RUNTIME_DISTS = ("numpy", "torch", "numba", "llvmlite", "gymnasium")


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 of every file of the packages that step and train (sources and world files),
    codesign's training module, and the numeric libraries' versions."""
    import importlib

    digest = hashlib.sha256()
    roots = [Path(importlib.import_module(name).__file__).parent for name in TRAINING_PACKAGES]
    files = [p for root in roots for p in sorted(root.rglob("*"))
             if p.is_file() and "__pycache__" not in p.parts]  # fmt: skip
    files.append(Path(__file__).with_name("training.py"))
    for path in files:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    for name in RUNTIME_DISTS:
        digest.update(f"{name}={metadata.version(name)}".encode())
    digest.update(platform.python_version().encode())
    return digest.hexdigest()


@functools.cache
def _task_definition(task_id: str) -> str:
    """A task module's task as it is defined now (its code is not in the code fingerprint)."""
    from codesign.tasks import fingerprint_text

    return fingerprint_text(task_id)


def member_key(job: SegmentJob, k: int) -> str:
    """The cache key of member ``k`` of ``job``: every input its result depends on."""
    state = job.states[k]
    inputs = {
        "task": job.task,
        "body": np.asarray(job.bodies[k]).tolist(),
        "seed": int(job.seeds[k]),
        "key": job.keys[k],
        "state": None if state is None else hashlib.sha256(state).hexdigest(),
        "start": int(job.start),
        "target": int(job.target),
        "ppo": job.ppo,
        "code": code_fingerprint(),
        "task_definition": _task_definition(job.task) if job.task_module else None,
    }
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()


@dataclass
class CacheStats:
    """Member-segments served from the cache and trained, and their body-iterations."""

    hits: int = 0
    misses: int = 0
    iterations_served: int = 0
    iterations_trained: int = 0


class SegmentCache:
    """Content-addressed member-segment results under ``folder`` (shared by a study's runs,
    which run in threads of one process); counters kept in ``stats.json`` across resumes."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        self._training: dict[str, threading.Event] = {}  # keys a caller is training now
        self.stats = self._load_stats()

    def _load_stats(self) -> CacheStats:
        try:
            return CacheStats(**json.loads((self.folder / STATS_FILE).read_text()))
        except (OSError, ValueError, TypeError):
            return CacheStats()

    def _path(self, key: str) -> Path:
        return self.folder / key[:2] / f"{key}.pkl"

    def get(self, key: str) -> dict | None:
        try:
            data = self._path(key).read_bytes()
        except FileNotFoundError:
            return None
        try:
            return pickle.loads(data)
        except (pickle.UnpicklingError, EOFError, ValueError):
            return None  # a damaged entry is trained again (and rewritten)

    def put(self, key: str, result: dict) -> None:
        path = self._path(key)
        path.parent.mkdir(exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
        tmp.write_bytes(pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL))
        tmp.replace(path)

    def claim(self, keys: list[list[str]], found: list[list]) -> tuple[set, dict]:
        """For every member ``found`` lacks: read it if it was written since, wait for it
        if another caller is training it (its pair -> an Event set when that ends), or
        claim it for this caller, who must :meth:`release` it. Returns (claimed, awaited)."""
        claimed: set[tuple[int, int]] = set()
        awaited: dict[tuple[int, int], threading.Event] = {}
        with self._lock:
            for i, k in _missing(found):
                key = keys[i][k]
                if key in self._training:
                    awaited[(i, k)] = self._training[key]
                elif (entry := self.get(key)) is not None:
                    found[i][k] = entry
                else:
                    self._training[key] = threading.Event()
                    claimed.add((i, k))
        return claimed, awaited

    def release(self, keys: set[str]) -> None:
        """End this caller's claim on ``keys`` (their entries written, or training failed)."""
        with self._lock:
            for key in keys:
                self._training.pop(key).set()

    def count(self, hits: int, misses: int, iterations: int) -> None:
        with self._lock:
            s = self.stats
            s.hits, s.misses = s.hits + hits, s.misses + misses
            s.iterations_served += hits * iterations
            s.iterations_trained += misses * iterations
            tmp = self.folder / f".{STATS_FILE}.tmp"
            tmp.write_text(json.dumps(s.__dict__, indent=1) + "\n")
            tmp.replace(self.folder / STATS_FILE)


class CachedExecutor:
    """An :class:`~codesign.workers.Executor` that trains only the members the cache does
    not hold and returns every shard's results as the inner executor would. A member that
    another run of the study is training at this moment is waited for, not trained twice
    (the runs open at once reach the same segment together: AdaControl beside fixed:500)."""

    def __init__(self, inner, cache: SegmentCache) -> None:
        self.inner, self.cache = inner, cache
        self.workers = inner.workers

    def run(self, jobs: Sequence[SegmentJob], progress=None) -> list:
        keys = [[member_key(job, k) for k in range(len(job.ids))] for job in jobs]
        found = [[self.cache.get(key) for key in row] for row in keys]
        claimed, awaited = self.cache.claim(keys, found)
        try:
            trained = self._train(jobs, keys, found, claimed, progress)
        finally:
            self.cache.release({keys[i][k] for i, k in claimed})
        for (i, k), done in awaited.items():
            done.wait()
            found[i][k] = self.cache.get(keys[i][k])
        orphaned = _missing(found)  # their trainer failed: trained here after all
        trained |= self._train(jobs, keys, found, orphaned, progress)
        if progress is not None:
            for i, job in enumerate(jobs):
                if i not in trained:
                    progress(i, job.iterations)
        misses = len(claimed) + len(orphaned)
        members = sum(len(job.ids) for job in jobs)
        self.cache.count(members - misses, misses, jobs[0].iterations if jobs else 0)
        return [[{**r, "body_id": job.ids[k]} for k, r in enumerate(row)]
                for job, row in zip(jobs, found, strict=True)]  # fmt: skip

    def _train(self, jobs, keys, found, members: set[tuple[int, int]], progress) -> set[int]:
        """Train ``members`` ((job, member) pairs) through the inner executor, store their
        results, and return the jobs that had any."""
        todo = []  # (job index, its members to train, the reduced job)
        for i, job in enumerate(jobs):
            picked = [k for k in range(len(job.ids)) if (i, k) in members]
            if picked:
                todo.append((i, picked, _subset(job, picked)))
        if not todo:
            return set()

        def relay(j: int, n: int) -> None:
            progress(todo[j][0], n)

        reduced = [t[2] for t in todo]
        trained = self.inner.run(reduced, None if progress is None else relay)
        for (i, picked, _), results in zip(todo, trained, strict=True):
            for k, result in zip(picked, results, strict=True):
                self.cache.put(keys[i][k], result)
                found[i][k] = result
        return {t[0] for t in todo}


def _missing(found: list[list]) -> set[tuple[int, int]]:
    return {(i, k) for i, row in enumerate(found) for k, hit in enumerate(row) if hit is None}


def _subset(job: SegmentJob, members: list[int]) -> SegmentJob:
    pick = lambda values: [values[k] for k in members]  # noqa: E731
    return replace(job, ids=pick(job.ids), bodies=pick(job.bodies), seeds=pick(job.seeds),
                   keys=pick(job.keys), states=pick(job.states))  # fmt: skip


__all__ = ["CacheStats", "CachedExecutor", "SegmentCache", "code_fingerprint", "member_key"]
