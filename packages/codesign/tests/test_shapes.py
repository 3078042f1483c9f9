"""Bodies of any size: 3x3 and 7x7 runs with the GA and MorphVAE store bodies of that shape,
train, render and report; a shape that is malformed or does not fit the task's world is one
line before anything is written."""

import json
import sqlite3

import pytest
from helpers import TINY, codesign, run_cli

from codesign.plan import from_mapping


def stored_grids(folder):
    with sqlite3.connect(folder / "run.sqlite") as conn:
        rows = conn.execute("SELECT hash, grid FROM bodies ORDER BY id").fetchall()
    return [(h, json.loads(g)) for h, g in rows]


@pytest.mark.parametrize(
    ("task", "shape", "search"),
    [("Walker-v0", "3x3", "ga"), ("Walker-v0", "7x7", "morphvae"), ("Climber-v0", "3x3", "ga"),
     ("Walker-v0", "7x7", "ga")],
)  # fmt: skip
def test_a_run_of_another_shape_trains_renders_and_reports(tmp_path, task, shape, search):
    folder = tmp_path / "run"
    codesign("run", "--task", task, "--shape", shape, "--search", search, *TINY,
             "--workers", "2", "--quiet", "--out", str(folder))  # fmt: skip
    rows, cols = map(int, shape.split("x"))
    grids = stored_grids(folder)
    assert len(grids) == 5
    for body_hash, grid in grids:
        assert body_hash.startswith(f"{shape}:")  # a body's id carries its shape
        assert (len(grid), len(grid[0])) == (rows, cols)
    assert "finished" in codesign("show", str(folder)).stdout
    rendered = run_cli("render", str(folder), "--best", "--out", str(tmp_path / "best.gif"))
    assert rendered.exit_code == 0, rendered.output
    drawn = run_cli("render", str(folder), "--bodies", "3", "--out", str(tmp_path / "top.png"))
    assert drawn.exit_code == 0, drawn.output
    reported = run_cli("report", str(folder), "--out", str(tmp_path / "report"))
    assert reported.exit_code == 0, reported.output
    assert (tmp_path / "report" / "report.md").is_file()


@pytest.mark.parametrize(
    ("shape", "task", "message"),
    [
        ("0x5", "Walker-v0", "between 1 and 32"),
        ("5", "Walker-v0", "write it HxW"),
        ("5x", "Walker-v0", "write it HxW"),
        ("５x5", "Walker-v0", "write it HxW"),
        ("40x40", "Walker-v0", "between 1 and 32"),
        ("7x7", "Climber-v0", "does not fit Climber-v0"),
        ("6x6", "Carrier-v0", "does not fit Carrier-v0"),
    ],
)
def test_a_bad_or_unfitting_shape_is_one_line_and_writes_nothing(tmp_path, shape, task, message):
    out = tmp_path / "run"
    result = run_cli("run", "--task", task, "--shape", shape, *TINY, "--out", str(out))
    assert result.exit_code == 1, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert message in lines[0]
    assert not out.exists()


def test_plans_take_a_shape_and_name_the_cell_by_it():
    plan = from_mapping({"base": {"preset": "quick"},
                         "grid": [{"shape": ["5x5", "3x3", "7X7"]}]})  # fmt: skip
    names = [c.name for c in plan.cells()]
    assert names == ["Walker-v0-adacontrol-seed0", "Walker-v0-adacontrol-shape3x3-seed0",
                     "Walker-v0-adacontrol-shape7x7-seed0"]  # fmt: skip
