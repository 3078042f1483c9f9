"""Study plans: a base config, grids over any run setting, and a re-evaluation step.

A plan is read from TOML (``[base]``, one or more ``[[grid]]``, optional ``[reevaluate]``) or
taken from the built-in ``paper``, ``reduced`` and ``paper-scale`` plans. Its cells are ordinary
:class:`RunConfig` objects; a cell that two grids produce is one run. Each cell's folder name
says its settings: task, schedule, every other setting that differs from the base, seed.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from codesign.config import (
    ConfigError,
    RunConfig,
    normalise_task,
    preset,
    read_toml,
    setting_names,
)

PLAN_KEYS = ("base", "grid", "reevaluate", "study")
REEVALUATE_KEYS = ("iterations", "top", "all")
STUDY_KEYS = ("name",)


@dataclass(frozen=True)
class Reevaluation:
    """Strong-control re-evaluation of every run when it finishes."""

    iterations: int
    """Training budget of each re-evaluated body (the paper: 3000)."""
    top: float | None = 0.05
    """Fraction of bodies by final fitness; ``None`` re-evaluates every body."""


@dataclass(frozen=True)
class Cell:
    """One run of a study: its folder name under ``runs/`` and its config."""

    name: str
    config: RunConfig


@dataclass(frozen=True)
class StudyPlan:
    """A study: ``base`` settings, ``grids`` (each a product of lists), a re-evaluation."""

    base: dict[str, Any]
    grids: tuple[dict[str, tuple], ...]
    reevaluate: Reevaluation | None = None
    name: str = "study"
    notes: str = field(default="", compare=False)

    def base_config(self) -> RunConfig:
        values = dict(self.base)
        cfg = preset(str(values.pop("preset"))) if "preset" in values else RunConfig()
        if "task" in values:
            values["task"] = normalise_task(str(values["task"]))
        return RunConfig.from_mapping(values, cfg)

    def cells(self) -> list[Cell]:
        """Every distinct run, in plan order; configs validated; names unique."""
        base = self.base_config()
        seen: dict[str, Cell] = {}
        order: list[Cell] = []
        for index, grid in enumerate(self.grids, start=1):
            keys = list(grid)
            for combo in itertools.product(*(grid[k] for k in keys)):
                values = dict(zip(keys, combo, strict=True))
                if "task" in values:
                    values["task"] = normalise_task(str(values["task"]))
                try:
                    cfg = RunConfig.from_mapping(values, base).validate()
                except ConfigError as exc:
                    shown = ", ".join(f"{k}={v!r}" for k, v in values.items())
                    raise ConfigError(f"grid {index} cell ({shown}): {exc}") from None
                name = cell_name(cfg, base)
                if name in seen:
                    if seen[name].config != cfg:  # two configs, one name: never silently merge
                        raise ConfigError(f"two different runs would share the name {name!r}")
                    continue
                seen[name] = Cell(name, cfg)
                order.append(seen[name])
        return order


def _value_text(value: Any, name: str = "") -> str:
    if name == "task_module":  # a path or a dotted name: its last part
        return Path(str(value)).stem.rsplit(".", 1)[-1]
    if isinstance(value, float):
        return f"{value:g}" if float(f"{value:g}") == value else repr(value)
    return str(value).replace(":", "")


def cell_name(cfg: RunConfig, base: RunConfig) -> str:
    """``<task>-<schedule>[-<setting><value>...]-seed<seed>``: the run's settings that differ
    from the base config's (other than task, schedule, seed; a setting of a kind the base
    does not select is compared with what the base was given for it, or its default), in
    :func:`~codesign.config.setting_names` order."""
    reference = {**base.unselected, **base.settings()}
    own = cfg.settings()
    parts = [cfg.task, cfg.schedule.replace(":", "")]
    for name in setting_names():
        if name in ("task", "schedule", "seed") or name not in own:
            continue
        if own[name] != reference.get(name, cfg.default_of(name)):
            parts.append(f"{name}{_value_text(own[name], name)}")
    parts.append(f"seed{cfg.seed}")
    return "-".join(parts)


def _scalar(where: str, key: str, value: Any) -> Any:
    if isinstance(value, (list, dict)):
        raise ConfigError(f"{where}: {key} must be a single value, got {value!r}")
    return value


def from_mapping(
    data: dict[str, Any], source: str = "plan", folder: Path | None = None
) -> StudyPlan:
    """A plan from parsed TOML; every problem is one :class:`ConfigError` naming it.
    ``task_module`` paths are relative to ``folder`` (the plan file's) when it is given."""
    unknown = sorted(set(data) - set(PLAN_KEYS))
    if unknown:
        raise ConfigError(
            f"{source}: unknown section(s) {', '.join(unknown)}; a plan has "
            "[base], [[grid]], [reevaluate] and [study]"
        )
    base = data.get("base", {})
    if not isinstance(base, dict):
        raise ConfigError(f"{source}: [base] must be a table of settings")
    names = setting_names()
    for key in base:
        if key != "preset" and key not in names:
            raise ConfigError(f"{source}: [base] has unknown setting {key!r}")
        _scalar(f"{source} [base]", key, base[key])
    grids_in = data.get("grid")
    if not grids_in:
        raise ConfigError(f"{source}: no [[grid]]; a study needs at least one grid of runs")
    if isinstance(grids_in, dict):
        grids_in = [grids_in]
    grids = []
    for index, grid in enumerate(grids_in, start=1):
        if not isinstance(grid, dict) or not grid:
            raise ConfigError(f"{source}: grid {index} is empty; give at least one setting")
        out = {}
        for key, values in grid.items():
            if key not in names:
                raise ConfigError(
                    f"{source}: grid {index} varies {key!r}, which is not a run setting "
                    f"(settings: {', '.join(names)})"
                )
            values = values if isinstance(values, list) else [values]
            if not values:
                raise ConfigError(f"{source}: grid {index} has an empty list for {key!r}")
            out[key] = tuple(values)
        grids.append(out)
    reeval = None
    if "reevaluate" in data:
        table = data["reevaluate"]
        unknown = sorted(set(table) - set(REEVALUATE_KEYS))
        if unknown:
            raise ConfigError(
                f"{source}: [reevaluate] has unknown key(s) {', '.join(unknown)}; "
                "use iterations, top or all"
            )
        iterations = table.get("iterations")
        if not isinstance(iterations, int) or isinstance(iterations, bool) or iterations < 1:
            raise ConfigError(f"{source}: [reevaluate] iterations must be an integer >= 1")
        every = table.get("all", False)
        if "top" in table and every:
            raise ConfigError(f"{source}: [reevaluate] takes top or all = true, not both")
        top = table.get("top", Reevaluation.top)
        if not every and not (isinstance(top, (int, float)) and 0 < top <= 1):
            raise ConfigError(f"{source}: [reevaluate] top must be a fraction in (0, 1]")
        reeval = Reevaluation(iterations, None if every else float(top))
    study = data.get("study", {})
    unknown = sorted(set(study) - set(STUDY_KEYS))
    if unknown:
        raise ConfigError(f"{source}: [study] has unknown key(s) {', '.join(unknown)}")
    plan = StudyPlan(dict(base), tuple(grids), reeval, str(study.get("name", "study")))
    if folder is not None:
        plan = _resolve_task_modules(plan, folder)
    plan.cells()  # every cell must be a valid run before anything starts
    return plan


def load(path: str | Path) -> StudyPlan:
    """A plan from a TOML file."""
    return from_mapping(read_toml(path, "plan file"), str(path), Path(path).parent)


def _resolve_task_modules(plan: StudyPlan, folder: Path) -> StudyPlan:
    """A plan's ``task_module`` values as runs store them: paths relative to the plan's
    folder made absolute (:func:`codesign.tasks.resolve`)."""
    from codesign.tasks import resolve

    def fix(value):
        return resolve(str(value), folder) if value else value

    base = dict(plan.base)
    if "task_module" in base:
        base["task_module"] = fix(base["task_module"])
    grids = tuple({k: tuple(fix(v) for v in vs) if k == "task_module" else vs
                   for k, vs in grid.items()} for grid in plan.grids)  # fmt: skip
    return dataclasses.replace(plan, base=base, grids=grids)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"cannot write {value} to TOML")
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    text = str(value).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{text}"'


def to_toml(plan: StudyPlan) -> str:
    """The plan as TOML that :func:`load` reads back to an equal plan."""
    lines = []
    if plan.notes:
        lines += [f"# {line}".rstrip() for line in plan.notes.strip().splitlines()] + [""]
    lines += ["[study]", f"name = {_toml_value(plan.name)}", "", "[base]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in plan.base.items()]
    for grid in plan.grids:
        lines += ["", "[[grid]]"]
        lines += [f"{k} = {_toml_value(list(v))}" for k, v in grid.items()]
    if plan.reevaluate is not None:
        lines += ["", "[reevaluate]", f"iterations = {plan.reevaluate.iterations}"]
        if plan.reevaluate.top is None:
            lines.append("all = true")
        else:
            lines.append(f"top = {plan.reevaluate.top!r}")
    return "\n".join(lines) + "\n"


# The paper's grid, beyond the run defaults (which are the paper's: RunConfig): its tasks,
# fixed budgets, FitControl's delta, seeds, threshold sweep and strong-control re-evaluation.
PAPER_TASKS = ["Carrier-v0", "Pusher-v0", "BridgeWalker-v0"]
PAPER_FIXED_BUDGETS = (200, 500, 1000, 2000, 3000)
PAPER_FITCONTROL_DELTA = 0.1
PAPER_SEEDS = (0, 1, 2, 3, 4)
THRESHOLDS = [1.04, 1.07, 1.1, 1.13, 1.16, 1.2]
PAPER_REEVALUATION = Reevaluation(RunConfig.reevaluate_iterations, top=0.05)


def _paper() -> StudyPlan:
    schedules = [f"fixed:{c}" for c in PAPER_FIXED_BUDGETS]
    return StudyPlan(
        base={"preset": "paper"},
        grids=(
            {
                "task": tuple(PAPER_TASKS),
                "schedule": (*schedules, "adacontrol", f"fitcontrol:{PAPER_FITCONTROL_DELTA:g}"),
                "seed": PAPER_SEEDS,
            },
            {
                "task": tuple(PAPER_TASKS),
                "schedule": ("adacontrol",),
                "r_thr": tuple(THRESHOLDS),
                "seed": (0,),
            },
        ),
        reevaluate=PAPER_REEVALUATION,
        name="paper",
        notes="The paper's grid: 3 tasks x 7 schedules x 5 seeds, a threshold sweep of\n"
        "AdaControl (seed 0), every run re-evaluated with 3000 iterations (top 5 %).\n"
        "About 10^8 PPO body-iterations: see `codesign study --plan paper --dry-run`.",
    )


# The paper's budgets divided by 20: C* 3000 -> 150, L 500 -> 25, U 2000 -> 100, I 100 -> 5,
# fixed levels {200, 500, 1000, 2000, 3000} -> {10, 25, 50, 100, 150}, FitControl's
# increments 100 -> 5 between 25 and 100, re-evaluation 3000 -> 150 (= C*), a curve point
# every 5 iterations (the paper: 50, i.e. L / 10 -> L / 5). Every ratio the method looks at
# (C / C*, L / U, I / L, the weak levels against the strong one) is the paper's.
REDUCED_SCALE = 20


def _reduced() -> StudyPlan:
    scale, paper = REDUCED_SCALE, RunConfig()
    schedules = [f"fixed:{c // scale}" for c in PAPER_FIXED_BUDGETS]
    return StudyPlan(
        base={
            "task": "Walker-v0",
            "budget": 30,
            "population": 10,
            "L": paper.L // scale,
            "U": paper.U // scale,
            "I": paper.I // scale,
            "c_star": paper.c_star / scale,
            "fit_increment": paper.default_of("fit_increment") // scale,
            "fit_min": paper.default_of("fit_min") // scale,
            "fit_max": paper.default_of("fit_max") // scale,
            "eval_interval": 5,
            "checkpoint_every": 10,
            "reevaluate_iterations": paper.reevaluate_iterations // scale,
        },
        grids=(
            {"schedule": (*schedules, "adacontrol", "fitcontrol:0.05"), "seed": (0, 1, 2)},
            {"schedule": ("adacontrol",), "r_thr": tuple(THRESHOLDS), "seed": (0,)},
            {"schedule": ("adacontrol",), "mi_rule": ("robust",), "seed": (0, 1, 2)},
            {
                "schedule": ("adacontrol",),
                "mi_rule": ("robust",),
                "r_thr": tuple(THRESHOLDS),
                "seed": (0,),
            },
        ),
        reevaluate=Reevaluation(paper.reevaluate_iterations // scale, 0.25),
        name="reduced",
        notes="The paper's grid shape at 1/20 of its training budgets, on Walker-v0, sized\n"
        "to finish in about two hours on a 2-core machine: C* 150, L 25, U 100, I 5, fixed\n"
        "C in {10, 25, 50, 100, 150}, FitControl 25..100 by 5, re-evaluation with 150\n"
        "iterations (top 25 %). 30 bodies per run (population 10), seeds 0-2, and the\n"
        "threshold sweep on seed 0; AdaControl again with the robust MI rule (seeds 0-2 and\n"
        "the sweep). Walker-v0 because its learning curves rise within 150 iterations,\n"
        "where the paper's tasks barely start: the questions are about C / C*.",
    )


# AdaControl as the paper ran it (population 25, L 500, U 2000, I 100, r_thr 1.1, C* 3000, a
# curve point every 50) under both MI estimators, with fixed:500 (AdaControl's floor) beside
# it: 100 bodies per run, sized for a 2-core machine (about 2.5 core-hours a run when
# AdaControl stays at L), Carrier-v0 first.
PAPER_SCALE_BUDGET = 100


def _paper_scale() -> StudyPlan:
    grids: list[dict[str, tuple]] = []
    for task in PAPER_TASKS:
        grids.append({"task": (task,), "schedule": ("adacontrol", f"fixed:{RunConfig().L}"),
                      "seed": (0,)})  # fmt: skip
        grids.append({"task": (task,), "schedule": ("adacontrol",), "mi_fit": ("gd",),
                      "seed": (0,)})  # fmt: skip
    return StudyPlan(
        base={"preset": "paper", "budget": PAPER_SCALE_BUDGET},
        grids=tuple(grids),
        reevaluate=PAPER_REEVALUATION,
        name="paper-scale",
        notes="AdaControl at the paper's own scale: the paper preset (population 25, L 500,\n"
        "U 2000, I 100, r_thr 1.1, C* 3000, a curve point every 50) for 100 bodies per run\n"
        "(the GA's survival schedule runs 60 % -> 8 % over those 100), on Carrier-v0,\n"
        "Pusher-v0 and BridgeWalker-v0: AdaControl with the exact MI fit, fixed:500 beside\n"
        "it, and AdaControl with the paper's gradient-descent fit (mi_fit = gd); seed 0;\n"
        "the top 5 % re-evaluated with 3000 iterations.",
    )


BUILTIN = {"paper": _paper, "reduced": _reduced, "paper-scale": _paper_scale}


def builtin(name: str) -> StudyPlan:
    """A built-in plan: ``paper``, ``reduced`` or ``paper-scale``."""
    if name not in BUILTIN:
        raise ConfigError(f"unknown plan {name!r}; choose one of {', '.join(BUILTIN)}")
    plan = BUILTIN[name]()
    plan.cells()
    return plan
