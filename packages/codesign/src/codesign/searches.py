"""Design searches: one entry per outer-loop search, and the only place that knows them.

Every search asks for bodies, is told their fitness and selects (the ask / select / commit
interface of :class:`morph_evolve.Population`, which adacontrol's schedules drive). Its
:class:`SearchKind` entry names its own run settings (the CLI options come from them),
checks them by building its package's config, builds the population for a run, and may
check something before a run starts (LASeR: that its chat endpoint answers). Adding a search
is one :func:`register_search` call.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from codesign.errors import ConfigError
from codesign.schedules import NoSettings, Setting, Settings, setting, settings_of


def _nothing(cfg: Settings) -> None:
    return None


@dataclass(frozen=True)
class SearchKind:
    """One design search: its settings, their check, and how a run builds it."""

    name: str
    title: str
    """How people write its name (error lines, help): "MorphVAE"."""
    summary: str
    """What it is, in a few words (the CLI's help)."""
    build: Callable[[Settings, Any], Any]
    """``(run settings, run store or None) -> population`` (ask / select / commit)."""
    check: Callable[[Settings], object] = _nothing
    """Builds the package's own config from the settings (its ValueError names the field)."""
    preflight: Callable[[Settings], None] = _nothing
    """Runs before a run starts or resumes; a ConfigError stops it with one line."""
    settings_type: type = NoSettings
    """Its own settings: a frozen dataclass of :func:`~codesign.schedules.setting` fields."""
    renames: Mapping[str, str] = field(default_factory=dict)
    """The package's parameter names -> the run settings they come from (for error lines)."""
    in_label: bool = True
    """Whether reports name the search before the schedule (all but the default GA)."""

    @property
    def settings(self) -> tuple[Setting, ...]:
        return settings_of(self.settings_type)


@dataclass(frozen=True)
class MorphVAESettings:
    """MorphVAE's own settings."""

    vae_tau: float = setting(1.5, "--vae-tau", "MorphVAE: inverse temperature of the "
                             "fitness-weighted refit (0.7 in the second published "
                             "variant).")  # fmt: skip
    vae_explore: float = setting(0.0, "--vae-explore", "MorphVAE: share of exploration "
                                 "proposals, falling linearly over generations (0.5 in the "
                                 "second published variant).")  # fmt: skip


@dataclass(frozen=True)
class LaserSettings:
    """LASeR's own settings; the API key is read from OPENAI_API_KEY and never stored."""

    llm_url: str = setting("", "--llm-url", "LASeR: base URL of an OpenAI-compatible chat "
                           "endpoint, e.g. http://localhost:8000/v1.")  # fmt: skip
    llm_model: str = setting("", "--llm-model", "LASeR: the chat model's name at that "
                             "endpoint (API key from OPENAI_API_KEY).")  # fmt: skip


SEARCHES: dict[str, SearchKind] = {}


def register_search(kind: SearchKind) -> SearchKind:
    """Add (or replace) a search; the CLI, validation, studies and reports see it."""
    SEARCHES[kind.name] = kind
    return kind


def check_search_settings(given, search: str) -> None:
    """Settings of a search the run does not use would have no effect: a ConfigError naming
    the search they belong to (``given``: the settings a user wrote, by field)."""
    own = {s.field for s in SEARCHES[search].settings} if search in SEARCHES else set()
    for kind in SEARCHES.values():
        if kind.name == search:
            continue
        for entry in kind.settings:
            if entry.field in given and entry.field not in own:
                raise ConfigError(
                    f"{entry.flag} ({entry.field}) is a setting of search {kind.name} "
                    f"({kind.title}); this run's search is {search} (set search = "
                    f"{kind.name}, or drop it)"
                )


def search_kind(name: str) -> SearchKind:
    if name not in SEARCHES:
        raise ConfigError(f"unknown search {name!r}; choose one of {', '.join(SEARCHES)}")
    return SEARCHES[name]


# ---------------------------------------------------------------------------- the GA
# GAConfig's parameters -> the run settings they come from (also the names in error lines)
GA_SETTINGS = {
    "shape": "body_shape",
    "population_size": "population",
    "max_evaluations": "budget",
    "survival_start": "survival_start",
    "min_survivors": "min_survivors",
}


def ga_config(cfg: Settings):
    """The GA's settings of a run (morph-evolve validates them); LASeR breeds with them too."""
    import morph_evolve as me

    return me.GAConfig(**_passed(cfg, GA_SETTINGS))


def _passed(cfg: Settings, names: Mapping[str, str]) -> dict:
    """A package config's keyword arguments, each read from the run setting it maps to."""
    return {parameter: getattr(cfg, setting) for parameter, setting in names.items()}


def _ga(cfg: Settings, store) -> Any:
    import morph_evolve as me

    return me.Population(ga_config(cfg), seed=cfg.seed)


# ---------------------------------------------------------------------------- MorphVAE
# MorphVAEConfig's parameters -> the run settings they come from
VAE_SETTINGS = {**GA_SETTINGS, "tau": "vae_tau", "explore_rate": "vae_explore"}


def vae_config(cfg: Settings):
    """MorphVAE's settings of a run (morph-vae validates them)."""
    import morph_vae as mv

    return mv.MorphVAEConfig(**_passed(cfg, VAE_SETTINGS))


def _morphvae(cfg: Settings, store) -> Any:
    import morph_vae as mv

    return mv.MorphVAESearch(vae_config(cfg), seed=cfg.seed)


# ---------------------------------------------------------------------------- LASeR
def laser_task_text(task_id: str) -> str:
    """LASeR's sentence on the task, from voxelgym's definition of it; empty (LASeR's own
    published words) for the four tasks LASeR was published with, so their prompts stay."""
    import morph_laser as ml
    import voxelgym

    if task_id in ml.prompts.TASKS:
        return ""
    spec = voxelgym.task(task_id)
    return f"The task: {spec.summary}. {spec.description} "


def chat_client(cfg: Settings):
    """LASeR's chat client for a run (the key comes from the environment)."""
    import morph_laser as ml

    return ml.ChatClient(cfg.llm_url, cfg.llm_model)


def _laser_check(cfg: Settings) -> None:
    if not (cfg.llm_url and cfg.llm_model):
        raise ConfigError(
            "search laser needs --llm-url (an OpenAI-compatible endpoint) and --llm-model"
        )


def _laser_preflight(cfg: Settings) -> None:
    """One clear line (a ConfigError) when LASeR's endpoint does not answer."""
    import morph_laser as ml

    try:
        chat_client(cfg).check()
    except ml.ChatError as exc:
        raise ConfigError(str(exc)) from None


def _laser(cfg: Settings, store) -> Any:
    """GA offspring proposed by a chat model; its calls are recorded in (and replayed from)
    the run store."""
    import morph_laser as ml
    from codesign.llm import RecordedChat

    if store is None:
        raise ValueError("search laser needs the run store (its chat transcript)")
    holder: list = []
    chat = RecordedChat(store, chat_client(cfg), lambda: holder[0].generation)
    laser = ml.LaserConfig(cfg.task, task_text=laser_task_text(cfg.task))
    search = ml.LaserSearch(ga_config(cfg), laser, chat, seed=cfg.seed)
    holder.append(search)
    return search


register_search(
    SearchKind(
        name="ga",
        title="GA",
        summary="EvoGym's genetic algorithm (morph-evolve)",
        build=_ga,
        in_label=False,
    )
)
register_search(
    SearchKind(
        name="morphvae",
        title="MorphVAE",
        summary="a VAE over bodies refitted to the fittest (morph-vae)",
        build=_morphvae,
        check=vae_config,
        settings_type=MorphVAESettings,
        renames=VAE_SETTINGS,
    )
)
register_search(
    SearchKind(
        name="laser",
        title="LASeR",
        summary="GA offspring proposed by a chat model (morph-laser)",
        build=_laser,
        check=_laser_check,
        preflight=_laser_preflight,
        settings_type=LaserSettings,
    )
)
