"""The reproduction analyses in analysis/ on a small study of analytic curves:
mi_estimators (every pseudo step replayed under every estimator x rule, each run's stored r
reproduced by its own estimator), ratio_anatomy (which statuses hold the mean alphas),
ratio_robustness (bound fits and the leave-one-out swing of r), long_curves (each body's
convergence and fits) and reproduction_claims (the paper's claims, with what is missing).
sb3_comparison needs Stable-Baselines3 and trains; it is not run here."""

from __future__ import annotations

import csv
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import adacontrol as ac
import morph_evolve as me
from codesign import plan as plans
from codesign import study
from codesign.config import RunConfig
from codesign.store import RunStore

ROOT = Path(__file__).resolve().parents[1]
EVERY = 50


class AnalyticTrainer:
    """Body ``m`` learns along ``A tanh(alpha C / 3000)`` (fast small, slow large learners,
    some flat), evaluated every 50 iterations; what it trains goes into the run store."""

    def __init__(self, store: RunStore, folder: Path) -> None:
        self.store, self.folder, self.budget = store, folder, {}

    @staticmethod
    def params(m: int) -> tuple[float, float]:
        return [(3.0, 40.0), (6.0, 2.0), (0.0, 1.0), (4.0, 12.0)][m % 4]

    def curve(self, m):
        it = np.arange(0, self.budget.get(m, -1) + 1, EVERY, dtype=float)
        A, alpha = self.params(m)
        return it, A * np.tanh(alpha * it / 3000.0)

    def train(self, members, budget):
        results = []
        for m in members:
            self.budget[m] = budget
            path = self.store.controller_path(m, "run", budget)
            path.write_bytes(b"x")
            it, ret = self.curve(m)
            results.append(
                {
                    "body_id": m,
                    "budget": budget,
                    "file": path,
                    "curve": list(zip(it.astype(int), ret, strict=True)),
                    "episode": {"return": 0.0, "energy": 1.0, "steps": 10},
                }
            )
        self.store.commit_training("run", results)


def make_run(folder: Path, cfg: RunConfig) -> None:
    """Two generations of a real AdaControl schedule over analytic curves, stored."""
    store = RunStore.create(folder, cfg, "test")
    pop = me.Population(
        me.GAConfig(population_size=cfg.population, max_evaluations=cfg.budget), seed=cfg.seed
    )
    schedule = ac.AdaControl(
        L=cfg.L, U=cfg.U, I=cfg.I, r_thr=cfg.r_thr, c_star=cfg.c_star, mi_fit=cfg.mi_estimator()
    )
    trainer = AnalyticTrainer(store, folder)
    cumulative = 0
    for generation in range(2):
        store.add_bodies(pop.members)
        ids = [m.id for m in pop.members]
        evaluations = pop.evaluations
        record = schedule.run_generation(trainer, pop)
        cumulative += record.iterations_trained
        store.commit_generation(generation, record, ids, evaluations, cumulative)
    store.close()


def small_study(tmp_path: Path):
    plan = plans.StudyPlan(
        base={"budget": 20, "population": 8, "L": 200, "U": 400, "I": 100},
        grids=({"schedule": ("adacontrol",), "mi_fit": ("exact", "gd"), "mi_gd_steps": (300,)},),
        name="small",
    )
    folder = study.create(tmp_path / "study", plan)
    cells = plan.cells()
    for cell in cells:
        make_run(folder / study.RUNS / cell.name, cell.config)
    return folder, cells


def load_script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "analysis" / f"{name}.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return script


def test_the_anatomy_counts_every_member_and_reproduces_the_stored_ratio(tmp_path):
    folder, cells = small_study(tmp_path)
    script = load_script("ratio_anatomy")
    out_csv, figure = tmp_path / "anatomy.csv", tmp_path / "anatomy.png"
    script.main([str(folder), "--csv", str(out_csv), "--figure", str(figure)])
    with open(out_csv) as f:
        rows = list(csv.DictReader(f))
    assert {r["run"] for r in rows} == {c.name for c in cells}
    assert len(rows) == 2 * len(cells)  # two generations each
    for r in rows:
        members = sum(int(r[f"{s}_members"]) for s in script.STATUSES)
        survivors = sum(int(r[f"{s}_survivors"]) for s in script.STATUSES)
        assert members == int(r["members"])
        assert survivors == int(r["survivors"]) > 0
        shares = [float(r[f"{s}_alpha_share"]) for s in script.STATUSES]
        assert sum(v for v in shares if v == v) == pytest.approx(1.0)
    with RunStore.open(folder / study.RUNS / cells[0].name) as store:
        last = {s["generation"]: s["ratio"] for s in store.pseudo_steps()}
    mine = [r for r in rows if r["run"] == cells[0].name]
    assert [float(r["r_stored"]) for r in mine] == [last[0], last[1]]
    assert figure.stat().st_size > 10_000


def test_the_replay_covers_every_step_and_reproduces_stored_ratios(tmp_path, capsys):
    folder, cells = small_study(tmp_path)
    script = load_script("mi_estimators")
    out_csv, figure = tmp_path / "mi.csv", tmp_path / "mi.png"
    script.main(
        [
            str(folder),
            "--seeds",
            "4",
            "--steps",
            "20",
            "300",
            "--lr",
            "0.05",
            "--csv",
            str(out_csv),
            "--figure",
            str(figure),
        ]
    )
    text = capsys.readouterr().out
    assert "each run's own estimator reproduces its stored r: True" in text
    with open(out_csv) as f:
        rows = list(csv.DictReader(f))
    stored = 0
    for cell in cells:
        with RunStore.open(folder / study.RUNS / cell.name) as store:
            stored += len(store.pseudo_steps())
    assert len(rows) == stored > 2
    assert {r["run"] for r in rows} == {c.name for c in cells}
    for r in rows:
        assert r["stored_r_reproduced"] == "True"
        for rule in ac.mi.MI_RULES:
            assert float(r[f"exact_{rule}"]) > 0  # the exact fit's r under every rule
            share = float(r[f"gd_300_0.05_{rule}_share_on"])
            assert 0.0 <= share <= 1.0
            lo, mid, hi = (float(r[f"gd_300_0.05_{rule}_{k}"]) for k in ("min", "median", "max"))
            assert lo <= mid <= hi
    assert figure.stat().st_size > 10_000


def test_the_robustness_replay_reproduces_every_stored_ratio(tmp_path, capsys):
    folder, cells = small_study(tmp_path)
    out_csv = tmp_path / "robust.csv"
    load_script("ratio_robustness").main([str(folder), "--csv", str(out_csv)])
    with open(out_csv) as f:
        rows = list(csv.DictReader(f))
    exact = [c for c in cells if c.config.mi_fit == "exact"]
    stored = []
    for cell in exact:
        with RunStore.open(folder / study.RUNS / cell.name, readonly=True) as store:
            stored += store.pseudo_steps()
    mine = [r for r in rows if r["run"] in {c.name for c in exact}]
    assert len(mine) == len(stored) > 2
    for r in mine:  # the exact fit replays its own run's r exactly
        assert r["stored_r_matches"] == "True"
        assert float(r["swing_paper"]) >= 1.0
        assert int(r["linear"]) + int(r["saturated"]) <= int(r["members"]) == 8
    assert "r_paper" in capsys.readouterr().out


def test_long_curves_fits_every_body_of_a_run(tmp_path, capsys):
    folder, cells = small_study(tmp_path)
    run = folder / study.RUNS / cells[0].name
    load_script("long_curves").main([str(run), "--out", str(tmp_path / "curves")])
    with open(tmp_path / "curves.csv") as f:
        rows = list(csv.DictReader(f))
    with RunStore.open(run, readonly=True) as store:
        assert [int(r["body_id"]) for r in rows] == sorted(store.curves("run"))
    for r in rows:
        A, alpha = AnalyticTrainer.params(int(r["body_id"]))
        if A == 0:
            assert r["paper_status"] == "flat"
        elif r["paper_status"] == "ok":  # the exact fit finds the curve's own parameters
            assert float(r["paper_alpha"]) == pytest.approx(alpha, rel=1e-3)
            assert float(r["paper_A"]) == pytest.approx(A, rel=1e-3)
    assert (tmp_path / "curves.png").stat().st_size > 10_000
    assert "convergence iteration: mean" in capsys.readouterr().out


def test_the_claims_say_what_is_missing_without_re_evaluations(tmp_path, capsys):
    import json

    folder, _cells = small_study(tmp_path)
    out = tmp_path / "claims.json"
    load_script("reproduction_claims").main([str(folder), "--json", str(out)])
    claims = json.loads(out.read_text())
    assert claims["4"]["all"]["n"] == 0  # MI vs true potential: no body re-evaluated
    assert len(claims["3"]) == 2  # one group per estimator: survivors' MI per generation
    for trace in claims["3"].values():
        assert trace["generations"] == [0, 1]
        assert all(v > 0 for v in trace["survivor_mi_run_curves"])
        assert all(math.isnan(v) for v in trace["survivor_mi_strong_curves"])  # none re-run
    assert f"wrote {out}" in capsys.readouterr().out
