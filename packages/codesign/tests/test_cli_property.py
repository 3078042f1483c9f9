"""A property test of the command line: settings drawn from wide domains (negative, zero,
huge, NaN, infinite, empty, non-ASCII, wrong types), given as a config file to `codesign
run` and as a study plan, are either accepted (a run trains its first segment; a plan lists
its runs) or refused in one line with exit 1 and nothing written. Never a traceback.

Values that are valid but expensive (a population of a million) are left out by
construction: every accepted run starts from a tiny base and only ever gets small valid
numbers, so its first segment takes seconds."""

import json
import math

from helpers import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import codesign.progress
from codesign.progress import QuietReporter
from codesign.store import RunStore

BASE = {"task": "Walker-v0", "budget": 3, "population": 3, "L": 2, "U": 4, "I": 2,
        "c_star": 12.0, "eval_interval": 1, "checkpoint_every": 2, "fit_min": 2, "fit_max": 4,
        "fit_increment": 2, "reevaluate_iterations": 2, "mi_gd_steps": 5}  # fmt: skip
COUNTS = ("budget", "population", "seed", "L", "U", "I", "eval_interval", "checkpoint_every",
          "min_survivors", "fit_increment", "fit_min", "fit_max", "mi_gd_steps",
          "reevaluate_iterations")  # fmt: skip
REALS = ("c_star", "r_thr", "survival_start", "mi_gd_learning_rate", "mi_gd_init_scale",
         "vae_tau", "vae_explore")  # fmt: skip
WORDS = {
    "schedule": ["adacontrol", "fixed:2", "fixed:", "fixed:-1", "fixed:０", "fitcontrol:.1",
                 "fitcontrol:nan", "adacontrol:", "", "sometimes"],
    "task": ["Walker-v0", "", "Nope-v0", "voxelgym/Walker-v0", "Walker-v０"],
    "shape": ["3x3", "5x5", "0x5", "5", "x", "99x99", "３x3"],
    "search": ["ga", "morphvae", "laser", "", "bayes"],
    "mi_rule": ["paper", "robust", "learners", "median"],
    "mi_fit": ["exact", "gd", "adam"],
    "survivor_rule": ["prefix", "evogym", "best"],
}  # fmt: skip

wrong_type = st.one_of(st.text(max_size=6), st.booleans(), st.lists(st.integers(), max_size=2),
                       st.floats(allow_nan=True, allow_infinity=True))  # fmt: skip
count = st.one_of(st.integers(1, 4), st.integers(-(10**20), 0), st.integers(10**9 + 1, 10**30),
                  wrong_type)  # fmt: skip
real = st.one_of(st.floats(0.05, 2.0), st.sampled_from([math.nan, math.inf, -math.inf, 0.0]),
                 st.floats(-1e300, -1e-300), st.floats(1e10, 1e300), wrong_type)  # fmt: skip
word = {
    k: st.one_of(st.sampled_from(v), st.text(max_size=8), wrong_type) for k, v in WORDS.items()
}


def field_values():
    """Up to three run settings, each with a drawn value (more would almost always hold a
    bad one, and the accepted side would go untested)."""
    keys = (*COUNTS, *REALS, *WORDS)
    value = {k: (count if k in COUNTS else real if k in REALS else word[k]) for k in keys}
    return st.lists(st.sampled_from(keys), max_size=3, unique=True).flatmap(
        lambda chosen: st.fixed_dictionaries({k: value[k] for k in chosen}))  # fmt: skip


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if \
            math.isinf(value) else repr(value)  # fmt: skip
    if isinstance(value, int):
        return str(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return json.dumps(value)  # a TOML basic string (JSON's escapes are TOML's)


class StopAfterFirstSegment(QuietReporter):
    def segment_done(self, kind, group, start, target) -> None:
        raise KeyboardInterrupt


def refused_cleanly(result, folder) -> None:
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert lines[0].startswith("Error: "), result.output
    assert not folder.exists(), result.output


SLOW = [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
ACCEPTED: list[dict] = []  # the accepted draws, for the check that both sides were seen


@settings(max_examples=40, deadline=None, suppress_health_check=SLOW)
@given(drawn=field_values())
def test_run_settings_are_trained_or_refused_in_one_line(drawn, tmp_path_factory, monkeypatch):
    monkeypatch.setattr(codesign.progress, "reporter", lambda mode: StopAfterFirstSegment())
    where = tmp_path_factory.mktemp("prop")
    config = where / "run.toml"
    config.write_text("".join(f"{k} = {toml_value(v)}\n" for k, v in {**BASE, **drawn}.items()))
    folder = where / "run"
    result = run_cli("run", "--config", str(config), "--workers", "1", "--quiet", "--out",
                     str(folder))  # fmt: skip
    if result.exit_code == 1:
        refused_cleanly(result, folder)
        return
    assert result.exit_code in (0, 130), (drawn, result.output, result.exception)
    with RunStore.open(folder, readonly=True) as store:
        assert store.controllers("run"), "accepted, but no segment was committed"
    ACCEPTED.append(drawn)


def test_both_sides_were_drawn():
    """The run property saw accepted settings too (it runs first in this file)."""
    assert ACCEPTED, "every drawn setting was refused: the property tested only one side"


@settings(max_examples=25, deadline=None, suppress_health_check=SLOW)
@given(base=field_values(), grid=field_values(), top=real)
def test_study_plans_are_listed_or_refused_in_one_line(base, grid, top, tmp_path_factory):
    where = tmp_path_factory.mktemp("plan")
    lines = ["[base]", *(f"{k} = {toml_value(v)}" for k, v in {**BASE, **base}.items()), "",
             "[[grid]]", *(f"{k} = [{toml_value(v)}]" for k, v in grid.items())]  # fmt: skip
    if not grid:
        lines.append("seed = [0]")
    lines += ["", "[reevaluate]", "iterations = 2", f"top = {toml_value(top)}"]
    plan = where / "plan.toml"
    plan.write_text("\n".join(lines) + "\n")
    folder = where / "study"
    result = run_cli("study", str(plan), "--write-plan", str(where / "copy.toml"))
    if result.exit_code == 1:
        refused_cleanly(result, folder)
        assert not (where / "copy.toml").exists()
        return
    assert result.exit_code == 0, (result.output, result.exception)
    assert "runs ->" in result.output
    again = run_cli("study", str(where / "copy.toml"), "--write-plan", str(where / "c2.toml"))
    assert again.exit_code == 0, again.output  # what it wrote reads back
