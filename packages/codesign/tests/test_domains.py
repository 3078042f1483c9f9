"""Every setting is checked over its whole domain before anything is written, and schedule
strings have one canonical form that runs are stored and named by."""

import pytest
from helpers import run_cli

from codesign import plan as plans
from codesign.config import ConfigError, RunConfig


@pytest.mark.parametrize(
    ("written", "canonical"),
    [
        ("fixed:20", "fixed:20"),
        ("fixed:020", "fixed:20"),
        ("fitcontrol:0.1", "fitcontrol:0.1"),
        ("fitcontrol:.1", "fitcontrol:0.1"),
        ("fitcontrol:0.10", "fitcontrol:0.1"),
        ("fitcontrol:1e-1", "fitcontrol:0.1"),
        ("fitcontrol:1", "fitcontrol:1.0"),
        ("adacontrol", "adacontrol"),
    ],
)
def test_schedules_are_stored_in_one_canonical_form(written, canonical):
    cfg = RunConfig.from_mapping({"schedule": written, "eval_interval": 5})
    assert cfg.schedule == canonical
    assert RunConfig.from_mapping({"schedule": cfg.schedule}).schedule == canonical


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"schedule": "adacontrol:"}, "ends with ':'"),
        ({"schedule": "fixed:"}, "ends with ':'"),
        ({"schedule": "fixed:２０"}, "ASCII digits"),
        ({"schedule": "fixed:99999999999999999999"}, "at most 1,000,000,000"),
        ({"schedule": "fitcontrol:inf"}, "a finite number"),
        ({"schedule": "fitcontrol:nan"}, "a finite number"),
        ({"seed": -1}, "seed must be between 0"),
        ({"seed": 2**63}, "seed must be between 0"),
        ({"c_star": float("inf")}, "c_star must be a finite number"),
        ({"r_thr": float("nan")}, "r_thr must be a finite number"),
        ({"survival_start": float("-inf")}, "survival_start must be a finite number"),
        ({"L": 10**12}, "L is out of range"),
        ({"search": "laser", "llm_url": "not-a-url", "llm_model": "m"}, "not an http(s) URL"),
    ],
)
def test_out_of_domain_settings_are_one_config_error(values, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        RunConfig.from_mapping(values).validate()


def test_the_command_refuses_them_before_creating_a_folder(tmp_path):
    cases = [
        ["--seed", "-1"],
        ["--c-star", "inf"],
        ["--r-thr", "nan"],
        ["--schedule", "fixed:99999999999999999999"],
        ["--schedule", "adacontrol:"],
        ["--search", "laser", "--llm-url", "not-a-url", "--llm-model", "m"],
    ]
    for args in cases:
        out = tmp_path / "run"
        result = run_cli("run", "--preset", "quick", *args, "--out", str(out))
        assert result.exit_code == 1, (args, result.output)
        assert len(result.output.strip().splitlines()) == 1, result.output
        assert not out.exists(), args


def test_two_grid_cells_of_one_canonical_config_are_one_run():
    plan = plans.from_mapping(
        {
            "base": {"preset": "quick"},
            "grid": [{"schedule": ["fixed:20", "fixed:020"]},
                     {"schedule": ["fitcontrol:.1", "fitcontrol:0.10", "fitcontrol:1e-1"]}],
        }
    )  # fmt: skip
    assert [c.name for c in plan.cells()] == ["Walker-v0-fixed20-seed0",
                                             "Walker-v0-fitcontrol0.1-seed0"]  # fmt: skip


def test_a_bad_seed_in_a_plan_stops_the_study_before_it_is_written(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text('[base]\npreset = "quick"\n\n[[grid]]\nseed = [0, -3]\n')
    result = run_cli("study", str(plan), "--out", str(tmp_path / "study"))
    assert result.exit_code == 1
    assert "seed must be between 0" in result.output
    assert not (tmp_path / "study").exists()
