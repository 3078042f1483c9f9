"""Run configuration: one frozen dataclass, the two presets, TOML loading and validation.

Everything that decides a run's results lives here and is stored in the run folder, so a
resumed run uses exactly the settings it started with.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from adacontrol.mi import MI_FITS
from codesign.components import check_components
from codesign.errors import ConfigError
from codesign.schedules import (
    MAX_BUDGET,
    SCHEDULES,
    NoSettings,
    canonical_schedule,
    parse_schedule,
)
from codesign.schedules import training_range as _training_range
from codesign.searches import SEARCHES, check_search_settings

__all__ = ["PRESETS", "ConfigError", "RunConfig", "load_toml", "normalise_task", "preset",
           "setting_names"]  # fmt: skip


@dataclass(frozen=True)
class RunConfig:
    """Settings of one co-design run; the defaults are the paper's (AdaControl, Carrier-v0)."""

    task: str = "Carrier-v0"
    """EvoGym task name (bare, e.g. ``Carrier-v0``), or one a task module registers."""
    task_module: str = ""
    """A module that registers tasks when imported (``voxelgym.add_task``): an importable
    name or an absolute path to a ``.py`` file, imported by every process that touches the
    run (:mod:`codesign.tasks`); empty: voxelgym's own tasks (and installed packages')."""
    schedule: str = "adacontrol"
    """A registered schedule (:mod:`codesign.schedules`): ``adacontrol``, ``fixed:<C>``,
    ``fitcontrol:<delta>``."""
    shape: str = "5x5"
    """Body grid size, ``HxW`` (rows x columns; the paper: 5x5), for every search."""
    budget: int = 1000
    """Distinct bodies evaluated, the initial population included (EvoGym's convention)."""
    population: int = 25
    """Bodies per generation."""
    seed: int = 0
    """Seed of the GA and (derived per body) of every controller."""
    c_star: float = 3000.0
    """C* of the learning-curve model ``A tanh(alpha C / C*)``."""
    mi_rule: str = "paper"
    """Which fitted alphas count as MI and how they are averaged (``adacontrol.mi``):
    ``paper`` (plain means, linear/saturated fits at learncurve's 1e-3/1e3 bounds) or
    ``robust`` (alphas censored at what a curve's points identify, geometric means) or
    ``learners`` (this toolkit's own: the paper's, over the curves that rose only)."""
    mi_fit: str = "exact"
    """How each curve's alpha is estimated (``adacontrol.mi.MIFit``): ``exact``
    (learncurve's global least squares) or ``gd`` (the paper's gradient descent from a random
    start, seeded by the run seed, the body and the budget)."""
    mi_gd_steps: int = 2000
    """``gd``: Adam steps per fit (learncurve.DescentSettings.steps)."""
    mi_gd_learning_rate: float = 0.05
    """``gd``: Adam's step size in log(alpha) and in A / max|return|."""
    mi_gd_init_scale: float = 1.0
    """``gd``: log(alpha) and A / max|return| start from N(0, init_scale^2)."""
    survivor_rule: str = "prefix"
    """``prefix`` (survivors' fitness read from their curve at the budget) or ``evogym``."""
    eval_interval: int = 50
    """PPO: evaluate the controller every this many iterations (one learning-curve point)."""
    checkpoint_every: int = 100
    """Training stops, commits to the run store and restarts its envs at multiples of this
    budget; a killed run loses at most this much training per body."""
    survival_start: float = 0.6
    """GA: survival fraction at the start (falls linearly with evaluations)."""
    min_survivors: int = 2
    """GA: floor on survivors."""
    reevaluate_iterations: int = 3000
    """Default training budget of ``codesign reevaluate`` (strong control)."""
    search: str = "ga"
    """A registered design search (:mod:`codesign.searches`): ``ga`` (EvoGym's GA,
    morph-evolve), ``morphvae`` (morph-vae) or ``laser`` (morph-laser: GA offspring from a
    chat model)."""
    schedule_settings: Any = None
    """The schedule kind's own settings (its registry entry's dataclass: AdaControl's L, U, I
    and r_thr, FitControl's three); None: that kind's defaults."""
    search_settings: Any = None
    """The search's own settings (MorphVAE's vae_tau and vae_explore, LASeR's llm_url and
    llm_model); None: its defaults."""
    unselected: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    """Settings given for kinds this run does not select (a plan's base L for its fixed
    cells, a TOML file's fit_min before ``--schedule fitcontrol:...``): no part of the run,
    not stored, applied when a later change selects their kind."""

    def __post_init__(self) -> None:
        for name, kind_type in (("schedule_settings", _schedule_type(self.schedule)),
                                ("search_settings", _search_type(self.search))):  # fmt: skip
            if not isinstance(getattr(self, name), kind_type):
                object.__setattr__(self, name, kind_type())

    def __getattr__(self, name: str) -> Any:
        """A setting of the selected schedule or search, read as the run's own (``cfg.L``)."""
        for holder in ("schedule_settings", "search_settings"):
            settings = self.__dict__.get(holder)
            if settings is not None and name in _field_names(type(settings)):
                return getattr(settings, name)
        raise AttributeError(
            f"{name!r} is not a setting of this run (schedule {self.__dict__.get('schedule')}, "
            f"search {self.__dict__.get('search')})"
        )

    def settings(self) -> dict[str, Any]:
        """Every setting of this run by name, flat: the common ones, then its schedule's and
        its search's own (what is stored, and what plans and the CLI name)."""
        out = {name: getattr(self, name) for name in _common_defaults()}
        out.update(dataclasses.asdict(self.schedule_settings))
        out.update(dataclasses.asdict(self.search_settings))
        return out

    def default_of(self, name: str) -> Any:
        """The default of setting ``name`` (common, or any registered kind's own)."""
        return {**_common_defaults(), **_kind_defaults()}[name]

    def validate(self) -> RunConfig:
        """Raise :class:`ConfigError` naming the first bad setting; return self."""
        check_domains(self)
        if self.task_module:
            from codesign.tasks import import_module

            import_module(self.task_module)  # registers its tasks before the lookup
        check_task(self.task, self.task_module)
        check_shape(self.shape, self.task)
        parse_schedule(self.schedule)
        checks = [
            (self.population >= 1, f"population must be >= 1, got {self.population}"),
            (
                self.budget >= max(2, self.population),
                f"budget ({self.budget}) must be at least the population ({self.population})"
                " and at least 2",
            ),
            (self.eval_interval >= 1, f"eval_interval must be >= 1, got {self.eval_interval}"),
            (self.checkpoint_every >= 1, "checkpoint_every must be >= 1"),
            (
                self.mi_fit in MI_FITS,
                f"unknown mi_fit {self.mi_fit!r}; choose {' or '.join(MI_FITS)}",
            ),
            (self.reevaluate_iterations >= 1, "reevaluate_iterations must be >= 1"),
            (
                self.search in SEARCHES,
                f"unknown search {self.search!r}; choose one of {', '.join(SEARCHES)}",
            ),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(message)
        check_components(self)  # what the schedule, the GA and the search check themselves
        first, _ = self.training_range()
        if first < self.eval_interval:
            raise ConfigError(
                f"the first selection happens at budget {first}, before the first learning-curve"
                f" point (eval_interval {self.eval_interval}): lower --eval-interval"
            )
        return self

    def mi_estimator(self):
        """The :class:`adacontrol.MIFit` these settings name (adacontrol and learncurve check
        its values)."""
        import adacontrol as ac
        import learncurve as lc

        descent = lc.DescentSettings(
            steps=self.mi_gd_steps,
            learning_rate=self.mi_gd_learning_rate,
            init_scale=self.mi_gd_init_scale,
        )
        return ac.MIFit(self.mi_fit, descent, seed=self.seed)

    @property
    def body_shape(self) -> tuple[int, int]:
        """:attr:`shape` as ``(rows, columns)``."""
        return parse_shape(self.shape)

    def training_range(self) -> tuple[int, int]:
        """The least and the most iterations the schedule trains a body to (its registry
        entry says: C for ``fixed:C``, L and U for AdaControl, fit_min and fit_max for
        FitControl)."""
        return _training_range(self)

    def to_json(self) -> str:
        """The stored form: every setting of :meth:`settings`, flat."""
        return json.dumps(self.settings(), sort_keys=True)

    @classmethod
    def from_mapping(cls, values: dict[str, Any], base: RunConfig | None = None) -> RunConfig:
        """``base`` (default: the defaults) with ``values`` applied, by setting name (flat, as
        stored and as plans and the CLI write them). A setting of a schedule or search the
        run does not select has no effect and is left out (a plan's base may set L for its
        fixed cells); a name no kind knows is an error."""
        base = base or cls()
        defaults = {**_common_defaults(), **_kind_defaults()}
        unknown = sorted(set(values) - set(defaults))
        if unknown:
            raise ConfigError(f"unknown setting(s): {', '.join(unknown)}")
        out = {}
        for name, value in values.items():
            kind = type(defaults[name])
            try:
                if kind is int and (isinstance(value, bool) or float(value) != int(value)):
                    raise TypeError
                out[name] = kind(value)
            except (TypeError, ValueError, OverflowError):
                raise ConfigError(
                    f"setting {name}: expected {kind.__name__}, got {value!r}"
                ) from None
        if "schedule" in out:
            out["schedule"] = canonical_schedule(out["schedule"])
        if "shape" in out:
            out["shape"] = "{}x{}".format(*parse_shape(out["shape"]))
        common = {k: v for k, v in out.items() if k in _common_defaults()}
        schedule = common.get("schedule", base.schedule)
        search = common.get("search", base.search)
        # every kind setting known so far: set aside earlier, the base's own, given now
        known = {**base.unselected, **dataclasses.asdict(base.schedule_settings),
                 **dataclasses.asdict(base.search_settings)}  # fmt: skip
        known.update({k: v for k, v in out.items() if k not in common})
        holders, selected = {}, set()
        for holder, kind_type in (("schedule_settings", _schedule_type(schedule)),
                                  ("search_settings", _search_type(search))):  # fmt: skip
            names = _field_names(kind_type)
            holders[holder] = kind_type(**{k: v for k, v in known.items() if k in names})
            selected |= names
        rest = {k: v for k, v in known.items() if k not in selected}
        return dataclasses.replace(base, **common, **holders, unselected=rest)


_HOLDERS = ("schedule_settings", "search_settings", "unselected")


@functools.cache
def _field_names(settings_type: type) -> frozenset[str]:
    return frozenset(f.name for f in fields(settings_type))


@functools.cache
def _common_defaults() -> dict[str, Any]:
    """The common settings (RunConfig's own fields) and their defaults, in field order."""
    return {f.name: f.default for f in fields(RunConfig) if f.name not in _HOLDERS}


def _schedule_type(schedule: str) -> type:
    """The settings dataclass of the schedule's kind (no settings for an unknown one: its
    validation says what is wrong)."""
    entry = SCHEDULES.get(str(schedule).partition(":")[0])
    return entry.settings_type if entry else NoSettings


def _search_type(search: str) -> type:
    entry = SEARCHES.get(search)
    return entry.settings_type if entry else NoSettings


def _kind_defaults() -> dict[str, Any]:
    """Every registered kind's own settings and their defaults."""
    out: dict[str, Any] = {}
    for kind in [*SCHEDULES.values(), *SEARCHES.values()]:
        out.update({f.name: f.default for f in fields(kind.settings_type)})
    return out


# The order settings had when they were all RunConfig's fields: a study's run names list the
# settings that differ from its base in this order, so names stay what earlier versions wrote
_NAME_ORDER = (
    "task", "task_module", "schedule", "shape", "budget", "population", "seed", "L", "U", "I",
    "r_thr", "c_star", "mi_rule", "mi_fit", "mi_gd_steps", "mi_gd_learning_rate",
    "mi_gd_init_scale", "survivor_rule", "fit_increment", "fit_min", "fit_max",
    "eval_interval", "checkpoint_every", "survival_start", "min_survivors",
    "reevaluate_iterations", "search", "vae_tau", "vae_explore", "llm_url", "llm_model",
)  # fmt: skip


def setting_names() -> tuple[str, ...]:
    """Every setting a run, a plan or the CLI may name (the common ones and every registered
    kind's own), in the order run names list them."""
    names = [*_common_defaults(), *_kind_defaults()]
    known = [n for n in _NAME_ORDER if n in names]
    return (*known, *[n for n in names if n not in known])


MAX_SEED = 2**63 - 1  # SQLite's largest integer
MAX_COUNT = MAX_BUDGET  # bodies, iterations, steps: far beyond any study


def check_domains(cfg: RunConfig) -> None:
    """Every number within the whole domain any part accepts: floats finite, the seed and
    every count non-negative and storable; one ConfigError naming the first that is not."""
    for name, value in cfg.settings().items():
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"setting {name} must be a finite number, got {value!r}")
        if isinstance(value, int) and name != "seed" and not -MAX_COUNT <= value <= MAX_COUNT:
            raise ConfigError(f"setting {name} is out of range: {value!r}")
    if not 0 <= cfg.seed <= MAX_SEED:
        raise ConfigError(f"seed must be between 0 and 2**63 - 1, got {cfg.seed}")
    if getattr(cfg.search_settings, "llm_url", ""):
        from urllib.parse import urlparse

        url = urlparse(cfg.llm_url)
        if url.scheme not in ("http", "https") or not url.netloc:
            raise ConfigError(
                f"llm_url {cfg.llm_url!r} is not an http(s) URL (e.g. http://localhost:8000/v1)"
            )


MAX_SIDE = 32  # rows or columns of a body: beyond every EvoGym world's room for a robot


def parse_shape(text: str) -> tuple[int, int]:
    """``"7x7"`` -> ``(7, 7)``; a ConfigError for anything but two ASCII numbers >= 1."""
    rows, sep, cols = str(text).strip().lower().partition("x")
    if not (sep and rows.isascii() and cols.isascii() and rows.isdigit() and cols.isdigit()):
        raise ConfigError(f"shape {text!r}: write it HxW, e.g. 5x5 or 7x7")
    shape = (int(rows), int(cols))
    if not all(1 <= side <= MAX_SIDE for side in shape):
        raise ConfigError(f"shape {text!r}: rows and columns must be between 1 and {MAX_SIDE}")
    return shape


def check_shape(text: str, task: str) -> None:
    """A ConfigError unless bodies of ``text``'s shape fit the task's world where it places
    them: inside the world's width and clear of its terrain (the whole array counts)."""
    import numpy as np

    import voxelgym

    shape = parse_shape(text)
    from codesign.gymenvs import is_registry_task

    if not is_registry_task(task):  # an EvoGym-style env: it says itself what fits
        import gymnasium as gym

        try:
            gym.make(task, body=np.full(shape, 4)).close()
        except Exception as exc:  # the user's constructor: its words, on one line
            raise ConfigError(f"shape {text} does not fit {task}: {exc}") from None
        return
    spec = voxelgym.task(task)
    try:
        objects = voxelgym.task_world(task, np.full(shape, 4))
    except ValueError as exc:
        raise ConfigError(f"shape {text} does not fit {task}: {exc}") from None
    width = max(o.x + o.structure.shape[1] for o in objects[1:]) if objects[1:] else None
    if width is not None and spec.robot_at[0] + shape[1] > width:
        raise ConfigError(
            f"shape {text} does not fit {task}: at column {spec.robot_at[0]} a body "
            f"{shape[1]} wide reaches past the world's {width} columns"
        )


def check_task(name: str, module: str = "") -> None:
    """A ConfigError naming the closest known tasks unless ``name`` is a registered task."""
    import voxelgym

    try:
        spec = voxelgym.task(name)
    except ValueError as exc:
        from codesign.gymenvs import body_env_spec

        env_spec = body_env_spec(name)
        if env_spec is not None:  # an EvoGym-style env: the general path
            if not env_spec.max_episode_steps:
                raise ConfigError(
                    f"env {name} is registered without max_episode_steps; register it with "
                    "one (every episode must end)"
                ) from None
            return
        if module:
            raise ConfigError(f"task module {module} does not define {name!r}: {exc}") from None
        raise ConfigError(str(exc)) from None
    if spec.id != name:  # an alias (WingspanMaximizer-v0): store the registry's own id
        raise ConfigError(f"task {name!r} is an alias of {spec.id!r}; use {spec.id}")


def normalise_task(name: str) -> str:
    """Accept ``Carrier-v0`` and ``voxelgym/Carrier-v0``."""
    return name.split("/", 1)[1] if name.startswith("voxelgym/") else name


PRESETS: dict[str, dict[str, Any]] = {
    # A few minutes on 2 cores: 12 Walker bodies, 6 per generation, budgets of tens of
    # iterations. Shows every part of a run; far too short to learn good gaits.
    "quick": {
        "task": "Walker-v0",
        "budget": 12,
        "population": 6,
        "L": 20,
        "U": 60,
        "I": 10,
        "c_star": 90.0,
        "fit_increment": 10,
        "fit_min": 20,
        "fit_max": 60,
        "eval_interval": 5,
        "checkpoint_every": 10,
        "reevaluate_iterations": 90,
    },
    # The paper's settings (AdaControl on Carrier-v0, population 25, 1000 bodies).
    "paper": {"task": "Carrier-v0"},
}


def preset(name: str) -> RunConfig:
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    return RunConfig.from_mapping(PRESETS[name])


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """A TOML file's tables, or one ConfigError line saying why ``what`` (``config file``,
    ``plan file``) cannot be read."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ConfigError(f"{what} {path} does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"{what} {path} is a folder") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{what} {path} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{what} {path} is not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise ConfigError(f"{what} {path} cannot be read: {exc.strerror}") from None


def load_toml(path: str | Path, base: RunConfig) -> RunConfig:
    """Settings from a TOML file (top-level keys named like the run's settings)."""
    values = read_toml(path, "config file")
    if "preset" in values:
        base = preset(str(values.pop("preset")))
    check_search_settings(values, str(values.get("search", base.search)))
    if values.get("task_module"):
        from codesign.tasks import resolve

        values["task_module"] = resolve(str(values["task_module"]), Path(path).parent)
    return RunConfig.from_mapping(values, base)
