"""Progress of a study: the runs in flight, the workers' throughput and an ETA.

:class:`StudyTracker` keeps the numbers (shared by the displays, updated from the run threads
and the pool's dispatcher thread); :func:`study_reporter` returns the live ``rich`` display,
the ``plain`` log (one line per segment, generation and run, each naming its run) or silence.
Each run gets an adapter with the ordinary run-reporter interface of :mod:`codesign.progress`.
"""

from __future__ import annotations

import math
import sys
import threading
import time

from codesign.progress import PlainReporter, QuietReporter, _best, _budget_text


def count(number: int, noun: str) -> str:
    """``"1 worker"``, ``"2 workers"``."""
    return f"{number} {noun}{'' if number == 1 else 's'}"


def hours(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    seconds = max(0, int(seconds))
    h, rest = divmod(seconds, 3600)
    return f"{h}h{rest // 60:02d}m" if h else f"{rest // 60}m{rest % 60:02d}s"


class RunTracker(QuietReporter):
    """The run-reporter interface for one run of a study; feeds the study's tracker."""

    def __init__(self, study: StudyTracker, name: str, config, kind: str = "run") -> None:
        self.study, self.name, self.config, self.kind = study, name, config, kind
        self.generation = 0
        self.evaluations = 0
        self.segment = ""
        self.segment_size = 0
        self.segment_done_iterations = 0
        self.best = -math.inf

    def run_started(self, config, evaluations_done, resumed) -> None:
        self.evaluations = evaluations_done
        self.study.opened(self)

    def segment_started(self, kind, group, start, target) -> None:
        self.segment = f"{kind} {len(group)} bodies {_budget_text(start, target)}"
        self.segment_size = (target - start) * len(group)
        self.segment_done_iterations = 0
        self.study.opened(self)

    def segment_progress(self, member_iterations) -> None:
        self.segment_done_iterations = member_iterations

    def segment_done(self, kind, group, start, target) -> None:
        self.study.committed(self, (target - start) * len(group))
        self.segment_done_iterations = 0
        self.segment_size = 0

    def generation_done(self, generation, info) -> None:
        self.generation = generation + 1
        self.evaluations = info["evaluations"]
        self.best = info["best_fitness"]

    def message(self, text) -> None:
        self.study.say(f"{self.name}: {text}")

    def close(self) -> None:
        self.study.closed(self)


class StudyTracker:
    """Totals of a study: body-iterations done and expected, rate, ETA, runs in flight."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.t0 = time.perf_counter()
        self.statuses: dict = {}
        self.pool = None
        self.folder = None
        self.base = 0  # committed before this process started
        self.done_here = 0  # committed by this process
        self.open: dict[str, RunTracker] = {}
        self.trackers: dict[str, RunTracker] = {}  # one per run: its re-evaluation reuses it
        self.failed: dict[str, str] = {}

    # ------------------------------------------------------------------ events
    def study_started(self, folder, statuses, pool) -> None:
        self.folder, self.pool = folder, pool
        self.statuses = {s.name: s for s in statuses}
        self.base = sum(s.body_iterations for s in statuses)
        self.t0 = time.perf_counter()

    def for_run(self, name: str, config, kind: str = "run") -> RunTracker:
        return self._tracker(name, config, kind, RunTracker)

    def _tracker(self, name: str, config, kind: str, cls) -> RunTracker:
        """The run's tracker (its generation and bodies stay shown while it re-evaluates)."""
        with self.lock:
            tracker = self.trackers.get(name)
            if tracker is None:
                tracker = self.trackers[name] = cls(self, name, config, kind)
            tracker.kind = kind
            return tracker

    def opened(self, run: RunTracker) -> None:
        with self.lock:
            self.open[run.name] = run

    def closed(self, run: RunTracker) -> None:
        with self.lock:
            if self.open.get(run.name) is run:
                del self.open[run.name]

    def committed(self, run: RunTracker, body_iterations: int) -> None:
        with self.lock:
            self.done_here += body_iterations

    def run_finished(self, name: str, status) -> None:
        with self.lock:
            self.statuses[name] = status
            self.open.pop(name, None)

    def run_failed(self, name: str, message: str) -> None:
        with self.lock:
            self.failed[name] = message
            self.open.pop(name, None)

    def say(self, text: str) -> None: ...

    def close(self) -> None: ...

    # ------------------------------------------------------------------ numbers
    def in_segments(self) -> int:
        with self.lock:
            return sum(r.segment_done_iterations for r in self.open.values())

    def done(self) -> int:
        return self.base + self.done_here + self.in_segments()

    def expected(self) -> float:
        return sum(s.expected() for s in self.statuses.values())

    def rate(self) -> float:
        """Body-iterations per second since this process started."""
        return (self.done_here + self.in_segments()) / max(time.perf_counter() - self.t0, 1e-9)

    def eta(self) -> float:
        rate = self.rate()
        return (self.expected() - self.done()) / rate if rate > 0 else math.inf

    def finished_runs(self) -> int:
        return sum(s.finished for s in self.statuses.values())

    def headline(self) -> str:
        adaptive = any(not s.work.exact and not s.finished for s in self.statuses.values())
        pool = self.pool
        util = f", workers busy {pool.stats.utilisation(pool.workers):.0%}" if pool else ""
        return (
            f"{self.finished_runs()}/{len(self.statuses)} runs finished, "
            f"{len(self.open)} in flight, "
            f"{f'{len(self.failed)} failed, ' if self.failed else ''}"
            f"{self.done():,} of {'~' if adaptive else ''}{self.expected():,.0f} body-iterations, "
            f"{self.rate():.1f}/s{util}, eta {'<= ' if adaptive else ''}{hours(self.eta())}"
        )


class PlainStudyReporter(StudyTracker):
    """One line per segment, generation and finished run, each naming its run."""

    def __init__(self, stream=None) -> None:
        super().__init__()
        self.log = PlainReporter(stream)

    def study_started(self, folder, statuses, pool) -> None:
        super().study_started(folder, statuses, pool)
        self.say(
            f"study {folder}: {self.headline()} ({pool.backend}, {count(pool.workers, 'worker')})"
        )

    def for_run(self, name, config, kind="run") -> RunTracker:
        study = self

        class Logged(RunTracker):
            def run_started(self, config, evaluations_done, resumed) -> None:
                super().run_started(config, evaluations_done, resumed)
                verb = "resuming" if resumed else "starting"
                study.say(f"{name}: {verb} ({evaluations_done}/{config.budget} bodies done)")

            def segment_started(self, kind, group, start, target) -> None:
                super().segment_started(kind, group, start, target)
                self._t = time.perf_counter()

            def segment_done(self, kind, group, start, target) -> None:
                super().segment_done(kind, group, start, target)
                n = (target - start) * len(group)
                dt = max(time.perf_counter() - getattr(self, "_t", time.perf_counter()), 1e-9)
                study.say(
                    f"{name}: {kind} {len(group)} bodies {_budget_text(start, target)} "
                    f"({n} body-iterations, {n / dt:.1f}/s)"
                )

            def generation_done(self, generation, info) -> None:
                super().generation_done(generation, info)
                study.say(
                    f"{name}: generation {generation}: {info['evaluations']}/{info['budget']} "
                    f"bodies, budget {info['final_budget']}, best fitness {_best(info)}"
                )
                shares = study.pool.stats.time_text(study.pool.workers) if study.pool else ""
                if shares:
                    study.say(f"workers' time since this process's first shard: {shares}")

        return self._tracker(name, config, kind, Logged)

    def run_finished(self, name, status) -> None:
        super().run_finished(name, status)
        self.say(f"{name}: finished. study: {self.headline()}")

    def run_failed(self, name, message) -> None:
        super().run_failed(name, message)
        self.say(f"{name}: FAILED: {message}")

    def say(self, text: str) -> None:
        self.log.message(text)


class RichStudyReporter(StudyTracker):
    """A live table: the study's totals, then one row per run in flight."""

    def __init__(self) -> None:
        super().__init__()
        from rich.console import Console
        from rich.live import Live

        self.console = Console(stderr=True)
        self.live = Live(get_renderable=self._render, console=self.console, refresh_per_second=2)
        self.live.start()

    def _render(self):
        from rich.table import Table

        table = Table(title=f"study {self.folder or ''}", caption=self.headline(), expand=False)
        for col in ("run", "generation", "bodies", "training", "segment"):
            table.add_column(col)
        with self.lock:
            runs = list(self.open.values())
        for run in runs:
            seg = f"{run.segment_done_iterations}/{run.segment_size}" if run.segment_size else ""
            table.add_row(
                run.name,
                str(run.generation),
                f"{run.evaluations}/{run.config.budget}",
                run.segment,
                seg,
            )
        return table

    def run_finished(self, name, status) -> None:
        super().run_finished(name, status)
        best = f"{status.best_fitness:.3f}" if math.isfinite(status.best_fitness) else "n/a"
        self.say(f"[green]finished[/] {name}: best fitness {best}")

    def run_failed(self, name, message) -> None:
        super().run_failed(name, message)
        self.say(f"[red]failed[/] {name}: {message}")

    def say(self, text: str) -> None:
        self.console.print(text)

    def close(self) -> None:
        self.live.stop()


class QuietStudyReporter(StudyTracker):
    """Tracks, prints nothing."""


def study_reporter(mode: str) -> StudyTracker:
    if mode == "quiet":
        return QuietStudyReporter()
    if mode == "plain" or (mode == "auto" and not sys.stderr.isatty()):
        return PlainStudyReporter()
    return RichStudyReporter()
