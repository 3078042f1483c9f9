"""codesign report and render: every file, valid images, honest about missing data."""

import re

import numpy as np
from click.testing import CliRunner
from helpers import TINY, codesign
from PIL import Image
from synthetic import kl_of, make_run
from test_analysis import one_generation

from codesign.cli import main

FIGURES = {
    "best_vs_compute.png",
    "learning_curves.png",
    "mi_generations.png",
    "mi_vs_potential.png",
    "weak_vs_true.png",
    "survivor_ranking.png",
    "diversity.png",
    "mi_vs_cow.png",
    "threshold_sweep.png",
    "ppo_diagnostics.png",
}


def studies(tmp_path):
    """Two seeds of fixed:10, one fixed:40 and one adacontrol run, all re-evaluated."""
    rng = np.random.default_rng(0)
    folders = []
    for k, (schedule, seed, its) in enumerate(
        [("fixed:10", 0, 40), ("fixed:10", 1, 40), ("fixed:40", 0, 160), ("adacontrol", 0, 90)]
    ):
        base = 10 * k
        ids0, ids1 = [base + i for i in range(4)], [base + 1, base + 2, base + 4, base + 5]
        gens = [
            one_generation(ids0, rng.uniform(0, 3, 4).tolist(), rng.uniform(0.5, 3, 4).tolist(),
                           survivors=ids0[1:3], iterations=its),
            one_generation(ids1, rng.uniform(0, 3, 4).tolist(), rng.uniform(0.5, 3, 4).tolist(),
                           survivors=ids1[:2], iterations=its // 2),
        ]  # fmt: skip
        tp = {b: float(rng.uniform(1, 5)) for b in set(ids0) | set(ids1)}
        folders.append(
            make_run(
                tmp_path / f"run{k}",
                gens,
                schedule=schedule,
                seed=seed,
                reeval=tp,
                reeval_alpha={b: float(rng.uniform(0.5, 3)) for b in tp},
            )
        )
    return folders


def test_report_writes_every_figure_and_the_numbers(tmp_path):
    folders = studies(tmp_path)
    out = tmp_path / "report"
    res = CliRunner().invoke(main, ["report", *map(str, folders), "--out", str(out)])
    assert res.exit_code == 0, res.output
    md = (out / "report.md").read_text()
    assert set(re.findall(r"\]\(([\w.]+\.png)\)", md)) == FIGURES
    for name in FIGURES:
        with Image.open(out / name) as img:
            img.verify()
            assert img.format == "PNG"
    assert "Not available" not in md
    assert "fixed:10 (Walker-v0)" in md  # seeds grouped by schedule and task
    assert "Spearman rho" in md
    assert "Convergence iterations (the paper's Table 1)" in md
    assert "compute to converge" in md
    assert "± " in md


def test_ppo_diagnostics_are_those_of_the_best_bodies(tmp_path):
    """The diagnostics section lists the five best bodies by true potential, best first, with
    the largest approx KL of their strong-control training."""
    from codesign import analysis as an
    from codesign import report

    folders = studies(tmp_path)
    runs = [an.load(f) for f in folders]
    ranked = sorted(
        ((r.true_potential(b), r, b) for r in runs for b in r.reeval), key=lambda t: -t[0]
    )
    sec = report.training_diagnostics(runs, report.Place(tmp_path))
    rows = [line.split(" | ") for line in sec.body.splitlines()[2:]]
    assert len(rows) == 5
    for row, (_, r, b) in zip(rows, ranked[:5], strict=True):
        assert row[0].endswith(f"body {b} ({r.config.schedule}, seed {r.config.seed})")
        assert float(row[2]) == float(f"{kl_of(b):.3g}")


def test_report_says_what_is_missing(tmp_path):
    folder = make_run(tmp_path / "r", [one_generation([0, 1, 2, 3], [1.0, 2.0, 3.0, 4.0])])
    out = tmp_path / "report"
    res = CliRunner().invoke(main, ["report", str(folder), "--out", str(out)])
    assert res.exit_code == 0, res.output
    md = (out / "report.md").read_text()
    assert md.count("*Not available:") >= 3  # MI vs potential, weak vs true, survivor ranks
    assert "Best fitness (no re-evaluation)" in md
    bad = CliRunner().invoke(main, ["report", str(tmp_path / "none"), "--out", str(out)])
    assert bad.exit_code == 1
    assert "does not exist" in bad.output


def test_a_multi_task_study_gets_a_part_and_figures_per_task(tmp_path):
    """Returns of different tasks are never drawn on one axis: one part per task, figures
    prefixed by the task, and Table 1 with one row per task."""
    ids = list(range(20))  # the top 5 % of a task's 40 bodies: two, so diversity exists
    gen = one_generation(ids, [1.0 + b for b in ids], alpha=[1.0 + b % 4 for b in ids])
    folders = [
        make_run(tmp_path / f"{task}-{schedule}", [gen], task=task, schedule=schedule,
                 reeval={b: 2.0 + b + 10 * (schedule == "adacontrol") for b in ids})
        for task in ("Walker-v0", "Carrier-v0")
        for schedule in ("fixed:10", "adacontrol")
    ]  # fmt: skip
    out = tmp_path / "report"
    res = CliRunner().invoke(main, ["report", *map(str, folders), "--out", str(out)])
    assert res.exit_code == 0, res.output
    md = (out / "report.md").read_text()
    assert "## Walker-v0" in md
    assert "## Carrier-v0" in md
    images = set(re.findall(r"\]\(([\w.-]+\.png)\)", md))
    for prefix in ("walker-v0-", "carrier-v0-"):
        assert {name.removeprefix(prefix) for name in images if name.startswith(prefix)} == FIGURES
    assert len(images) == 2 * len(FIGURES)
    table = md.split("Convergence iterations (the paper's Table 1)")[1].split("## Walker")[0]
    assert "| task | fixed:10 | adacontrol |" in table
    assert "| Walker-v0 |" in table
    assert "| Carrier-v0 |" in table


def test_a_one_generation_run_draws_visible_points(tmp_path, monkeypatch):
    """Short series get a marker at each point: a one-point best-so-far curve is not a line
    of zero length."""
    from codesign import report

    drawn = {}

    def keep(fig, out, name):
        drawn[name] = [line for ax in fig.axes for line in ax.get_lines()]
        return name

    monkeypatch.setattr(report, "_save", keep)
    folder = make_run(tmp_path / "r", [one_generation([0, 1, 2, 3], [1.0, 2.0, 3.0, 4.0])])
    report.build([folder], tmp_path / "out")
    series = [line for line in drawn["best_vs_compute.png"] if len(line.get_xdata()) >= 1]
    assert series
    for line in series:
        assert len(line.get_xdata()) == 1
        assert line.get_marker() not in (None, "None", "", " ")
    for line in drawn["learning_curves.png"]:
        assert line.get_marker() not in (None, "None", "", " ")  # 11 points each


def test_render_a_real_run(tmp_path):
    folder = tmp_path / "run"
    codesign("run", "--task", "Carrier-v0", *TINY, "--out", str(folder), "--quiet")
    out = codesign("render", str(folder), "--best", "--out", str(tmp_path / "robot.gif"),
                   "--every", "10")  # fmt: skip
    assert "return" in out.stdout
    with Image.open(tmp_path / "robot.gif") as gif:
        assert gif.n_frames == 51  # the first frame and every 10th of 500 steps
    codesign("render", str(folder), "--bodies", "4", "--out", str(tmp_path / "bodies.png"))
    with Image.open(tmp_path / "bodies.png") as img:
        assert img.format == "PNG"
    bad = codesign("render", str(folder), "--body", "0", "--iterations", "3", check=False)
    assert bad.returncode == 1
    assert "controllers trained to" in bad.stderr
    rep = codesign("report", str(folder), "--out", str(tmp_path / "rep"))
    assert "report:" in rep.stdout
    assert (tmp_path / "rep" / "report.md").is_file()
