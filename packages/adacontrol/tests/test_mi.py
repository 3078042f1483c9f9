"""The MI rule shared by AdaControl's ratio and reports: paper, robust and learners."""

import math

import numpy as np
import pytest
from fakes import FakeTrainer
from hypothesis import given, settings
from hypothesis import strategies as st

import adacontrol as ac
import learncurve as lc
import morph_evolve as me

EVERY = np.arange(50.0, 501.0, 50.0)  # AdaControl's first look: L = 500, evaluations every 50
LO, HI = lc.identifiable_alpha_bounds(EVERY, 3000.0)


def curve(A, alpha, c_star=3000.0):
    return EVERY, A * np.tanh(alpha * EVERY / c_star)


def test_the_paper_rule_fits_as_learncurve_does_and_averages_plainly():
    curves = [curve(10.0, 2.0), curve(5.0, 4.0), curve(3.0, 1e4)]
    fits = ac.mi.fit_mi(curves, 3000.0, "paper")
    assert [f.status.value for f in fits] == ["ok", "ok", "saturated"]
    assert fits[2].alpha > 0.5 * lc.DEFAULT_ALPHA_BOUNDS[1]  # on the plateau: near the bound
    alphas = [f.alpha for f in fits]
    assert ac.mi.mean_mi(alphas, "paper") == pytest.approx(np.mean(alphas))


def test_the_robust_rule_censors_at_what_the_points_identify():
    lo, hi = lc.identifiable_alpha_bounds(EVERY, 3000.0)
    fits = ac.mi.fit_mi([curve(3.0, 1e4), curve(2.0, 1e-4), curve(10.0, 8.0)], 3000.0, "robust")
    assert fits[0].alpha == pytest.approx(hi)  # a step: censored at the step limit
    assert fits[1].alpha == pytest.approx(lo)  # a line: censored at the linear limit
    assert fits[2].alpha == pytest.approx(8.0, rel=1e-6)  # inside: the same fit as before
    assert ac.mi.mean_mi([f.alpha for f in fits], "robust") == pytest.approx(
        (hi * lo * 8.0) ** (1 / 3), rel=1e-6
    )


@settings(max_examples=30, deadline=None)
@given(
    alphas=st.lists(st.floats(LO * 1.01, 60.0), min_size=4, max_size=12),
    seed=st.integers(0, 10**6),
)
def test_one_saturated_member_moves_the_robust_ratio_by_a_bounded_factor(alphas, seed):
    """Under the paper's rule one member at the 1e3 bound can swing r by orders of magnitude;
    under the robust rule a member moves r at most by (hi/lo)^(1/n) for a group of n."""
    rng = np.random.default_rng(seed)
    n = len(alphas)
    survivors = sorted(rng.choice(n, size=max(1, n // 2), replace=False))
    fits = ac.mi.fit_mi([curve(10.0, a) for a in alphas], 3000.0, "robust")
    base = [f.alpha for f in fits]
    lo, hi = lc.identifiable_alpha_bounds(EVERY, 3000.0)
    changed = list(base)
    changed[survivors[0]] = ac.mi.fit_mi([curve(10.0, 1e5)], 3000.0, "robust")[0].alpha
    r0 = ac.mi.mi_ratio([base[i] for i in survivors], base, "robust")
    r1 = ac.mi.mi_ratio([changed[i] for i in survivors], changed, "robust")
    factor = (hi / lo) ** (1 / len(survivors))
    assert 1 / factor - 1e-9 <= r1 / r0 <= factor + 1e-9


def test_members_without_an_alpha_are_left_out_under_both_rules():
    flat = (EVERY, np.zeros_like(EVERY))
    for rule in ac.MI_RULES:
        fits = ac.mi.fit_mi([flat, curve(10.0, 2.0)], 3000.0, rule)
        assert math.isnan(fits[0].alpha)
        alphas = [f.alpha for f in fits]
        assert ac.mi.mean_mi(alphas, rule) == pytest.approx(fits[1].alpha)
        assert ac.mi.mi_ratio([alphas[0]], alphas, rule) != ac.mi.mi_ratio(
            [alphas[0]], alphas, rule
        )


def falling(A=2.0, alpha=3.0):
    return EVERY, -A * np.tanh(alpha * EVERY / 3000.0)


@pytest.mark.parametrize("estimator", [ac.MIFit("exact"), ac.MIFit("gd", seed=3)])
def test_the_learners_rule_counts_only_curves_that_rose(estimator):
    """A saturated curve (a non-learner's, flat from the first point) and a falling one are
    left out of both means; rising curves keep the paper rule's alphas."""
    curves = [curve(10.0, 2.0), curve(4.0, 1e-4), curve(3.0, 1e4), falling()]
    keys = [(k, 500) for k in range(len(curves))]
    paper = ac.mi.fit_mi(curves, 3000.0, "paper", estimator, keys)
    learners = ac.mi.fit_mi(curves, 3000.0, "learners", estimator, keys)
    assert [f.status.value for f in paper] == ["ok", "linear", "saturated", "declining"]
    assert [f.alpha for f in learners[:2]] == [f.alpha for f in paper[:2]]
    assert all(math.isnan(f.alpha) for f in learners[2:])
    alphas = [f.alpha for f in learners]
    assert ac.mi.mean_mi(alphas, "learners") == pytest.approx(np.mean(alphas[:2]))
    # the saturated member among the survivors no longer decides the ratio
    assert ac.mi.mi_ratio([alphas[0], alphas[2]], alphas, "learners") == pytest.approx(
        alphas[0] / np.mean(alphas[:2])
    )


def test_an_unknown_rule_is_one_clear_error():
    with pytest.raises(ValueError, match="mi_rule must be one of"):
        ac.AdaControl(mi_rule="median")
    with pytest.raises(ValueError, match="mi_rule must be one of"):
        ac.mi.mean_mi([1.0], "median")


def test_adacontrol_with_the_robust_rule_decides_on_its_ratio():
    """The crossing population (fast learners lead until slow ones overtake) under the robust
    rule: every step's r is the geometric ratio of the robust fits of exactly its survivors,
    and the schedule trains on while r > r_thr."""
    fast = lambda m: m % 2 == 0  # noqa: E731
    params = lambda m: (30.0, 8.0) if fast(m) else (60.0, 1.0)  # noqa: E731
    pop = me.Population(me.GAConfig(population_size=10, max_evaluations=60), seed=0)
    trainer = FakeTrainer(params)
    sched = ac.AdaControl(L=500, U=2000, I=100, r_thr=1.1, mi_rule="robust")
    rec = sched.run_generation(trainer, pop)
    for step in rec.steps:
        prefix = [ac.curve_prefix(trainer, i, step.budget) for i in range(10)]
        alphas = [f.alpha for f in ac.mi.fit_mi(prefix, 3000.0, "robust")]
        surv = [alphas[i] for i in step.survivors]
        assert step.ratio == pytest.approx(np.exp(np.mean(np.log(surv)) - np.mean(np.log(alphas))))
    assert all(s.ratio > 1.1 for s in rec.steps[:-1])
    assert rec.steps[-1].ratio <= 1.1 or rec.steps[-1].budget == 2000


# ------------------------------------------------------------------ the gd estimator (issue 32)
def test_gd_agrees_with_exact_where_alpha_is_identified_and_is_seeded_per_curve():
    curves = [curve(10.0, 20.0), curve(5.0, 30.0)]  # bent well within 500 iterations
    keys = [(0, 500), (1, 500)]
    gd = ac.MIFit("gd", seed=3)
    exact = ac.mi.fit_mi(curves, 3000.0, "paper")
    fits = ac.mi.fit_mi(curves, 3000.0, "paper", gd, keys)
    for e, g in zip(exact, fits, strict=True):
        assert g.alpha == pytest.approx(e.alpha, rel=0.01)
        assert g.A == pytest.approx(e.A, rel=0.01)
    # the same key draws the same start whatever else is fitted with it
    alone = ac.mi.fit_mi(curves[1:], 3000.0, "paper", gd, keys[1:])
    assert alone[0] == fits[1]


def test_gd_stops_on_a_linear_curve_where_its_seed_puts_it():
    line = [(EVERY, 0.01 * EVERY)]
    short = ac.MIFit("gd", lc.DescentSettings(steps=100), seed=0)
    alphas = {ac.mi.fit_mi(line, 3000.0, "paper", short, [(m, 500)])[0].alpha for m in range(6)}
    assert len(alphas) == 6  # a member's start depends on its id
    assert all(np.isfinite(a) for a in alphas)
    again = ac.mi.fit_mi(line, 3000.0, "paper", short, [(2, 500)])[0].alpha
    assert again in alphas
    assert ac.mi.curve_seed(0, 2, 500) != ac.mi.curve_seed(0, 2, 600)
    assert ac.mi.curve_seed(0, 2, 500) != ac.mi.curve_seed(1, 2, 500)


def test_gd_under_the_robust_rule_is_censored_and_flat_curves_are_left_out():
    curves = [(EVERY, 0.01 * EVERY), (EVERY, np.zeros(EVERY.size)), (EVERY, np.ones(EVERY.size))]
    gd = ac.MIFit("gd", lc.DescentSettings(steps=50), seed=1)
    fits = ac.mi.fit_mi(curves, 3000.0, "robust", gd, [(0, 500), (1, 500), (2, 500)])
    assert LO <= fits[0].alpha <= HI
    assert math.isnan(fits[1].alpha)
    assert LO <= fits[2].alpha <= HI


def test_bad_estimator_settings_are_one_clear_error():
    with pytest.raises(ValueError, match="mi_fit must be one of"):
        ac.MIFit("adam")
    with pytest.raises(ValueError, match=r"needs one \(member, budget\) key per curve"):
        ac.mi.fit_mi([curve(1.0, 1.0)], 3000.0, "paper", ac.MIFit("gd"))
    with pytest.raises(ValueError, match=r"mi_fit must be an adacontrol\.mi\.MIFit"):
        ac.AdaControl(mi_fit="gd")


def test_adacontrol_with_gd_records_gd_alphas_and_decides_on_them():
    params = lambda m: (30.0, 8.0) if m % 2 == 0 else (60.0, 1.0)  # noqa: E731
    pop = me.Population(me.GAConfig(population_size=10, max_evaluations=60), seed=0)
    trainer = FakeTrainer(params)
    gd = ac.MIFit("gd", seed=4)
    sched = ac.AdaControl(L=500, U=2000, I=100, r_thr=1.1, mi_fit=gd)
    rec = sched.run_generation(trainer, pop)
    for step in rec.steps:
        prefix = [ac.curve_prefix(trainer, i, step.budget) for i in range(10)]
        keys = [(i, step.budget) for i in range(10)]
        alphas = [f.alpha for f in ac.mi.fit_mi(prefix, 3000.0, "paper", gd, keys)]
        surv = [alphas[i] for i in step.survivors]
        assert step.ratio == pytest.approx(np.mean(surv) / np.mean(alphas))
    final = rec.steps[-1].budget
    prefix = [ac.curve_prefix(trainer, i, final) for i in range(10)]
    keys = [(i, final) for i in range(10)]
    expect = [f.alpha for f in ac.mi.fit_mi(prefix, 3000.0, "paper", gd, keys)]
    assert [rec.alpha[i] for i in range(10)] == expect
