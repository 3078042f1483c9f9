"""The analyses on synthetic run folders with known answers."""

import math

import numpy as np
import pytest
from scipy import stats
from synthetic import grid, make_run

from codesign import analysis as an


def one_generation(ids, fitness, alpha=None, survivors=None, iterations=40):
    return {
        "members": list(ids),
        "fitness": dict(zip(ids, fitness, strict=True)),
        "alpha": dict(zip(ids, alpha or [1.0] * len(ids), strict=True)),
        "survivors": survivors or list(ids)[:2],
        "iterations": iterations,
    }


def test_planted_spearman_between_mi_and_true_potential(tmp_path):
    ids = list(range(8))
    alpha = {b: 0.5 + b for b in ids}
    tp = {b: 10.0 - 3 * b for b in ids}  # strictly decreasing in MI: rho = -1
    run = an.load(
        make_run(tmp_path / "r", [one_generation(ids, [1.0] * 8)], reeval=tp, reeval_alpha=alpha)
    )
    res = an.mi_vs_potential(run)
    assert res["rho"] == pytest.approx(-1.0)
    assert res["n"] == 8
    assert res["p"] == pytest.approx(stats.spearmanr(list(alpha.values()), list(tp.values()))[1])


def test_weak_vs_true_paired_t_test(tmp_path):
    ids = [0, 1, 2, 3, 4]
    weak = [1.0, 2.0, 2.5, 4.0, 3.0]
    true = {0: 2.0, 1: 2.5, 2: 4.0, 3: 4.5, 4: 5.0}
    run = an.load(make_run(tmp_path / "r", [one_generation(ids, weak)], reeval=true))
    res = an.weak_vs_true(run)
    want = stats.ttest_rel(weak, list(true.values()))
    assert res["t"] == pytest.approx(want.statistic)
    assert res["p"] == pytest.approx(want.pvalue)


def test_survivor_ranks_by_hand(tmp_path):
    gens = [
        one_generation([0, 1, 2, 3], [4, 3, 2, 1], survivors=[1, 3]),
        one_generation([1, 3, 4, 5], [4, 3, 2, 1], survivors=[4, 1]),
    ]
    tp = {0: 4.0, 1: 3.0, 2: 2.0, 3: 1.0, 4: 10.0, 5: 0.0}
    run = an.load(make_run(tmp_path / "r", gens, reeval=tp))
    ranks = an.survivor_ranks(run)
    # gen 0: by true potential 0,1,2,3 -> survivors 1 (rank 2) and 3 (rank 4): mean 3
    # gen 1: 4,1,3,5 -> survivors 4 (rank 1) and 1 (rank 2): mean 1.5 = perfect
    assert [(r["generation"], r["mean_rank"], r["ideal"]) for r in ranks] == [
        (0, 3.0, 1.5),
        (1, 1.5, 1.5),
    ]
    partial = an.load(make_run(tmp_path / "p", gens, reeval={0: 1.0}))
    assert an.survivor_ranks(partial) == []  # no generation fully re-evaluated


def test_mi_per_generation_and_best_so_far(tmp_path):
    gens = [
        one_generation([0, 1, 2], [1, 5, 2], alpha=[1, 2, 3], survivors=[1, 2], iterations=30),
        one_generation([1, 2, 3], [5, 2, 9], alpha=[4, 6, 8], survivors=[1, 3], iterations=10),
    ]
    run = an.load(make_run(tmp_path / "r", gens))
    mi = an.mi_per_generation(run)
    assert mi[0]["evaluated_mi"] == 2.0
    assert mi[1]["evaluated_mi"] == 8.0  # only body 3 is new in generation 1
    assert mi[0]["survivor_mi"] == 2.5
    assert mi[1]["survivor_mi"] == 6.0
    assert mi[1]["survivor_mi_std"] == 2.0
    best = an.best_so_far(run)
    assert best == {
        "evaluations": [3, 4],
        "iterations": [30, 40],
        "best": [5.0, 9.0],
        "measure": "fitness",
    }
    assert an.iterations_per_evaluation(run) == 10.0
    assert an.convergence_iterations(run) == 40.0  # 5 is not within 5 % of 9


def test_high_performer_diversity_over_all_runs(tmp_path):
    a, b = grid(1000), grid(1000).copy()
    b[0, :3] = (b[0, :3] + 1) % 3  # edit distance 3
    ids = list(range(20))
    grids = {0: a, 1: b}
    tp = {i: float(i == 0) * 100 + float(i == 1) * 90 + i * 0.1 for i in ids}
    r1 = make_run(tmp_path / "a", [one_generation(ids, [1.0] * 20)], grids=grids, reeval=tp)
    r2 = make_run(
        tmp_path / "b",
        [one_generation(ids, [1.0] * 20, iterations=400)],
        schedule="fixed:100",
        reeval=dict.fromkeys(ids, 0.0),
    )
    res = an.high_performer_diversity([an.load(r1), an.load(r2)])
    # 40 bodies -> the top 2 are bodies 0 and 1 of the first run
    g1 = res["groups"][("Walker-v0", "fixed:10")]
    g2 = res["groups"][("Walker-v0", "fixed:100")]
    assert g1["bodies"] == 2
    assert g1["diversity"] == 3.0
    assert g2["bodies"] == 0
    assert math.isnan(g2["diversity"])
    assert (g1["iterations_per_evaluation"], g2["iterations_per_evaluation"]) == (2.0, 20.0)


def test_cost_of_work(tmp_path):
    g = grid(5)
    run = an.load(
        make_run(
            tmp_path / "r",
            [one_generation([0, 1], [1, 1])],
            grids={0: g},
            episodes={0: (10.0, 2.0), 1: (3.0, -1.0)},
        )
    )
    rows = {r["body_id"]: r for r in an.cost_of_work(run)}
    assert rows[0]["cow"] == pytest.approx(10.0 / ((g > 0).sum() * 2.0))
    assert math.isnan(rows[1]["cow"])  # no positive return, no cost of work
    assert rows[0]["empty"] == int((g == 0).sum())
    assert rows[0]["soft"] == int((g == 2).sum())


def test_mean_std():
    assert an.mean_std([1.0, 3.0, np.nan]) == (2.0, pytest.approx(math.sqrt(2)))
    assert an.mean_std([2.0]) == (2.0, 0.0)
    assert all(math.isnan(v) for v in an.mean_std([]))


def test_mi_leaves_out_alphas_the_fit_does_not_identify(tmp_path):
    gen = one_generation([0, 1, 2], [1, 2, 3], alpha=[2.0, 1000.0, 4.0], survivors=[1, 2])
    gen["status"] = {1: "saturated"}  # alpha at its bound: not a measurement
    run = an.load(make_run(tmp_path / "r", [gen]))
    (mi,) = an.mi_per_generation(run)
    assert mi["evaluated_mi"] == 3.0
    assert mi["survivor_mi"] == 4.0
    assert math.isnan(run.mi(1))
    assert run.mi(2) == 4.0
