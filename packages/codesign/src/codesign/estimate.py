"""What a study plan costs: each run's PPO body-iterations (between its schedule's bounds)
and the core-hours they take at this machine's measured training speed (:mod:`throughput`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from codesign import throughput as tp
from codesign.plan import StudyPlan
from codesign.study import run_work


@dataclass(frozen=True)
class RunCost:
    """One run of a plan: its body-iterations (``low == high`` when they are known exactly)
    and the core-seconds of the most it can need."""

    name: str
    low: int
    high: int
    exact: bool
    core_seconds: float


@dataclass(frozen=True)
class PlanCost:
    """Every run's cost and the speeds they were priced at, per task."""

    plan_name: str
    runs: list[RunCost]
    speeds: dict[str, tp.Throughput]

    @property
    def low(self) -> int:
        return sum(r.low for r in self.runs)

    @property
    def high(self) -> int:
        return sum(r.high for r in self.runs)

    @property
    def core_seconds(self) -> float:
        return sum(r.core_seconds for r in self.runs)

    def speed_text(self) -> str:
        """Each task's measured speed, in one clause each."""
        return "; ".join(
            f"{task} {s.iteration_seconds:.3f} s per PPO iteration and "
            f"{s.evaluation_seconds:.3f} s per evaluation episode of one body on one core"
            f" (measured {s.measured})"
            for task, s in sorted(self.speeds.items())
        )


def plan_cost(plan: StudyPlan, on_measure: Callable[[str], None] | None = None) -> PlanCost:
    """Price every cell of ``plan``; ``on_measure(task)`` before a task's speed is measured
    (the first time on a machine)."""
    cells = plan.cells()
    modules = {c.config.task: c.config.task_module for c in cells}
    speeds = {task: tp.throughput(task, task_module=modules[task], on_measure=on_measure)
              for task in sorted(modules)}  # fmt: skip
    runs = []
    for cell in cells:
        work = run_work(cell.config, plan.reevaluate)
        cost = speeds[cell.config.task].core_seconds(cell.config, work.high)
        runs.append(RunCost(cell.name, work.low, work.high, work.exact, cost))
    return PlanCost(plan.name, runs, speeds)


__all__ = ["PlanCost", "RunCost", "plan_cost"]
