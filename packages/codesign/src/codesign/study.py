"""Studies: every cell of a plan as an ordinary run folder, all runs sharing one worker pool.

A study folder holds ``plan.toml`` (the plan it runs), ``study.json`` (format and version)
and ``runs/<name>/``, one run folder per cell. A study has no state of its own beyond its
run folders: which runs are finished, how far each got and whether it was re-evaluated is
read from their stores, so ``resume`` after a kill -9 of the study process is the ordinary
resume of every unfinished run. Runs execute in threads of the study process (each the only
writer of its SQLite store); their training shards go to one :class:`~codesign.pool.ShardPool`
whose workers take the earliest run's shards first. A run's results depend on its config
alone, never on the backend, the number of workers, the other runs or failures.
"""

from __future__ import annotations

import fnmatch
import json
import math
import os
import shutil
import sqlite3
import threading
import traceback
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from codesign import plan as plans
from codesign._version import __version__
from codesign.config import RunConfig
from codesign.errors import ConfigError, WorkerError
from codesign.segcache import CACHE_DIR, CachedExecutor, CacheStats, SegmentCache
from codesign.store import (
    DB_NAME,
    LOCK_NAME,
    RunStore,
    StoreError,
    best_evaluation,
    check_free,
    folder_lock,
)

FORMAT = "codesign-study/1"
PLAN_FILE = "plan.toml"
STUDY_FILE = "study.json"
RUNS = "runs"


# ---------------------------------------------------------------------------- work estimate
@dataclass(frozen=True)
class Work:
    """PPO body-iterations a run needs: ``low == high`` (exact) for fixed schedules."""

    low: int
    high: int
    reeval: int = 0  # of which the re-evaluation (exact)

    @property
    def exact(self) -> bool:
        return self.low == self.high


def reevaluated_bodies(cfg: RunConfig, reeval: plans.Reevaluation | None) -> int:
    """How many bodies a finished run re-evaluates (``choose_bodies``' rule)."""
    if reeval is None:
        return 0
    return cfg.budget if reeval.top is None else max(1, math.ceil(reeval.top * cfg.budget))


def run_work(cfg: RunConfig, reeval: plans.Reevaluation | None) -> Work:
    """Body-iterations of a run and its re-evaluation, counted as the store counts them
    (training to budget C runs updates 0..C, C + 1 iterations). Every distinct body trains
    once to its budget: exactly C for ``fixed:C``; between L and U for AdaControl, between
    fit_min and fit_max for FitControl (survivors train on only up to those bounds)."""
    low, high = cfg.training_range()
    extra = reevaluated_bodies(cfg, reeval) * ((reeval.iterations + 1) if reeval else 0)
    return Work(cfg.budget * (low + 1) + extra, cfg.budget * (high + 1) + extra, extra)


# ---------------------------------------------------------------------------- folder
def check_new(folder: str | Path) -> None:
    """Raise :class:`StoreError` unless ``folder`` is free for a new study (absent or empty)."""
    check_free(Path(folder), PLAN_FILE, "study", "codesign study resume")


def create(folder: str | Path, plan: plans.StudyPlan) -> Path:
    """A new study folder with its plan; refuses a folder that holds anything."""
    folder = Path(folder)
    check_new(folder)
    (folder / RUNS).mkdir(parents=True, exist_ok=True)
    (folder / PLAN_FILE).write_text(plans.to_toml(plan))
    (folder / STUDY_FILE).write_text(
        json.dumps({"format": FORMAT, "codesign_version": __version__}, indent=1) + "\n"
    )
    return folder


def check_writable(folder: str | Path) -> None:
    """Raise :class:`StoreError` unless the study folder and every run folder in it may be
    written (resuming a study writes them)."""
    folder = Path(folder)
    runs = sorted((folder / RUNS).iterdir()) if (folder / RUNS).is_dir() else []
    for where in [folder, folder / RUNS, *runs]:
        if where.exists() and not os.access(where, os.W_OK):
            raise StoreError(
                f"{where} is read-only; resuming the study writes to it (copy the study, or "
                "unpack its pack, somewhere you may write)"
            )
    for run in runs:
        RunStore.check_writable(run)


def load(folder: str | Path) -> plans.StudyPlan:
    """The plan of an existing study folder."""
    folder = Path(folder)
    if not (folder / PLAN_FILE).is_file() or not (folder / STUDY_FILE).is_file():
        raise StoreError(f"{folder} is not a study folder (no {PLAN_FILE} and {STUDY_FILE})")
    try:
        info = json.loads((folder / STUDY_FILE).read_text())
    except ValueError:
        raise StoreError(f"{folder / STUDY_FILE} is not readable JSON") from None
    if info.get("format") != FORMAT:
        raise StoreError(f"{folder} is not a codesign study (format {info.get('format')!r})")
    return plans.load(folder / PLAN_FILE)


def is_study(folder: str | Path) -> bool:
    return (Path(folder) / STUDY_FILE).is_file()


def run_folders(folder: str | Path) -> list[Path]:
    """The run folders of a study, in plan order (those that exist)."""
    folder = Path(folder)
    cells = load(folder).cells()
    return [folder / RUNS / c.name for c in cells if (folder / RUNS / c.name / DB_NAME).exists()]


def _has_committed_config(run: Path) -> bool:
    """Whether a run folder got as far as its first transaction (config in ``meta``)."""
    db = run / DB_NAME
    if not db.is_file():
        return False
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as conn:
            row = conn.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()
    except sqlite3.DatabaseError:
        return False
    return row is not None


def lock_held(folder: Path) -> bool:
    """Whether a process holds ``folder``'s lock (a run or study in flight), found without
    writing: a shared lock on the lock file, opened read-only, is refused while it is held."""
    try:
        import fcntl
    except ImportError:
        return False
    try:
        with open(folder / LOCK_NAME) as file:
            try:
                fcntl.flock(file, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except OSError:
                return True
            fcntl.flock(file, fcntl.LOCK_UN)
    except OSError:  # no lock file: nobody ever locked it
        return False
    return False


class _StudyLock:
    """One study process per folder (the OS drops the lock when the process dies)."""

    def __init__(self, folder: Path) -> None:
        try:
            self.file = folder_lock(folder)
        except OSError:
            raise StoreError(
                f"{folder} is in use by another codesign study process; wait for it or stop "
                "it first"
            ) from None

    def release(self) -> None:
        if self.file is not None:
            self.file.close()


# ---------------------------------------------------------------------------- status
@dataclass
class RunStatus:
    """One run of a study as its store says it stands."""

    name: str
    config: RunConfig
    work: Work
    state: str = "pending"  # pending | running | stopped | failed | trained | finished
    """``running``: a process holds the run's lock now; ``stopped``: unfinished and nobody
    works on it (killed, interrupted, or its study stopped); ``failed``: stopped with an
    ``errors.log`` (``failure`` is its last line)."""
    failure: str = ""
    generations: int = 0
    evaluations: int = 0
    cumulative_iterations: int = 0
    body_iterations: int = 0  # PPO body-iterations committed (run and re-evaluation)
    best_fitness: float = -math.inf
    reevaluated: int = 0
    reevaluations_needed: int = 0

    @property
    def finished(self) -> bool:
        return self.state == "finished"

    def expected(self) -> float:
        """Projected body-iterations of the whole run: exact for fixed schedules; for adaptive
        ones the upper bound until a generation is done, then the run's own mean so far."""
        if self.finished:
            return float(self.body_iterations)
        if self.work.exact or self.generations == 0:
            return float(self.work.high)
        projected = self.config.budget * self.cumulative_iterations / self.evaluations
        return min(float(self.work.high), max(projected + self.work.reeval, self.body_iterations))


def run_status(folder: Path, cell: plans.Cell, plan: plans.StudyPlan) -> RunStatus:
    """Read one run folder of a study (read only)."""
    status = RunStatus(
        cell.name,
        cell.config,
        run_work(cell.config, plan.reevaluate),
        reevaluations_needed=reevaluated_bodies(cell.config, plan.reevaluate),
    )
    run = folder / RUNS / cell.name
    if not _has_committed_config(run):
        return status
    with RunStore.open(run, readonly=True) as store:
        if store.config != cell.config:
            raise StoreError(
                f"{run} holds a run with other settings than the plan's cell {cell.name}"
            )
        gens = store.generations()
        status.generations = len(gens)
        if gens:
            last = gens[max(gens)]
            status.evaluations = last["evaluations"]
            status.cumulative_iterations = last["cumulative_iterations"]
        status.body_iterations = sum(
            level + 1
            for kind in ("run", "reeval")
            for level, _ in store.controllers(kind).values()
        )
        best = best_evaluation(store.evaluations())
        status.best_fitness = best["fitness"] if best else -math.inf
        status.reevaluated = len(store.reevaluations())
        trained = store.meta("finished") == "1"
    done_reeval = plan.reevaluate is None or status.reevaluated >= status.reevaluations_needed
    if trained:
        status.state = "finished" if done_reeval else "trained"
    elif lock_held(run):
        status.state = "running"
    elif (run / "errors.log").is_file():
        status.state = "failed"
        lines = (run / "errors.log").read_text(errors="replace").strip().splitlines()
        status.failure = next((ln for ln in lines if ln.strip()), "")
    else:
        status.state = "stopped"
    return status


def statuses(folder: str | Path) -> list[RunStatus]:
    folder = Path(folder)
    plan = load(folder)
    return [run_status(folder, cell, plan) for cell in plan.cells()]


# ---------------------------------------------------------------------------- execution
@dataclass
class StudySummary:
    folder: str
    runs: list[RunStatus]
    failures: dict[str, str]
    cache: CacheStats | None = None  # the segment cache's counters, over every session


def _run_cell(folder: Path, index: int, cell: plans.Cell, plan, pool, reporter, cache) -> None:
    """Bring one run (and its re-evaluation) to the end on the shared pool, through the
    study's segment cache if it has one."""
    from codesign import run as runner

    run = folder / RUNS / cell.name
    if run.exists() and not _has_committed_config(run):
        shutil.rmtree(run)  # created but killed before its first commit: nothing to keep
    client = pool.client(index)
    if cache is not None:
        client = CachedExecutor(client, cache)
    progress = reporter.for_run(cell.name, cell.config)
    if not run.exists():
        runner.start(run, cell.config, pool.workers, progress, pool=client)
    else:
        status = run_status(folder, cell, plan)
        if status.state in ("running", "stopped", "failed"):
            runner.resume(run, pool.workers, progress, pool=client)
    if plan.reevaluate is not None:
        status = run_status(folder, cell, plan)
        if status.state != "finished":
            reeval = plan.reevaluate
            runner.reevaluate(
                run,
                reeval.iterations,
                reeval.top,
                None,
                pool.workers,
                reporter.for_run(cell.name, cell.config, "reeval"),
                pool=client,
            )


def selected(plan: plans.StudyPlan, only: Sequence[str] = ()) -> list[bool]:
    """Per cell of ``plan``, whether a session with ``--only`` patterns (shell globs on run
    names; none: every run) works on it; a pattern that matches no run is refused."""
    names = [cell.name for cell in plan.cells()]
    for pattern in only:
        if not any(fnmatch.fnmatchcase(name, pattern) for name in names):
            raise ConfigError(f"--only {pattern!r} matches no run of this study "
                             f"(its runs: {', '.join(names)})")  # fmt: skip
    return [not only or any(fnmatch.fnmatchcase(n, p) for p in only) for n in names]


def execute(
    folder: str | Path,
    pool,
    reporter,
    in_flight: int | None = None,
    segment_cache: bool = True,
    only: Sequence[str] = (),
) -> StudySummary:
    """Run every unfinished run of a study folder to the end on ``pool``.

    At most ``in_flight`` runs are open at once (default: twice the pool's workers, at least
    two) so that memory stays bounded while the pool always finds work. A failing run is
    recorded (its traceback in its ``errors.log`` or the study's) and the others go on. With
    ``segment_cache`` a member-segment that another run already trained is read back from
    ``cache/`` (:mod:`codesign.segcache`): the same results, less training. With ``only``
    (run-name globs) the other runs are left as they are, for another session."""
    folder = Path(folder)
    plan = load(folder)
    check_writable(folder)
    lock = _StudyLock(folder)
    cache = SegmentCache(folder / CACHE_DIR) if segment_cache else None
    try:
        cells = plan.cells()
        chosen = selected(plan, only)
        before = [run_status(folder, cell, plan) for cell in cells]
        reporter.study_started(folder, before, pool)
        failures: dict[str, str] = {}
        guard = threading.Lock()

        def work(index: int, cell: plans.Cell) -> None:
            try:
                _run_cell(folder, index, cell, plan, pool, reporter, cache)
            except (StoreError, WorkerError, ValueError) as exc:
                with guard:
                    failures[cell.name] = str(exc)
                reporter.run_failed(cell.name, str(exc))
                return
            except BaseException as exc:  # unexpected: keep the traceback, go on with the rest
                with open(folder / "errors.log", "a") as log:
                    log.write(f"{cell.name}:\n{traceback.format_exc()}\n")
                with guard:
                    failures[cell.name] = f"{type(exc).__name__}: {exc} (see errors.log)"
                reporter.run_failed(cell.name, failures[cell.name])
                return
            reporter.run_finished(cell.name, run_status(folder, cell, plan))

        todo = [(i, c) for i, c in enumerate(cells) if chosen[i] and not before[i].finished]
        width = max(1, in_flight or max(2, 2 * pool.workers))
        with ThreadPoolExecutor(max_workers=width, thread_name_prefix="run") as threads:
            for future in [threads.submit(work, i, c) for i, c in todo]:
                future.result()
        after = [run_status(folder, cell, plan) for cell in cells]
        return StudySummary(str(folder), after, failures, None if cache is None else cache.stats)
    finally:
        reporter.close()
        lock.release()
