"""The schedule and search registries are the only source: a kind registered here, in a test
module, appears in the CLI, in validation, in the work estimate and in the report."""

import dataclasses

import pytest
from click.testing import CliRunner
from synthetic import make_run
from test_analysis import one_generation

import adacontrol as ac
import morph_evolve as me
from codesign import analysis, report, schedules, searches
from codesign.cli import main
from codesign.config import ConfigError, RunConfig


def _halving_argument(text: str, argument: str) -> int:
    if not argument.isdigit() or int(argument) < 2:
        raise ConfigError(f"schedule {text!r}: use halving:<C> with C >= 2")
    return int(argument)


@dataclasses.dataclass(frozen=True)
class HalvingSettings:
    """A test schedule's setting of its own: what C is divided by."""

    divisor: int = schedules.setting(2, "--divisor", "halving: train C // divisor.")


HALVING = schedules.ScheduleKind(
    name="halving",
    syntax="halving:<C>",
    summary="every body trains C // divisor iterations (a test schedule)",
    parse=_halving_argument,
    build=lambda cfg, value, common: ac.FixedSchedule(int(value) // cfg.divisor, **common),
    training_range=lambda cfg, value: (int(value) // cfg.divisor,) * 2,
    settings_type=HalvingSettings,
    qualifiers=lambda cfg: ["halved"],
)
MIRROR = searches.SearchKind(
    name="mirror",
    title="Mirror",
    summary="the GA under another name (a test search)",
    build=lambda cfg, store: me.Population(searches.ga_config(cfg), seed=cfg.seed),
)


@pytest.fixture
def registered(monkeypatch):
    monkeypatch.setitem(schedules.SCHEDULES, "halving", HALVING)
    monkeypatch.setitem(searches.SEARCHES, "mirror", MIRROR)


def test_a_registered_schedule_and_search_appear_in_the_cli(registered):
    text = CliRunner().invoke(main, ["run", "--help"], terminal_width=200).output
    assert "halving:<C>" in text
    assert "--divisor" in text  # the schedule's own setting, from its dataclass
    assert "mirror" in text
    assert "Mirror: the GA under another name" in text


def test_a_kind_s_own_setting_is_one_entry_everywhere(registered, tmp_path):
    """The setting declared in the entry's dataclass: its default, a mapping key (TOML, plan,
    stored config), validation through the kind's build, and a stored config read back."""
    cfg = RunConfig.from_mapping({"schedule": "halving:1000"}).validate()
    assert (cfg.divisor, cfg.training_range()) == (2, (500, 500))
    cfg = RunConfig.from_mapping({"schedule": "halving:1000", "divisor": 4}).validate()
    assert cfg.schedule_settings == HalvingSettings(divisor=4)
    assert cfg.training_range() == (250, 250)
    assert RunConfig.from_mapping(__import__("json").loads(cfg.to_json())) == cfg
    with pytest.raises(ConfigError, match="setting divisor: expected int"):
        RunConfig.from_mapping({"schedule": "halving:1000", "divisor": "four"})
    # given before the schedule selects the kind (a plan's base), it applies once it does
    early = RunConfig.from_mapping({"divisor": 5})
    assert not hasattr(early, "divisor")
    assert RunConfig.from_mapping({"schedule": "halving:1000"}, early).divisor == 5


def test_validation_and_the_work_estimate_come_from_the_entries(registered):
    cfg = RunConfig.from_mapping({"schedule": "halving:1000", "search": "mirror"}).validate()
    assert cfg.training_range() == (500, 500)
    with pytest.raises(ConfigError, match="use halving:<C> with C >= 2"):
        RunConfig.from_mapping({"schedule": "halving:1"}).validate()
    with pytest.raises(ConfigError, match=r"use adacontrol, fixed:<C>, fitcontrol:<delta> or"):
        RunConfig.from_mapping({"schedule": "sometimes"}).validate()


def test_an_unregistered_kind_is_refused():
    with pytest.raises(ConfigError, match="unknown schedule 'halving:10'"):
        RunConfig.from_mapping({"schedule": "halving:10"}).validate()
    with pytest.raises(ConfigError, match="unknown search 'mirror'"):
        RunConfig.from_mapping({"search": "mirror"}).validate()


def test_reports_label_runs_by_the_entries(registered, tmp_path):
    folder = make_run(
        tmp_path / "r", [one_generation([0, 1, 2, 3], [1.0, 2.0, 3.0, 4.0])], schedule="halving:20"
    )
    run = analysis.load(folder)
    assert run.group == ("Walker-v0", "halving:20 halved")
    run.config = dataclasses.replace(run.config, search="mirror")
    assert run.group == ("Walker-v0", "mirror halving:20 halved")
    md = report.build([folder], tmp_path / "out").read_text()
    assert "halving:20 halved" in md
