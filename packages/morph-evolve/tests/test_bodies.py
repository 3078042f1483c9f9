"""Sampling, mutation, validity and hashing (physics §8.1-8.2), with hypothesis properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import morph_evolve as me

seeds = st.integers(0, 2**32 - 1)
shapes = st.tuples(st.integers(1, 6), st.integers(1, 6))
grids = shapes.flatmap(lambda s: arrays(np.int64, s, elements=st.integers(0, 4)))


def assert_valid(body, shape):
    assert body.shape == shape
    assert body.dtype == np.int64
    assert set(np.unique(body)) <= {0, 1, 2, 3, 4}
    assert me.is_connected(body)
    assert me.has_actuator(body)


@given(seed=seeds, shape=shapes)
def test_sampled_bodies_are_valid(seed, shape):
    assert_valid(me.sample_body(shape, np.random.default_rng(seed)), shape)


@settings(max_examples=50)
@given(seed=seeds, rate=st.floats(0.01, 1.0), attempts=st.integers(1, 60))
def test_mutated_bodies_are_valid_or_none(seed, rate, attempts):
    rng = np.random.default_rng(seed)
    parent = me.sample_body((5, 5), rng)
    child = me.mutate(parent, rng, rate, attempts)
    if child is not None:
        assert_valid(child, (5, 5))


@given(seed=seeds)
def test_mutation_with_rate_zero_returns_the_parent_unchanged(seed):
    rng = np.random.default_rng(seed)
    parent = me.sample_body((5, 5), rng)
    child = me.mutate(parent, rng, rate=0.0)
    np.testing.assert_array_equal(child, parent)
    assert child is not parent


def test_mutation_gives_up_after_its_attempts():
    # a single actuator cell redrawn with certainty is never valid with probability 2/7 per
    # attempt; with one attempt and a forced failure pattern we must see None sometimes
    rng = np.random.default_rng(0)
    outcomes = [me.mutate(np.array([[3]]), rng, rate=1.0, attempts=1) for _ in range(200)]
    assert any(o is None for o in outcomes)
    assert all(o is None or me.is_valid_body(o) for o in outcomes)


def test_sampling_weights_are_evogyms():
    rng = np.random.default_rng(1)
    draws = np.concatenate([me.sample_body((5, 5), rng).ravel() for _ in range(2000)])
    freq = np.bincount(draws, minlength=5) / draws.size
    # validity filtering shifts the raw 3/7, 1/7 ... a little toward non-empty cells
    assert 0.30 < freq[0] < 3 / 7 + 0.01
    assert np.allclose(freq[1:], freq[1:].mean(), atol=0.02)


@given(a=grids, b=grids)
def test_body_hash_is_equal_iff_grids_are_equal(a, b):
    same = a.shape == b.shape and np.array_equal(a, b)
    assert (me.body_hash(a) == me.body_hash(b)) == same


def test_body_hash_is_stable():
    body = np.array(
        [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
    )
    assert me.body_hash(body) == "5x5:3300103012410320443403421"


@pytest.mark.parametrize(
    ("body", "connected"),
    [
        (np.zeros((3, 3), dtype=int), False),
        (np.array([[3, 0, 3]]), False),
        (np.array([[3, 0], [0, 3]]), False),  # corner contact does not connect
        (np.array([[3, 1], [0, 2]]), True),
    ],
)
def test_connectivity(body, connected):
    assert me.is_connected(body) is connected


def test_bad_bodies_raise():
    with pytest.raises(ValueError, match="unknown material 5 at row 0, column 1"):
        me.is_connected(np.array([[1, 5]]))
    with pytest.raises(ValueError, match="2-D"):
        me.body_hash(np.array([1, 2]))
    with pytest.raises(ValueError, match="rate"):
        me.mutate(np.array([[3]]), np.random.default_rng(0), rate=2.0)
