"""Examples, statuses and global optimality of the curve fitter."""

import numpy as np
import pytest

import learncurve as lc

C_STAR = 3000.0
GRID = np.arange(50.0, 1001.0, 50.0)


def curve(A, alpha, c=GRID, c_star=C_STAR):
    return A * np.tanh(alpha * c / c_star)


def sse(A, alpha, c, y, c_star=C_STAR):
    return float(np.sum((y - A * np.tanh(alpha * c / c_star)) ** 2))


def profiled_sse_on_grid(c, y, alphas, c_star=C_STAR):
    """Brute force: the best SSE over a dense alpha grid with the exact optimal A at each."""
    g = np.tanh(alphas[:, None] * c[None, :] / c_star)
    amp = (g @ y) / np.einsum("kn,kn->k", g, g)
    r = y[None, :] - amp[:, None] * g
    return np.einsum("kn,kn->k", r, r)


def test_recovers_a_clean_curve():
    fit = lc.fit_curve(GRID, curve(40.0, 2.5))
    assert fit.status is lc.FitStatus.OK
    assert fit.identifiable
    assert fit.A == pytest.approx(40.0, rel=1e-10)
    assert fit.alpha == pytest.approx(2.5, rel=1e-10)
    assert fit.rmse < 1e-10
    assert fit.n_points == GRID.size
    assert fit.c_star == C_STAR
    assert fit.slope == pytest.approx(40.0 * 2.5 / C_STAR, rel=1e-10)


def test_c_star_scales_alpha():
    fit = lc.fit_curve(GRID, curve(7.0, 3.0, c_star=1000.0), c_star=1000.0)
    assert fit.alpha == pytest.approx(3.0, rel=1e-9)
    assert lc.fit_curve(GRID, curve(7.0, 3.0, c_star=1000.0)).alpha == pytest.approx(9.0, rel=1e-9)


@pytest.mark.parametrize("seed", range(40))
def test_result_is_the_global_minimum_against_a_dense_grid(seed):
    rng = np.random.default_rng(seed)
    c = np.sort(rng.choice(np.arange(0.0, 3001.0, 10.0), size=rng.integers(3, 60), replace=False))
    A = rng.uniform(-50, 50)
    alpha = np.exp(rng.uniform(np.log(0.01), np.log(50)))
    y = A * np.tanh(alpha * c / C_STAR) + rng.normal(0, rng.uniform(0.01, 1.0) * abs(A), c.size)
    fit = lc.fit_curve(c, y)
    dense = np.exp(np.linspace(np.log(1e-3), np.log(1e3), 200_001))
    best_dense = profiled_sse_on_grid(c, y, dense).min()
    ours = sse(fit.A, fit.alpha, c, y)
    assert ours <= best_dense * (1 + 1e-12) + 1e-300
    assert fit.rmse == pytest.approx(np.sqrt(ours / c.size), rel=1e-9)


def test_optimal_A_is_closed_form_for_the_returned_alpha():
    rng = np.random.default_rng(3)
    y = curve(10.0, 4.0) + rng.normal(0, 0.5, GRID.size)
    fit = lc.fit_curve(GRID, y)
    g = np.tanh(fit.alpha * GRID / C_STAR)
    assert fit.A == pytest.approx(g @ y / (g @ g), rel=1e-12)


def test_linear_curve_is_flagged_and_keeps_the_slope():
    fit = lc.fit_curve(GRID, 0.01 * GRID)  # a straight line: no saturation visible
    assert fit.status is lc.FitStatus.LINEAR
    assert not fit.identifiable
    assert fit.alpha == pytest.approx(lc.DEFAULT_ALPHA_BOUNDS[0], rel=1e-6)
    assert fit.slope == pytest.approx(0.01, rel=1e-6)


def test_constant_curve_is_saturated_with_A_the_plateau():
    fit = lc.fit_curve(GRID, np.full(GRID.size, 2.0))
    assert fit.status is lc.FitStatus.SATURATED
    assert fit.A == pytest.approx(2.0, rel=1e-12)
    assert np.isfinite(fit.alpha)


def test_negative_curve_is_declining_with_negative_A():
    fit = lc.fit_curve(GRID, curve(-3.0, 5.0))
    assert fit.status is lc.FitStatus.DECLINING
    assert fit.A == pytest.approx(-3.0, rel=1e-9)
    assert fit.alpha == pytest.approx(5.0, rel=1e-9)


def test_all_zero_curve_is_flat():
    fit = lc.fit_curve(GRID, np.zeros(GRID.size))
    assert fit.status is lc.FitStatus.FLAT
    assert fit.A == 0.0
    assert np.isnan(fit.alpha)
    assert fit.rmse == 0.0


@pytest.mark.parametrize(
    ("iterations", "returns"),
    [([], []), ([100.0], [3.0]), ([0.0, 100.0], [1.0, 3.0]), ([50.0, 50.0, 0.0], [1.0, 2.0, 0.0])],
)
def test_fewer_than_two_distinct_positive_iterations_is_insufficient(iterations, returns):
    fit = lc.fit_curve(iterations, returns)
    assert fit.status is lc.FitStatus.INSUFFICIENT
    assert np.isnan(fit.A)
    assert np.isnan(fit.alpha)
    assert fit.n_points == len(iterations)


def test_alpha_bounds_are_respected():
    fit = lc.fit_curve(GRID, curve(5.0, 50.0), alpha_bounds=(0.1, 10.0))
    assert fit.status is lc.FitStatus.SATURATED
    assert fit.alpha == pytest.approx(10.0, rel=1e-8)


def test_repeated_iterations_fit_like_their_mean_level():
    y = curve(10.0, 3.0)
    rng = np.random.default_rng(0)
    noise = rng.normal(0, 0.3, GRID.size)
    fit_dup = lc.fit_curve(np.r_[GRID, GRID], np.r_[y + noise, y - noise])
    fit_mean = lc.fit_curve(GRID, y)
    assert fit_dup.A == pytest.approx(fit_mean.A, rel=1e-8)
    assert fit_dup.alpha == pytest.approx(fit_mean.alpha, rel=1e-8)


def test_standard_errors_are_small_for_clean_and_infinite_without_dof():
    assert lc.fit_curve(GRID, curve(40.0, 2.5)).alpha_se < 1e-8
    two = lc.fit_curve([100.0, 200.0], [1.0, 1.5])
    assert two.alpha_se == np.inf
    assert two.A_se == np.inf


def test_batch_equals_single_fits_for_ragged_curves():
    rng = np.random.default_rng(7)
    its, rets = [], []
    for n in [3, 10, 25, 40, 1, 0, 17]:
        c = np.arange(1, n + 1) * 50.0
        its.append(c)
        rets.append(
            rng.normal(0, 1) * 20 * np.tanh(rng.uniform(0.5, 8) * c / 3000) + rng.normal(0, 1, n)
        )
    rets.append(np.zeros(5))
    its.append(np.arange(5) * 50.0)
    fits = lc.fit_curves(its, rets)
    assert len(fits) == len(its)
    for i, (c, y) in enumerate(zip(its, rets, strict=True)):
        single = lc.fit_curve(c, y)
        batch = fits[i]
        assert batch.status is single.status
        for name in ("A", "alpha", "rmse", "A_se", "alpha_se"):
            np.testing.assert_allclose(getattr(batch, name), getattr(single, name), rtol=1e-12)
    assert list(fits.identifiable) == [f.identifiable for f in fits]


def test_batch_accepts_a_shared_grid_and_a_2d_array():
    Y = np.stack([curve(10.0, a) for a in (1.0, 2.0, 4.0)])
    shared = lc.fit_curves(GRID, Y)
    stacked = lc.fit_curves(np.tile(GRID, (3, 1)), Y)
    np.testing.assert_allclose(shared.alpha, [1.0, 2.0, 4.0], rtol=1e-9)
    np.testing.assert_array_equal(shared.alpha, stacked.alpha)
    assert lc.fit_curves([], []).A.shape == (0,)
