"""Studies end to end through the installed command on the local backend: every cell an
ordinary run folder equal to the same run alone, kill -9 of the study process and resume,
``show``, ``report``, ``--dry-run``, ``--write-plan`` and bad input."""

import sys
import tomllib

import pytest
from click.testing import CliRunner
from helpers import (
    TINY_PLAN,
    TINY_RUNS,
    codesign,
    exports,
    kill_study_mid_way,
    study_exports,
)

from codesign import plan as plans
from codesign import study as studies
from codesign.cli import main


def test_every_cell_is_an_ordinary_finished_run(whole):
    assert sorted(p.name for p in (whole / "runs").iterdir()) == sorted(TINY_RUNS)
    assert studies.load(whole) == plans.load(whole / "plan.toml")
    for status in studies.statuses(whole):
        assert status.state == "finished"
        assert status.evaluations == status.config.budget == 5
        assert status.reevaluated == 2  # ceil(0.4 * 5)
        if status.work.exact:  # fixed:4: every body trained to 4 and two re-evaluated to 6
            assert status.body_iterations == status.work.high == 5 * 5 + 2 * 7
        else:
            assert status.work.low <= status.body_iterations <= status.work.high
    shown = codesign("show", str(whole / "runs" / TINY_RUNS[2])).stdout
    assert "finished" in shown
    table = codesign("study", "show", str(whole)).stdout
    assert all(name in table for name in TINY_RUNS)
    assert "4/4 runs finished" in table
    assert codesign("show", str(whole)).stdout == table  # show knows study folders too


def test_a_run_of_a_study_equals_the_same_config_run_alone(whole, tmp_path):
    data = tomllib.loads(TINY_PLAN)
    config = tmp_path / "run.toml"
    config.write_text("".join(f"{k} = {v!r}\n" for k, v in data["base"].items()))
    alone = tmp_path / "alone"
    codesign("run", "--config", str(config), "--schedule", "adacontrol", "--seed", "1",
             "--workers", "1", "--out", str(alone), "--quiet")  # fmt: skip
    codesign("reevaluate", str(alone), "--iterations", "6", "--top", "0.4", "--quiet")
    assert exports(alone) == exports(whole / "runs" / "Walker-v0-adacontrol-seed1")


def test_kill_9_of_the_study_then_resume_gives_the_uninterrupted_exports(
    plan_file, whole, tmp_path
):
    folder = tmp_path / "killed"
    kill_study_mid_way(plan_file, folder)
    states = {s.name: s.state for s in studies.statuses(folder)}
    assert "finished" not in states.values() or len(set(states.values())) > 1
    out = codesign("study", "resume", str(folder), "--workers", "1", "--quiet")
    assert "4/4 runs finished" in out.stdout
    assert study_exports(folder) == study_exports(whole)
    again = codesign("study", "resume", str(folder), "--quiet")  # finished: nothing to do
    assert "4/4 runs finished" in again.stdout
    assert study_exports(folder) == study_exports(whole)


def test_resume_only_some_runs_leaves_the_others_as_they_are(plan_file, whole, tmp_path):
    """--only works on the runs it names (globs); the rest continue in a later session, and
    the study ends equal to the uninterrupted one. A pattern matching no run: one line."""
    folder = tmp_path / "killed"
    kill_study_mid_way(plan_file, folder)
    before = {s.name: (s.state, s.body_iterations) for s in studies.statuses(folder)}
    out = codesign("study", "resume", str(folder), "--only", "*-seed1", "--quiet")
    after = {s.name: (s.state, s.body_iterations) for s in studies.statuses(folder)}
    for name in TINY_RUNS:
        if name.endswith("seed1"):
            assert after[name][0] == "finished"
            assert exports(folder / "runs" / name) == exports(whole / "runs" / name)
        else:
            assert after[name] == before[name]
    assert "runs finished" in out.stdout
    bad = run_cli("study", "resume", str(folder), "--only", "Carrier-*")
    assert bad.exit_code == 1
    assert "--only 'Carrier-*' matches no run of this study" in bad.output
    assert len(bad.output.strip().splitlines()) == 1
    codesign("study", "resume", str(folder), "--quiet")
    assert study_exports(folder) == study_exports(whole)


def test_report_takes_a_study_folder(whole, tmp_path):
    out = tmp_path / "report"
    codesign("report", str(whole), "--out", str(out))
    text = (out / "report.md").read_text()
    for name in TINY_RUNS:
        assert f"runs/{name}" in text
    assert (out / "weak_vs_true.png").stat().st_size > 1000


def test_dry_run_prints_the_runs_and_their_cost_and_writes_nothing(plan_file, tmp_path):
    out = codesign("study", str(plan_file), "--dry-run", "--workers", "2")
    for name in TINY_RUNS:
        assert name in out.stdout
    assert "fixed4-seed0" in out.stdout
    assert " 39 " in out.stdout
    assert "39-59" in out.stdout  # AdaControl between L = 4 and U = 8
    assert "4 runs, 156-196 PPO body-iterations" in out.stdout
    assert "core-hours" in out.stdout
    assert "on 2 workers" in out.stdout
    assert not list(tmp_path.iterdir())
    reduced = codesign("study", "--plan", "reduced", "--dry-run", "--quiet").stdout
    assert reduced.startswith("reduced: 34 runs")


def test_write_plan_gives_an_editable_copy(tmp_path):
    path = tmp_path / "paper.toml"
    out = codesign("study", "--plan", "paper", "--write-plan", str(path))
    assert "120 runs" in out.stdout
    assert plans.load(path) == plans.builtin("paper")
    assert path.read_text().startswith("# The paper's grid")


def run_cli(*args):
    return CliRunner().invoke(main, list(args))


@pytest.mark.parametrize(
    ("plan_text", "message"),
    [
        (TINY_PLAN + "\n[extras]\nx = 1\n", "unknown section(s) extras"),
        (TINY_PLAN.replace("[[grid]]", "[[grid]]\nsped = [1]"), "varies 'sped'"),
        ("[base]\ntask = 'Walker-v0'\n[[grid]]\n", "grid 1 is empty"),
        (TINY_PLAN.replace('"adacontrol"]', '"sometimes"]'), "unknown schedule 'sometimes'"),
    ],
)
def test_bad_plans_stop_with_one_line_and_write_nothing(tmp_path, plan_text, message):
    path = tmp_path / "plan.toml"
    path.write_text(plan_text)
    out = run_cli("study", str(path), "--out", str(tmp_path / "s"))
    assert out.exit_code == 1
    assert message in out.output
    assert len(out.output.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()


def test_other_bad_study_input(plan_file, whole, tmp_path):
    out = run_cli("study", str(plan_file), "--plan", "reduced", "--out", str(tmp_path / "s"))
    assert out.exit_code == 2
    assert "not both" in out.output
    out = run_cli("study", str(plan_file), "--out", str(whole))
    assert out.exit_code == 1
    assert "codesign study resume" in out.output
    out = run_cli("study", "resume", str(tmp_path / "nothing"))
    assert out.exit_code == 1
    assert "not a study folder" in out.output
    out = run_cli("study", str(plan_file), "--out", str(tmp_path / "s"), "--address", "x:1")
    assert out.exit_code == 1
    assert "--address is for --backend ray" in out.output
    assert not (tmp_path / "s").exists()


def test_the_ray_backend_without_ray_says_how_to_install_it(plan_file, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed: import ray fails
    out = run_cli("study", str(plan_file), "--out", str(tmp_path / "s"), "--backend", "ray")
    assert out.exit_code == 1
    assert 'pip install "codesign[ray]"' in out.output
    assert len(out.output.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()
