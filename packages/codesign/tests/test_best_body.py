"""One rule for "the best body" (store.best_body), used by run, show, study show and render:
the highest fitness, ties to the lowest id, no fitness (None, NaN) never best."""

import math

from hypothesis import given
from hypothesis import strategies as st

from codesign.store import best_body, best_evaluation


def test_the_highest_fitness_wins_and_ties_go_to_the_lowest_id():
    assert best_body({4: 1.0, 2: 3.0, 9: 3.0, 1: -2.0}) == (2, 3.0)
    assert best_body({7: None, 3: math.nan, 5: -1.0}) == (5, -1.0)
    assert best_body({7: None, 3: math.nan}) is None
    assert best_body({}) is None


def test_the_best_evaluation_is_the_highest_fitness_over_every_generation():
    rows = [
        {"generation": 0, "body_id": 3, "fitness": 2.0},
        {"generation": 0, "body_id": 1, "fitness": 1.0},
        {"generation": 1, "body_id": 3, "fitness": 1.5},  # a survivor, lower this time
        {"generation": 1, "body_id": 8, "fitness": 2.0},
        {"generation": 1, "body_id": 9, "fitness": None},
    ]
    assert best_evaluation(rows) == rows[0]  # 2.0 twice: body 3 before body 8
    assert best_evaluation([]) is None


@given(st.dictionaries(st.integers(0, 50), st.floats(-10, 10) | st.none(), max_size=12))
def test_no_body_beats_the_best(fitness):
    best = best_body(fitness)
    scored = {b: f for b, f in fitness.items() if f is not None}
    if best is None:
        assert not scored
        return
    body, value = best
    assert fitness[body] == value
    assert all(f < value or (f == value and b >= body) for b, f in scored.items())
