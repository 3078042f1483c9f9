"""Progress reporting: a live rich display, a plain log for batch jobs, or silence."""

from __future__ import annotations

import math
import sys
import threading
import time

_WRITE_LOCK = threading.Lock()  # every plain reporter of the process: whole lines


class QuietReporter:
    """Reports nothing (``--quiet``)."""

    def run_started(self, config, evaluations_done: int, resumed: bool) -> None: ...

    def segment_started(self, kind: str, group, start: int, target: int) -> None: ...

    def segment_progress(self, member_iterations: int) -> None: ...

    def segment_done(self, kind: str, group, start: int, target: int) -> None: ...

    def generation_done(self, generation: int, info: dict) -> None: ...

    def message(self, text: str) -> None: ...

    def close(self) -> None: ...


def _best(info: dict) -> str:
    f = info["best_fitness"]
    return f"{f:.3f} (body {info['best_body']})" if math.isfinite(f) else "n/a (no evaluation yet)"


def _budget_text(start: int, target: int) -> str:
    return f"{max(start, 0)}->{target}" if start >= 0 else f"0->{target}"


class PlainReporter(QuietReporter):
    """One line per training segment and per generation, to stderr (``--log plain``)."""

    def __init__(self, stream=None) -> None:
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self._seg_t = self.t0

    def _say(self, text: str) -> None:
        """One line in one write: a study's runs report from threads of one process, and
        print's separate write of the newline let two runs' lines run together."""
        elapsed = time.perf_counter() - self.t0
        with _WRITE_LOCK:
            self.stream.write(f"[{elapsed:8.1f}s] {text}\n")
            self.stream.flush()

    def run_started(self, config, evaluations_done: int, resumed: bool) -> None:
        verb = "resuming" if resumed else "starting"
        self._say(
            f"{verb} {config.schedule} on {config.task}: {config.budget} bodies, population "
            f"{config.population}, seed {config.seed}"
            + (f" ({evaluations_done} bodies already evaluated)" if resumed else "")
        )

    def segment_started(self, kind, group, start, target) -> None:
        self._seg_t = time.perf_counter()

    def segment_done(self, kind, group, start, target) -> None:
        dt = time.perf_counter() - self._seg_t
        n = (target - start) * len(group)
        self._say(
            f"{kind}: trained {len(group)} bodies {_budget_text(start, target)} "
            f"({n} body-iterations, {n / max(dt, 1e-9):.1f}/s)"
        )

    def generation_done(self, generation, info) -> None:
        self._say(
            f"generation {generation}: {info['evaluations']}/{info['budget']} bodies, budget "
            f"{info['final_budget']}, best fitness {_best(info)}, "
            f"{info['cumulative_iterations']} PPO iterations"
        )

    def message(self, text: str) -> None:
        self._say(text)


class RichReporter(QuietReporter):
    """A live display: bodies evaluated against the budget, and the current training segment
    with body-iterations per second and an ETA."""

    def __init__(self) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TaskProgressColumn,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.console = Console(stderr=True)
        self.progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TaskProgressColumn(),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            console=self.console,
            transient=False,
        )
        self.progress.start()
        self.bodies = None
        self.segment = None
        self._seg_t = time.perf_counter()

    def run_started(self, config, evaluations_done, resumed) -> None:
        verb = "Resuming" if resumed else "Starting"
        self.console.print(
            f"{verb} [bold]{config.schedule}[/] on [bold]{config.task}[/]: {config.budget} "
            f"bodies, population {config.population}, seed {config.seed}"
        )
        self.bodies = self.progress.add_task(
            "bodies evaluated", total=config.budget, completed=evaluations_done, rate=""
        )

    def segment_started(self, kind, group, start, target) -> None:
        total = (target - start) * len(group)
        desc = f"{kind}: {len(group)} bodies {_budget_text(start, target)}"
        if self.segment is None:
            self.segment = self.progress.add_task(desc, total=total, rate="")
        else:
            self.progress.reset(self.segment, total=total, description=desc, rate="")
        self._seg_t = time.perf_counter()

    def segment_progress(self, member_iterations) -> None:
        dt = time.perf_counter() - self._seg_t
        rate = f"{member_iterations / max(dt, 1e-9):.1f} it/s"
        self.progress.update(self.segment, completed=member_iterations, rate=rate)

    def generation_done(self, generation, info) -> None:
        if self.bodies is not None:
            self.progress.update(self.bodies, completed=info["evaluations"])
        self.console.print(
            f"generation {generation}: budget {info['final_budget']}, best fitness "
            f"{_best(info)}, {info['cumulative_iterations']} PPO iterations"
        )

    def message(self, text: str) -> None:
        self.console.print(text)

    def close(self) -> None:
        self.progress.stop()


def reporter(mode: str):
    """``rich`` (default on a terminal), ``plain`` or ``quiet``."""
    if mode == "quiet":
        return QuietReporter()
    if mode == "plain" or (mode == "auto" and not sys.stderr.isatty()):
        return PlainReporter()
    return RichReporter()
