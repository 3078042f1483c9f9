"""Schedules against fake trainers and the real morph-evolve population."""

import itertools

import numpy as np
import pytest
from fakes import FakeTrainer
from hypothesis import given, settings
from hypothesis import strategies as st

import adacontrol as ac
import learncurve as lc
import morph_evolve as me


def population(P=10, E=60, seed=0):
    return me.Population(me.GAConfig(population_size=P, max_evaluations=E), seed=seed)


def test_fixed_schedule_trains_exactly_c():
    pop = population()
    trainer = FakeTrainer(lambda m: (10.0 + m, 1.0 + (m % 3)))
    rec = ac.FixedSchedule(300).run_generation(trainer, pop)
    assert {b for _, b in trainer.calls} == {300}
    assert set(rec.budgets.values()) == {300}
    assert rec.iterations_trained == 10 * 301
    assert len(rec.survivors) == len(pop.survivor_history[-1])


def test_equal_alphas_stop_adacontrol_at_L():
    pop = population()
    trainer = FakeTrainer(lambda m: (5.0 + m, 2.0))
    rec = ac.AdaControl(L=500, U=2000, I=100).run_generation(trainer, pop)
    assert [s.budget for s in rec.steps] == [500]
    assert rec.steps[0].ratio == pytest.approx(1.0, rel=1e-6)
    assert set(rec.budgets.values()) == {500}


def crossing_population():
    """Fast learners (alpha 8, A 30) lead until the slow ones (alpha 1, A 60) overtake."""
    fast = lambda m: m % 2 == 0  # noqa: E731
    params = lambda m: (30.0, 8.0) if fast(m) else (60.0, 1.0)  # noqa: E731
    C = np.arange(50, 3001, 50.0)
    cross = C[np.argmax(60 * np.tanh(C / 3000) > 30 * np.tanh(8 * C / 3000))]
    return params, int(cross)


def test_adacontrol_stops_where_slow_learners_take_over():
    params, cross = crossing_population()  # slow learners lead from 1650 iterations on
    pop = population(P=10, E=60)
    trainer = FakeTrainer(params)
    rec = ac.AdaControl(L=500, U=2000, I=100, r_thr=1.1).run_generation(trainer, pop)
    budgets = [s.budget for s in rec.steps]
    stop = 500 + -(-(cross - 500) // 100) * 100  # the first budget on the grid past the crossing
    assert cross == 1650
    assert budgets == list(range(500, stop + 1, 100))
    assert rec.steps[-1].ratio < 1.1 < rec.steps[0].ratio
    assert all(m % 2 == 1 for m in rec.survivors)  # the slow, high-potential bodies survive


def test_ratio_uses_exactly_the_pseudo_selected_survivors():
    params, _ = crossing_population()
    pop = population(P=10, E=60)
    trainer = FakeTrainer(params)
    rec = ac.AdaControl(L=500, U=800, I=100).run_generation(trainer, pop)
    for step in rec.steps:
        ids = list(range(10))
        prefix = [ac.curve_prefix(trainer, i, step.budget) for i in ids]
        alphas = lc.fit_curves([p[0] for p in prefix], [p[1] for p in prefix]).alpha
        surv = [alphas[i] for i in step.survivors]
        assert step.ratio == pytest.approx(np.mean(surv) / np.mean(alphas), rel=1e-9)


@settings(max_examples=25)
@given(
    L=st.integers(1, 12).map(lambda k: 50 * k),
    extra=st.integers(0, 20).map(lambda k: 50 * k),
    I=st.sampled_from([50, 100, 150]),
    r_thr=st.floats(0.5, 2.0),
    seed=st.integers(0, 1000),
)
def test_adacontrol_never_trains_below_l_or_above_u(L, extra, I, r_thr, seed):  # noqa: E741
    U = L + extra
    rng = np.random.default_rng(seed)
    table = {m: (rng.uniform(1, 60), rng.uniform(0.3, 10)) for m in range(200)}
    pop = population(P=8, E=40, seed=seed)
    trainer = FakeTrainer(table.__getitem__)
    for _ in range(3):
        rec = ac.AdaControl(L=L, U=U, I=I, r_thr=r_thr).run_generation(trainer, pop)
        budgets = [s.budget for s in rec.steps]
        assert budgets[0] == L
        assert all(L <= b <= U for b in budgets)
        assert all(b2 - b1 <= I for b1, b2 in itertools.pairwise(budgets))
        assert all(L <= b <= U for _, b in trainer.calls)


def test_evogym_rule_keeps_survivor_fitness_and_does_not_retrain():
    params, _ = crossing_population()
    pop = population(P=6, E=30)
    trainer = FakeTrainer(params)
    sched = ac.AdaControl(L=500, U=1500, I=500, survivor_rule="evogym")
    first = sched.run_generation(trainer, pop)
    kept = {m: first.fitness[m] for m in first.survivors}
    trainer.calls.clear()
    second = sched.run_generation(trainer, pop)
    trained = {m for members, _ in trainer.calls for m in members}
    assert not trained & set(kept)
    for m, f in kept.items():
        assert second.fitness[m] == f


def test_fitcontrol_extends_only_improving_bodies():
    params = lambda m: (50.0, 0.5) if m == 0 else (5.0, 20.0)  # noqa: E731
    pop = population(P=4, E=20)
    trainer = FakeTrainer(params)
    rec = ac.FitControl(delta=0.5, increment=100, min_budget=300, max_budget=1000).run_generation(
        trainer, pop
    )
    assert rec.budgets[0] == 1000  # slow learner keeps improving by > 0.5 per 100 iterations
    assert all(rec.budgets[m] == 300 for m in (1, 2, 3))  # saturated at once


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: ac.AdaControl(L=600, U=500), "L must be <= U"),
        (lambda: ac.AdaControl(I=0), "I must be >= 1"),
        (lambda: ac.AdaControl(r_thr=0), "r_thr must be > 0"),
        (lambda: ac.FixedSchedule(0), "C must be >= 1"),
        (lambda: ac.FixedSchedule(10, survivor_rule="keep"), "survivor_rule"),
        (lambda: ac.FitControl(delta=-1), "delta"),
    ],
)
def test_bad_parameters(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_protocols_are_satisfied():
    assert isinstance(population(), ac.Evolver)
    assert isinstance(FakeTrainer(lambda m: (1.0, 1.0)), ac.CurveTrainer)
