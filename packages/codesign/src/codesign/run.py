"""Co-design runs: the GA outer loop, a schedule per generation, everything in the store.

A run is a pure function of its config: the GA (morph-evolve) is replayed from the seed,
every schedule decision is recomputed from the stored learning curves, and only training that
is not in the store yet is done. ``resume`` is therefore the same code path as ``run``: past
generations replay in seconds (and are checked against what was stored), then the run goes
on from its last committed training segment.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import learncurve as lc
from codesign import tasks
from codesign._version import __version__
from codesign.components import build_population, build_schedule, preflight
from codesign.config import ConfigError, RunConfig
from codesign.curvetrainer import StoredTrainer
from codesign.errors import StoreError, WorkerError
from codesign.pool import executor
from codesign.store import RunStore, best_body


@contextmanager
def _logged_errors(store: RunStore):
    """A failure inside training: its traceback goes to ``errors.log`` in the run folder and
    the error says where; everything committed stays, so the run can be resumed."""
    try:
        yield
    except WorkerError as exc:
        log = store.folder / "errors.log"
        with open(log, "a") as f:
            f.write(f"{exc}\n{exc.details}\n")
        raise WorkerError(f"{exc} (traceback in {log}; committed work is kept)") from None


@dataclass
class RunSummary:
    folder: str
    generations: int
    evaluations: int
    cumulative_iterations: int
    best_body: int | None
    best_fitness: float
    finished: bool


def start(folder, config: RunConfig, workers: int, reporter, pool=None) -> RunSummary:
    """Create a run folder and run it to the end (on ``pool``, a study's shared
    :class:`~codesign.pool.PoolClient`, if given; else on ``workers`` processes of its own)."""
    preflight(config.validate())  # e.g. an unreachable chat model: one line, nothing written
    store = RunStore.create(folder, config, __version__)
    store.lock()
    return _execute(store, workers, reporter, resumed=False, pool=pool)


def check_resumable(store: RunStore, controllers: bool = True) -> None:
    """A run goes on only with the task definition it started with (a task module's task)
    and, with ``controllers``, with every controller resuming reads; the store is closed
    when it cannot."""
    cfg = store.config
    try:
        if cfg.task_module:
            tasks.check_unchanged(store.meta("task_fingerprint"), cfg.task, cfg.task_module,
                                  store.folder)  # fmt: skip
        if controllers:
            store.check_controllers()
    except StoreError:
        store.close()
        raise


def resume(folder, workers: int, reporter, pool=None) -> RunSummary:
    """Continue a run folder (killed at any moment) with its stored config."""
    store = RunStore.open(folder)
    check_resumable(store)
    if store.meta("finished") != "1":
        try:
            preflight(store.config)
        except ConfigError:
            store.close()
            raise
    store.lock()
    store.remove_orphan_files()
    return _execute(store, workers, reporter, resumed=True, pool=pool)


@contextmanager
def _executor(pool, workers: int):
    """The study's pool client, or this run's own workers (closed on exit)."""
    if pool is not None:
        yield pool
    else:
        with executor(workers) as ex:
            yield ex


def _execute(store: RunStore, workers: int, reporter, resumed: bool, pool=None) -> RunSummary:
    cfg = store.config
    stored = store.generations()
    done_evals = max((g["evaluations"] for g in stored.values()), default=0)
    reporter.run_started(cfg, done_evals, resumed)
    pop = build_population(cfg, store)
    schedule = build_schedule(cfg)
    gen, cumulative = 0, 0
    best: tuple[float, int | None] = (-math.inf, None)
    try:
        # never more processes than bodies a segment can hold
        with _logged_errors(store), _executor(pool, min(workers, cfg.population)) as ex:
            trainer = StoredTrainer(store, "run", ex, reporter)
            while not pop.done:
                store.add_bodies(pop.members)
                trainer.bodies.update({m.id: m.body for m in pop.members})
                ids = [m.id for m in pop.members]
                evaluations = pop.evaluations
                record = schedule.run_generation(trainer, pop)
                cumulative += record.iterations_trained
                if gen in stored:
                    if tuple(stored[gen]["survivors"]) != tuple(record.survivors):
                        raise StoreError(
                            f"generation {gen} of {store.folder} replays with other survivors "
                            "than were stored: the folder was written by another version"
                        )
                else:
                    store.commit_generation(gen, record, ids, evaluations, cumulative)
                seen = {m: record.fitness[m] for m in ids}
                if best[1] is not None:
                    seen[best[1]] = max(best[0], seen.get(best[1], -math.inf))
                body, fitness = best_body(seen) or (None, -math.inf)
                best = (fitness, body)
                reporter.generation_done(
                    gen,
                    {
                        "evaluations": evaluations,
                        "budget": cfg.budget,
                        "final_budget": max(record.budgets.values()),
                        "best_fitness": best[0],
                        "best_body": best[1],
                        "cumulative_iterations": cumulative,
                    },
                )
                gen += 1
        store.set_meta("finished", "1")
        return RunSummary(
            str(store.folder), gen, pop.evaluations, cumulative, best[1], best[0], True
        )
    finally:
        reporter.close()
        store.close()


def final_fitness(store: RunStore) -> dict[int, float]:
    """Each body's fitness in the last generation it took part in."""
    out: dict[int, float] = {}
    for row in store.evaluations():
        out[row["body_id"]] = row["fitness"]
    return out


def choose_bodies(store: RunStore, top: float | None, ids: list[int] | None) -> list[int]:
    """Bodies to re-evaluate: explicit ids, or the top fraction by final fitness (>= 1)."""
    fitness = final_fitness(store)
    if ids:
        unknown = sorted(set(ids) - set(fitness))
        if unknown:
            raise StoreError(f"no evaluated body with id(s) {unknown} in {store.folder}")
        return sorted(set(ids))
    if not fitness:
        raise StoreError(f"{store.folder} has no evaluated bodies yet")
    order = sorted(fitness, key=lambda b: (-fitness[b], b))
    n = len(order) if top is None else max(1, math.ceil(top * len(order)))
    return sorted(order[:n])


def reevaluate(
    folder,
    iterations: int | None,
    top: float | None,
    ids: list[int] | None,
    workers,
    reporter,
    pool=None,
) -> list[dict]:
    """Retrain chosen bodies from scratch for ``iterations`` (strong control) and store their
    fitness, fitted true potential A and MI alpha; resumable like a run."""
    store = RunStore.open(folder)
    check_resumable(store, controllers=False)  # it trains fresh controllers
    store.lock()
    try:
        store.remove_orphan_files()
        cfg = store.config
        iterations = int(iterations or cfg.reevaluate_iterations)
        if iterations < 1:
            raise StoreError("--iterations must be >= 1")
        previous = store.meta("reevaluate_iterations")
        if previous is not None and int(previous) != iterations:
            raise StoreError(
                f"{store.folder} was re-evaluated with {previous} iterations; re-evaluations "
                "of one run folder share one budget (copy the folder to try another)"
            )
        store.set_meta("reevaluate_iterations", str(iterations))
        chosen = choose_bodies(store, top, ids)
        bodies = {b: store.bodies()[b]["grid"] for b in chosen}
        reporter.message(
            f"re-evaluating {len(chosen)} bodies for {iterations} iterations: {chosen}"
        )
        with _logged_errors(store), _executor(pool, min(workers, len(chosen))) as ex:
            trainer = StoredTrainer(store, "reeval", ex, reporter, bodies)
            trainer.train(chosen, iterations)
        its, rets = zip(*(trainer.curve(b) for b in chosen), strict=True)
        fits = lc.fit_curves(list(its), list(rets), c_star=cfg.c_star)
        rows = []
        for k, b in enumerate(chosen):
            it, ret = its[k], rets[k]
            rows.append(
                {
                    "body_id": b,
                    "iterations": iterations,
                    "fitness": float(ret[it <= iterations].max()) if len(ret) else math.nan,
                    "potential": float(fits.A[k]),
                    "alpha": float(fits.alpha[k]),
                    "status": getattr(fits.status[k], "value", str(fits.status[k])),
                }
            )
        store.commit_reevaluations(rows)
        return rows
    finally:
        reporter.close()
        store.close()


__all__ = ["RunSummary", "choose_bodies", "reevaluate", "resume", "start"]
