"""Schedule kinds: one entry per control-learning schedule, and the only place that knows them.

A schedule is written ``<kind>`` or ``<kind>:<value>`` (``adacontrol``, ``fixed:500``,
``fitcontrol:0.1``). Its :class:`ScheduleKind` entry parses the value, builds the
:mod:`adacontrol` schedule, states the least and most iterations it trains a body to (the
work a run costs), names its own run settings (the CLI options and validation come from
them) and its label in reports. Adding a schedule is one :func:`register_schedule` call.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from codesign.errors import ConfigError

# A run's settings (a codesign.config.RunConfig): typed loosely here because config reads
# this table, not the other way round.
Settings = Any


@dataclass(frozen=True)
class Setting:
    """A run setting that belongs to one schedule or search, and its CLI option."""

    field: str
    """Its name: the field of the kind's settings dataclass, the TOML key and the plan key."""
    flag: str
    """The option of ``codesign run`` (``--L``)."""
    help: str
    choices: tuple[str, ...] = ()
    """The values it may take, when they are a fixed list."""


def setting(default: Any, flag: str, help: str, choices: tuple[str, ...] = ()) -> Any:
    """A field of a kind's settings dataclass: its default, its CLI option, its help."""
    return field(default=default, metadata={"flag": flag, "help": help, "choices": choices})


def settings_of(settings_type: type) -> tuple[Setting, ...]:
    """The :class:`Setting` of every field of a kind's settings dataclass."""
    return tuple(Setting(f.name, f.metadata["flag"], f.metadata["help"],
                         f.metadata.get("choices", ()))
                 for f in dataclasses.fields(settings_type))  # fmt: skip


@dataclass(frozen=True)
class NoSettings:
    """The settings of a kind that has none of its own."""


@dataclass(frozen=True)
class AdaControlSettings:
    """AdaControl's own settings; the defaults are the paper's."""

    L: int = setting(500, "--L", "AdaControl: lower training budget (iterations) of every "
                     "generation.")  # fmt: skip
    U: int = setting(2000, "--U", "AdaControl: upper training budget.")
    I: int = setting(100, "--I", "AdaControl: iterations added per pseudo step.")  # noqa: E741
    r_thr: float = setting(1.1, "--r-thr", "AdaControl: keep training while the survivors' "
                           "mean MI over the population's exceeds this.")  # fmt: skip


@dataclass(frozen=True)
class FitControlSettings:
    """FitControl's own settings (Le Goff et al. 2024, at the paper's budgets)."""

    fit_increment: int = setting(100, "--fit-increment", "FitControl: iterations per "
                                 "increment.")  # fmt: skip
    fit_min: int = setting(500, "--fit-min", "FitControl: budget every body trains to first.")
    fit_max: int = setting(2000, "--fit-max", "FitControl: largest budget.")


@dataclass(frozen=True)
class ScheduleKind:
    """One kind of schedule: how it is written, built, bounded and labelled."""

    name: str
    """The word before the colon (``fixed``)."""
    syntax: str
    """How a user writes it (``fixed:<C>``), shown in help and errors."""
    summary: str
    parse: Callable[[str, str], float | None]
    """``(schedule text, argument after the colon) -> value``; ConfigError when bad."""
    build: Callable[[Settings, float | None, dict], Any]
    """``(run settings, value, common keyword arguments) -> adacontrol schedule``."""
    training_range: Callable[[Settings, float | None], tuple[int, int]]
    """The least and most iterations a body is trained to (the work estimate's bounds)."""
    settings_type: type = NoSettings
    """Its own settings: a frozen dataclass of :func:`setting` fields (defaults, options)."""
    qualifiers: Callable[[Settings], list[str]] = field(default=lambda cfg: [])
    """Words added to the schedule in report labels when its settings are not the defaults
    (``adacontrol mi=robust r_thr=1.04``); the estimator's ``fit=gd`` is added for all."""
    renames: Mapping[str, str] = field(default_factory=dict)
    """adacontrol's parameter names -> the run settings they come from (for error lines)."""

    @property
    def settings(self) -> tuple[Setting, ...]:
        return settings_of(self.settings_type)

    @property
    def setting_fields(self) -> tuple[str, ...]:
        return tuple(s.field for s in self.settings)


@dataclass(frozen=True)
class ScheduleSpec:
    """A parsed schedule string: its kind's entry and the value after the colon."""

    kind: str
    value: float | None = None

    @property
    def entry(self) -> ScheduleKind:
        return SCHEDULES[self.kind]


SCHEDULES: dict[str, ScheduleKind] = {}


def register_schedule(kind: ScheduleKind) -> ScheduleKind:
    """Add (or replace) a schedule kind; the CLI, validation, studies and reports see it."""
    if not kind.name.isidentifier():
        raise ValueError(f"schedule kind {kind.name!r} must be a plain word")
    SCHEDULES[kind.name] = kind
    return kind


def syntaxes() -> str:
    """``adacontrol, fixed:<C> or fitcontrol:<delta>``: every registered way to write one."""
    forms = [kind.syntax for kind in SCHEDULES.values()]
    return forms[0] if len(forms) == 1 else f"{', '.join(forms[:-1])} or {forms[-1]}"


MAX_BUDGET = 10**9  # iterations: far beyond any study, and within SQLite's integers


def parse_schedule(text: str) -> ScheduleSpec:
    """The one parser of the schedule string: its kind and value, or a ConfigError naming
    what is wrong."""
    name, colon, argument = text.partition(":")
    if name not in SCHEDULES:
        raise ConfigError(f"unknown schedule {text!r}; use {syntaxes()}")
    if colon and not argument:
        raise ConfigError(f"schedule {text!r} ends with ':'; write {SCHEDULES[name].syntax}")
    if not argument.isascii():
        raise ConfigError(f"schedule {text!r}: write its number in ASCII digits")
    return ScheduleSpec(name, SCHEDULES[name].parse(text, argument))


def canonical_schedule(text: str) -> str:
    """The one way a schedule is stored and named: ``fixed:020`` is ``fixed:20``,
    ``fitcontrol:.1`` and ``fitcontrol:1e-1`` are ``fitcontrol:0.1``."""
    spec = parse_schedule(text)
    if spec.value is None:
        return spec.kind
    return f"{spec.kind}:{spec.value!r}"  # repr: the shortest text of that int or float


def _default(cfg: Settings, name: str) -> Any:
    return cfg.default_of(name)


def common_arguments(cfg: Settings) -> dict:
    """What every adacontrol schedule takes: survivor rule, C*, MI rule and estimator."""
    return {
        "survivor_rule": cfg.survivor_rule,
        "c_star": cfg.c_star,
        "mi_rule": cfg.mi_rule,
        "mi_fit": cfg.mi_estimator(),
    }


# adacontrol's and learncurve's parameter names -> the run settings (common to all kinds)
COMMON_RENAMES = {
    "steps": "mi_gd_steps",
    "learning_rate": "mi_gd_learning_rate",
    "init_scale": "mi_gd_init_scale",
}


def training_range(cfg: Settings) -> tuple[int, int]:
    """The least and most iterations the run's schedule trains a body to."""
    spec = parse_schedule(cfg.schedule)
    return spec.entry.training_range(cfg, spec.value)


def label(cfg: Settings) -> str:
    """The schedule as reports name it: its string, then the words that set it apart."""
    entry = parse_schedule(cfg.schedule).entry
    words = entry.qualifiers(cfg)
    if cfg.mi_fit != _default(cfg, "mi_fit"):
        words.append(f"fit={cfg.mi_fit}")
    return " ".join([cfg.schedule, *words])


# ---------------------------------------------------------------------------- built-in kinds
def _no_argument(text: str, argument: str) -> None:
    if argument:
        raise ConfigError("schedule 'adacontrol' takes no argument (use --L/--U/...)")


def _budget_argument(text: str, argument: str) -> int:
    if not argument.isdigit() or not 1 <= int(argument) <= MAX_BUDGET:
        raise ConfigError(f"schedule {text!r}: use fixed:<C> with C >= 1 (at most {MAX_BUDGET:,})")
    return int(argument)


def _delta_argument(text: str, argument: str) -> float:
    try:
        delta = float(argument)
    except ValueError:
        raise ConfigError(f"schedule {text!r}: use fitcontrol:<delta> with delta >= 0") from None
    if not 0 <= delta < float("inf"):
        raise ConfigError(f"schedule {text!r}: delta must be >= 0 (and a finite number)")
    return delta


def _adacontrol(cfg: Settings, value: None, common: dict):
    import adacontrol as ac

    return ac.AdaControl(L=cfg.L, U=cfg.U, I=cfg.I, r_thr=cfg.r_thr, **common)


def _adacontrol_words(cfg: Settings) -> list[str]:
    words = []
    if cfg.mi_rule != _default(cfg, "mi_rule"):
        words.append(f"mi={cfg.mi_rule}")
    if cfg.r_thr != _default(cfg, "r_thr"):
        words.append(f"r_thr={cfg.r_thr:g}")
    return words


def _fixed(cfg: Settings, value: float, common: dict):
    import adacontrol as ac

    return ac.FixedSchedule(int(value), **common)


def _fitcontrol(cfg: Settings, value: float, common: dict):
    import adacontrol as ac

    return ac.FitControl(
        value,
        increment=cfg.fit_increment,
        min_budget=cfg.fit_min,
        max_budget=cfg.fit_max,
        **common,
    )


register_schedule(
    ScheduleKind(
        name="adacontrol",
        syntax="adacontrol",
        summary="the paper's method: train to L, then by I while the survivors' MI ratio "
        "exceeds r_thr, up to U",
        parse=_no_argument,
        build=_adacontrol,
        training_range=lambda cfg, value: (cfg.L, cfg.U),
        settings_type=AdaControlSettings,
        qualifiers=_adacontrol_words,
    )
)
register_schedule(
    ScheduleKind(
        name="fixed",
        syntax="fixed:<C>",
        summary="every body trains C iterations",
        parse=_budget_argument,
        build=_fixed,
        training_range=lambda cfg, value: (int(value), int(value)),
    )
)
register_schedule(
    ScheduleKind(
        name="fitcontrol",
        syntax="fitcontrol:<delta>",
        summary="each body trains by fit_increment while its fitness still rises by more "
        "than delta (Le Goff et al. 2024)",
        parse=_delta_argument,
        build=_fitcontrol,
        training_range=lambda cfg, value: (cfg.fit_min, cfg.fit_max),
        settings_type=FitControlSettings,
        renames={
            "increment": "fit_increment",
            "min_budget": "fit_min",
            "max_budget": "fit_max",
        },
    )
)
