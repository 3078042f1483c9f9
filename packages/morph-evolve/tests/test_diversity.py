"""Edit distance is a metric; diversity and high performers by hand."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import morph_evolve as me

grids = arrays(np.int64, (5, 5), elements=st.integers(0, 4))


@given(a=grids, b=grids, c=grids)
def test_edit_distance_is_a_metric(a, b, c):
    d = me.edit_distance
    assert (d(a, b) == 0) == np.array_equal(a, b)
    assert d(a, b) == d(b, a)
    assert d(a, c) <= d(a, b) + d(b, c)


def test_diversity_by_hand():
    a = np.zeros((2, 2), dtype=int)
    b = a.copy()
    b[0, 0] = 3
    c = np.full((2, 2), 3)
    # pairs: (a, b) = 1, (a, c) = 4, (b, c) = 3 -> mean 8 / 3
    assert me.diversity([a, b, c]) == pytest.approx(8 / 3)
    with pytest.raises(ValueError, match="at least 2"):
        me.diversity([a])


def test_bbox_alignment_ignores_translation():
    a = np.zeros((5, 5), dtype=int)
    a[3:, :2] = 3
    b = np.zeros((5, 5), dtype=int)
    b[3:, 2:4] = 3
    assert me.edit_distance(a, b) == 8
    assert me.edit_distance(a, b, align="bbox") == 0
    with pytest.raises(ValueError, match="same shape"):
        me.edit_distance(a, a[:3])


def test_high_performers():
    bodies = [np.full((1, 1), i % 5) for i in range(40)]
    scores = np.arange(40.0)
    top = me.high_performers(bodies, scores, 0.05)
    assert len(top) == 2  # ceil(0.05 * 40)
    assert [int(t[0, 0]) for t in top] == [39 % 5, 38 % 5]
    assert len(me.high_performers(bodies[:3], scores[:3], 0.05)) == 1
    with pytest.raises(ValueError, match="one entry per body"):
        me.high_performers(bodies, scores[:3])
