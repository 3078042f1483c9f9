"""The analyses on synthetic run folders with known answers."""

import math

import numpy as np
import pytest
import synthetic
from scipy import stats
from synthetic import grid, make_run

import learncurve as lc
from codesign import analysis as an
from codesign.store import RunStore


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
    """Each body's alpha is refitted from its curve up to its budget in the generation; the
    paper rule averages plainly, the robust rule geometrically (the alphas lie inside the
    identifiable range of these curves, so both recover them)."""
    gens = [
        one_generation([0, 1, 2], [1, 5, 2], alpha=[1, 2, 3], survivors=[1, 2], iterations=30),
        one_generation([1, 2, 3], [5, 2, 9], alpha=[2, 3, 8], survivors=[1, 3], iterations=10),
    ]
    folder = make_run(tmp_path / "r", gens)
    paper = an.mi_per_generation(an.load(folder, mi_rule="paper"))
    assert [m["evaluated_mi"] for m in paper] == pytest.approx([2.0, 8.0], rel=1e-6)
    assert [m["survivor_mi"] for m in paper] == pytest.approx([2.5, 5.0], rel=1e-6)
    assert paper[1]["survivor_mi_std"] == pytest.approx(3.0, rel=1e-6)
    robust = an.mi_per_generation(an.load(folder))
    assert [m["evaluated_mi"] for m in robust] == pytest.approx([6 ** (1 / 3), 8.0], rel=1e-6)
    assert [m["survivor_mi"] for m in robust] == pytest.approx([6**0.5, 4.0], rel=1e-6)
    assert robust[1]["survivor_mi_std"] == pytest.approx(math.log(2), rel=1e-6)  # of log alpha
    run = an.load(folder)
    best = an.best_so_far(run)
    assert best == {
        "evaluations": [3, 4],
        "iterations": [30, 40],
        "best": [pytest.approx(5.0), pytest.approx(9.0)],
        "measure": "fitness",
    }
    assert an.iterations_per_evaluation(run) == 10.0
    assert an.total_iterations(run) == 40.0
    assert an.mean_budget(run) == pytest.approx((10 + 11 + 11 + 11) / 4)  # largest budgets
    assert an.compute_to_converge(run) == 40.0  # 5 is not within 5 % of 9


def test_iterations_per_evaluation_leaves_out_a_generation_still_training(tmp_path):
    """An unfinished run's store holds the bodies of the generation in training; neither they
    nor their iterations are in the committed generations, so they do not dilute the mean."""
    gens = [one_generation([0, 1, 2], [1, 5, 2], iterations=30),
            one_generation([1, 2, 3], [5, 2, 9], iterations=10)]  # fmt: skip
    folder = make_run(tmp_path / "r", gens)
    store = RunStore.open(folder)
    store.add_bodies([synthetic.member(m, generation=2) for m in (4, 5)])
    store.close()
    run = an.load(folder)
    assert len(run.bodies) == 6
    assert an.iterations_per_evaluation(run) == 40 / 4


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


def test_mi_rules_on_a_step_and_a_flat_curve(tmp_path):
    """A flat curve determines no alpha under either rule; a step (learned before the first
    point) counts at the paper's 1e3 bound or, robustly, at the step limit of its points."""
    gen = one_generation([0, 1, 2], [1, 2, 3], alpha=[2.0, 1.0, 4.0], survivors=[1, 2])
    step = [(0, 0.0)] + [(c, 2.0) for c in range(1, 11)]
    flat = [(c, 0.0) for c in range(11)]
    folder = make_run(tmp_path / "r", [gen], curves={0: flat, 1: step})
    hi = lc.identifiable_alpha_bounds(range(11), synthetic.C_STAR)[1]
    robust, paper = an.load(folder), an.load(folder, mi_rule="paper")
    assert math.isnan(robust.mi(0))
    assert math.isnan(paper.mi(0))
    assert robust.mi(1) == pytest.approx(hi)
    assert paper.mi(1) > 200  # on the plateau at every point: far above any real speed
    assert robust.mi(2) == pytest.approx(4.0, rel=1e-6)
    (mi,) = an.mi_per_generation(robust)
    assert mi["evaluated_mi"] == pytest.approx((hi * 4.0) ** 0.5, rel=1e-6)
    (mi,) = an.mi_per_generation(paper)
    assert mi["evaluated_mi"] == pytest.approx((paper.mi(1) + 4.0) / 2, rel=1e-6)


def test_the_convergence_table_is_learncurves_on_the_high_performers(tmp_path):
    """Table 1: per task and control level, convergence_iteration of the strong-control
    curves of the top 5 % by true potential, mean and std; the run's own curves (labelled)
    where nothing was re-evaluated."""
    ids = list(range(40))
    tp = {b: 1.0 + b for b in ids}  # top 5 % of 40: bodies 39 and 38
    alpha = {b: 1.0 + (b % 7) for b in ids}
    gen = one_generation(ids, [1.0] * 40, alpha=[2.0] * 40)
    a = make_run(tmp_path / "a", [gen], reeval=tp, reeval_alpha=alpha)
    b = make_run(tmp_path / "b", [gen], seed=1, reeval=tp, reeval_alpha=alpha)
    c = make_run(tmp_path / "c", [gen], task="Carrier-v0", schedule="fixed:40")
    runs = [an.load(f) for f in (a, b, c)]
    table = an.convergence_table(runs)
    expect = []
    for k in (39, 38):
        points = np.array(synthetic.planted_curve(tp[k], alpha[k], synthetic.REEVAL_BUDGET))
        expect.append(lc.convergence_iteration(points[:, 0], points[:, 1]))
    walker = table[("Walker-v0", "fixed:10")]
    assert walker["n"] == 4  # two bodies tie across the two seeds: top 5 % of 80 is 4
    assert sorted(walker["values"]) == sorted(expect * 2)
    assert walker["mean"] == pytest.approx(np.mean(expect))
    assert walker["curves"] == "strong control"
    carrier = table[("Carrier-v0", "fixed:40")]
    assert carrier["curves"] == "run"
    assert carrier["n"] == 2
