"""Building a run's components from its settings: the schedule, the design search, and the
check that every package accepts its settings. ``RunConfig.validate``, ``run``, plans and the
CLI all come here; what each kind needs is in its registry entry (:mod:`codesign.schedules`,
:mod:`codesign.searches`)."""

from __future__ import annotations

import re
from collections.abc import Mapping

from codesign.errors import ConfigError
from codesign.schedules import COMMON_RENAMES, Settings, common_arguments, parse_schedule
from codesign.searches import GA_SETTINGS, ga_config, search_kind


def build_schedule(cfg: Settings):
    """The adacontrol schedule a run's settings name."""
    spec = parse_schedule(cfg.schedule)
    return spec.entry.build(cfg, spec.value, common_arguments(cfg))


def build_population(cfg: Settings, store=None):
    """The design search a run's settings name (``store``: the run's, for searches that
    record what they did, like LASeR's chat calls)."""
    return search_kind(cfg.search).build(cfg, store)


def preflight(cfg: Settings) -> None:
    """What the search checks before a run starts or resumes (LASeR: its endpoint answers)."""
    search_kind(cfg.search).preflight(cfg)


def _one_line(what: str, exc: ValueError, renames: Mapping[str, str]) -> ConfigError:
    """A package's ValueError as one ConfigError line in the run settings' names."""
    message = re.sub(r"\b\w+\b", lambda m: renames.get(m[0], m[0]), str(exc))
    return ConfigError(f"{what}: {message}")


def check_components(cfg: Settings) -> None:
    """Build the schedule, the GA settings and the search's own config from ``cfg``: each
    package checks its own settings, and a bad one becomes one ConfigError line."""
    spec = parse_schedule(cfg.schedule)
    flags = [s.flag for s in spec.entry.settings] + ["--c-star", "--mi-gd-*"]
    search = search_kind(cfg.search)
    search_flags = "/".join(s.flag for s in search.settings)
    parts = [
        (
            f"schedule {cfg.schedule} ({'/'.join(flags)})",
            lambda: build_schedule(cfg),
            {**spec.entry.renames, **COMMON_RENAMES},
        ),
        (
            "GA settings (--population/--survival-start/--min-survivors)",
            lambda: ga_config(cfg),
            GA_SETTINGS,
        ),
        (
            f"{search.title} settings ({search_flags})",
            lambda: search.check(cfg),
            {**GA_SETTINGS, **search.renames},
        ),
    ]
    for what, build, renames in parts:
        try:
            build()
        except ValueError as exc:
            if isinstance(exc, ConfigError):
                raise
            raise _one_line(what, exc, renames) from None
