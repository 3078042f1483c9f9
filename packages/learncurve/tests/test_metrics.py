"""predict, convergence_iteration, mi_ratio and identifiable_alpha_bounds."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import learncurve as lc


def test_predict_reproduces_the_model():
    c = np.arange(50.0, 1001.0, 50.0)
    fit = lc.fit_curve(c, 12.0 * np.tanh(3.0 * c / 3000.0))
    np.testing.assert_allclose(
        lc.predict(fit, [0.0, 500.0, 1e5]), [0.0, 12 * np.tanh(0.5), 12.0], rtol=1e-9, atol=1e-12
    )
    assert lc.predict(fit, 250.0).shape == (1,)


def test_predict_flat_and_insufficient():
    c = np.arange(50.0, 501.0, 50.0)
    np.testing.assert_array_equal(lc.predict(lc.fit_curve(c, 0 * c), [10.0, 20.0]), [0.0, 0.0])
    with pytest.raises(ValueError, match="insufficient"):
        lc.predict(lc.fit_curve([50.0], [1.0]), [10.0])
    with pytest.raises(ValueError, match="iterations must be >= 0"):
        lc.predict(lc.fit_curve(c, c), [-1.0])


def test_convergence_iteration_is_first_within_tolerance_of_peak():
    it = [300, 0, 100, 200, 400]  # unsorted on purpose
    ret = [9.6, 0.0, 5.0, 9.4, 10.0]
    assert lc.convergence_iteration(it, ret) == 300.0  # 9.6 >= 10 - 0.5; 9.4 is not
    assert lc.convergence_iteration(it, ret, tol=0.1) == 200.0
    assert lc.convergence_iteration(it, ret, tol=0.0) == 400.0


def test_convergence_iteration_with_negative_peak():
    assert lc.convergence_iteration([0, 50, 100], [-10.0, -2.05, -2.0]) == 50.0


def test_convergence_iteration_errors():
    with pytest.raises(ValueError, match="empty"):
        lc.convergence_iteration([], [])
    with pytest.raises(ValueError, match="tol"):
        lc.convergence_iteration([0], [1.0], tol=2.0)


def test_mi_ratio():
    assert lc.mi_ratio([2.0, 4.0], [1.0, 2.0, 3.0, 4.0, 5.0]) == pytest.approx(1.0)
    assert lc.mi_ratio([6.0], [1.0, 2.0]) == pytest.approx(4.0)
    with pytest.raises(ValueError, match="alpha_survivors is empty"):
        lc.mi_ratio([], [1.0])
    with pytest.raises(ValueError, match="alpha_population is empty"):
        lc.mi_ratio([1.0], [])
    with pytest.raises(ValueError, match="alpha_population must be finite"):
        lc.mi_ratio([1.0], [np.nan])
    with pytest.raises(ValueError, match="must be > 0"):
        lc.mi_ratio([1.0], [0.0])


@given(
    c_star=st.floats(10.0, 1e4),
    first=st.floats(1.0, 100.0),
    span=st.floats(1.0, 50.0),
    tol=st.floats(0.01, 0.3),
)
def test_identifiable_bounds_mark_where_a_curve_looks_linear_or_like_a_step(
    c_star, first, span, tol
):
    """At ``lo`` the curve is ``tol`` short of its tangent at the last point; at ``hi`` it is
    ``tol`` short of its plateau at the first point."""
    iterations = [0.0, first, first * (1 + span / 2), first * (1 + span)]
    lo, hi = lc.identifiable_alpha_bounds(iterations, c_star, tol=tol)
    x_last = lo * iterations[-1] / c_star
    assert np.tanh(x_last) / x_last == pytest.approx(1 - tol, rel=1e-9)
    assert np.tanh(hi * first / c_star) == pytest.approx(1 - tol, rel=1e-9)
    assert 0 < lo < hi


def test_identifiable_bounds_reject_bad_input():
    with pytest.raises(ValueError, match="positive iteration"):
        lc.identifiable_alpha_bounds([0.0], 3000.0)
    with pytest.raises(ValueError, match="tol"):
        lc.identifiable_alpha_bounds([50.0, 100.0], 3000.0, tol=0.7)
    with pytest.raises(ValueError, match="c_star"):
        lc.identifiable_alpha_bounds([50.0, 100.0], -1.0)


def test_geometric_mi_ratio_is_the_ratio_of_geometric_means():
    surv, pop = [2.0, 8.0], [1.0, 2.0, 8.0, 4.0]
    assert lc.mi_ratio(surv, pop, mean="geometric") == pytest.approx(4.0 / 8.0**0.5)
    with pytest.raises(ValueError, match="mean must be"):
        lc.mi_ratio(surv, pop, mean="median")
    with pytest.raises(ValueError, match="alphas > 0"):
        lc.mi_ratio([0.0], pop, mean="geometric")
