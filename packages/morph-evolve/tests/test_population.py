"""The GA: survival schedule, ask/tell protocol, lineage, no repeats, reproducibility."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import morph_evolve as me


def n_actuators(member):
    return float(np.isin(member.body, (3, 4)).sum())


def run(config, seed):
    pop = me.Population(config, seed=seed)
    while not pop.done:
        pop.tell([n_actuators(m) for m in pop.ask()])
    return pop


def test_schedule_matches_the_spec_examples():
    for E, expected in [(250, [14, 13, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 2]), (500, None)]:
        pop = me.Population(me.GAConfig(max_evaluations=E), seed=0)
        counts = []
        while not pop.done:
            asked = pop.ask()
            counts.append(pop.n_survivors)
            pop.tell(np.zeros(len(asked)))
        if expected:
            assert counts == expected
        else:
            assert len(counts) == 31
            assert counts[:4] == [15, 14, 14, 14]
            assert counts[-1] == 2
        assert pop.evaluations == E


@given(
    evals=st.integers(0, 999),
    start=st.floats(0.05, 1.0),
    minimum=st.integers(1, 25),
)
def test_survivor_count_stays_within_bounds_and_falls(evals, start, minimum):
    s = me.survivor_count(evals, 1000, 25, start, minimum)
    assert minimum <= s <= 25
    assert s >= me.survivor_count(evals + 1, 1000, 25, start, minimum)
    assert 0 <= me.survival_fraction(evals, 1000, start) <= start


def test_no_design_is_evaluated_twice_and_lineage_is_kept():
    pop = run(me.GAConfig(population_size=10, max_evaluations=120), seed=3)
    hashes = [m.hash for m in pop.history.values()]
    assert len(hashes) == len(set(hashes)) == 120
    for m in pop.history.values():
        if m.parent_id is not None:
            parent = pop.history[m.parent_id]
            assert parent.generation < m.generation
            assert m.id > parent.id
    chain = pop.lineage(max(pop.history))
    assert chain[-1].parent_id is None


def test_selection_improves_a_toy_fitness():
    pop = run(me.GAConfig(population_size=10, max_evaluations=150), seed=1)
    first = np.mean([pop.fitness[i] for i in range(10)])
    best = max(pop.fitness.values())
    assert best > first + 3
    assert best == pop.fitness[pop.members[0].id]  # survivors are kept best first


def test_seeded_runs_are_reproducible():
    a = run(me.GAConfig(population_size=8, max_evaluations=60), seed=42)
    b = run(me.GAConfig(population_size=8, max_evaluations=60), seed=42)
    assert [m.hash for m in a.history.values()] == [m.hash for m in b.history.values()]
    assert a.survivor_history == b.survivor_history


def test_survivors_keep_their_fitness_under_tell():
    pop = me.Population(me.GAConfig(population_size=6, max_evaluations=30), seed=0)
    assert len(pop.ask()) == 6
    pop.tell(np.arange(6.0))
    kept = {m.id: pop.fitness[m.id] for m in pop.members if m.id in pop.fitness}
    assert len(kept) == pop.survivor_history[-1].__len__()
    asked = pop.ask()
    assert all(m.id not in kept for m in asked)  # only the children are asked
    assert len(asked) == 6 - len(kept)
    pop.tell(np.full(len(asked), -1.0))
    assert all(pop.fitness[i] == v for i, v in kept.items())  # survivors were not re-scored


def test_tentative_selection_then_commit_with_updated_fitness():
    pop = me.Population(me.GAConfig(population_size=6, max_evaluations=30), seed=0)
    pop.ask()
    first = pop.select([5, 4, 3, 2, 1, 0])
    again = pop.select([0, 1, 2, 3, 4, 5])  # pure: can be repeated with new fitness
    assert first.tolist() != again.tolist()
    assert len(first) == pop.n_survivors
    pop.commit(again, [0, 1, 2, 3, 4, 5])
    assert [pop.fitness[m.id] for m in pop.members[: len(again)]] == sorted(
        [0.0, 1, 2, 3, 4, 5], reverse=True
    )[: len(again)]


def test_wrong_call_order_and_lengths():
    pop = me.Population(me.GAConfig(population_size=4, max_evaluations=8), seed=0)
    with pytest.raises(RuntimeError, match="before ask"):
        pop.tell([1, 2, 3, 4])
    pop.ask()
    with pytest.raises(RuntimeError, match="twice"):
        pop.ask()
    with pytest.raises(ValueError, match="4 entries, got shape"):
        pop.tell([1, 2, 3])
    with pytest.raises(ValueError, match="NaN"):
        pop.tell([1, 2, np.nan, 4])
    pop.tell([1, 2, 3, 4])
    while not pop.done:
        pop.tell(np.zeros(len(pop.ask())))
    with pytest.raises(RuntimeError, match="done"):
        pop.ask()
    with pytest.raises(ValueError, match="max_evaluations"):
        me.GAConfig(population_size=25, max_evaluations=10)
