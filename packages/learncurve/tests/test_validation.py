"""Bad input raises ValueError naming the argument and the value."""

import numpy as np
import pytest

import learncurve as lc


@pytest.mark.parametrize(
    ("iterations", "returns", "match"),
    [
        ([0, 50, 100], [1.0, 2.0], r"same length, got 3 and 2"),
        ([0, 50, np.nan], [1.0, 2.0, 3.0], r"iterations must be finite, got nan at position 2"),
        ([0, 50, 100], [1.0, np.inf, 3.0], r"returns must be finite, got inf at position 1"),
        ([0, -50, 100], [1.0, 2.0, 3.0], r"iterations must be >= 0, got -50.0 at position 1"),
        ([[0, 50]], [[1.0, 2.0]], r"iterations must be 1-D, got an array of shape \(1, 2\)"),
        (["a", "b"], [1.0, 2.0], r"iterations must be a 1-D sequence of numbers"),
    ],
)
def test_bad_curves(iterations, returns, match):
    with pytest.raises(ValueError, match=match):
        lc.fit_curve(iterations, returns)


@pytest.mark.parametrize("c_star", [0.0, -3000.0, np.nan, np.inf, "x"])
def test_bad_c_star(c_star):
    with pytest.raises(ValueError, match="c_star"):
        lc.fit_curve([50, 100], [1.0, 2.0], c_star=c_star)


@pytest.mark.parametrize("bounds", [(0.0, 1.0), (2.0, 1.0), (1.0, np.inf), (1.0,)])
def test_bad_alpha_bounds(bounds):
    with pytest.raises(ValueError, match="alpha_bounds"):
        lc.fit_curve([50, 100], [1.0, 2.0], alpha_bounds=bounds)


def test_batch_errors_name_the_curve():
    with pytest.raises(ValueError, match=r"returns\[1\] must be finite"):
        lc.fit_curves([[50, 100], [50, 100]], [[1.0, 2.0], [1.0, np.nan]])
    with pytest.raises(ValueError, match=r"same number of curves, got 1 and 2"):
        lc.fit_curves([[50, 100]], [[1.0, 2.0], [1.0, 3.0]])
    with pytest.raises(ValueError, match=r"iterations\[0\] and returns\[0\] must have the same"):
        lc.fit_curves([50, 100, 150], [[1.0, 2.0]])
    with pytest.raises(ValueError, match="use fit_curve for one"):
        lc.fit_curves([50, 100], np.array([1.0, 2.0]))
