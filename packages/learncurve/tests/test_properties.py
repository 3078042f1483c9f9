"""Hypothesis properties of the fitter (issue 2): recovery, noise tolerance, invariances."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import learncurve as lc

C_STAR = 3000.0

alphas = st.floats(0.05, 20.0)
amplitudes = st.floats(0.1, 100.0).flatmap(lambda a: st.sampled_from([a, -a]))
c_max = st.integers(10, 60).map(lambda k: 50.0 * k)  # every 50 iterations up to 500..3000
starts = st.sampled_from([0.0, 50.0])
seeds = st.integers(0, 2**32 - 1)


def grid(start, stop):
    return np.arange(start, stop + 1.0, 50.0)


@given(alpha=alphas, A=amplitudes, cmax=c_max, start=starts)
def test_noiseless_curves_are_recovered_to_1e6(alpha, A, cmax, start):
    c = grid(start, cmax)
    fit = lc.fit_curve(c, A * np.tanh(alpha * c / C_STAR))
    assert fit.identifiable
    assert fit.A == pytest.approx(A, rel=1e-6)
    assert fit.alpha == pytest.approx(alpha, rel=1e-6)


# Tolerance stated in the README: with Gaussian noise of 5 % of |A| and a window that shows the
# bend (alpha * C_max / C_star >= 2, the curve reaches 96 % of its ceiling), A is within 15 %
# and alpha within 40 % (measured over 4000 draws: worst 7.9 % and 26 %), and the truth lies
# within 6 standard errors of the estimate (worst 4.0).
@given(alpha=alphas, A=amplitudes, cmax=c_max, seed=seeds)
def test_noisy_curves_stay_within_the_stated_tolerance(alpha, A, cmax, seed):
    cmax = max(cmax, 2.0 * C_STAR / alpha)
    c = grid(50.0, cmax)
    rng = np.random.default_rng(seed)
    y = A * np.tanh(alpha * c / C_STAR) + rng.normal(0.0, 0.05 * abs(A), c.size)
    fit = lc.fit_curve(c, y)
    assert fit.A == pytest.approx(A, rel=0.15)
    assert fit.alpha == pytest.approx(alpha, rel=0.40)
    assert abs(fit.alpha - alpha) <= 6 * fit.alpha_se


def test_noisy_median_error_is_small():
    rng = np.random.default_rng(2024)
    errs = []
    for _ in range(300):
        alpha = np.exp(rng.uniform(np.log(0.5), np.log(20)))
        A = rng.uniform(0.1, 100)
        c = grid(50.0, max(3000.0, 2 * C_STAR / alpha))
        y = A * np.tanh(alpha * c / C_STAR) + rng.normal(0, 0.05 * A, c.size)
        fit = lc.fit_curve(c, y)
        errs.append((abs(fit.A / A - 1), abs(fit.alpha / alpha - 1)))
    med = np.median(errs, axis=0)
    assert med[0] < 0.02
    assert med[1] < 0.06


@given(
    alpha=alphas,
    A=amplitudes,
    cmax=c_max,
    m=st.integers(-20, 20),
    sign=st.sampled_from([1.0, -1.0]),
    seed=seeds,
)
def test_scaling_by_a_power_of_two_is_exact(alpha, A, cmax, m, sign, seed):
    # k = +-2^m scales every float exactly, so the whole search must scale exactly too,
    # including weakly identified curves whose alpha is set by rounding-level SSE differences.
    k = sign * 2.0**m
    c = grid(50.0, cmax)
    y = A * np.tanh(alpha * c / C_STAR) + np.random.default_rng(seed).normal(
        0, 0.05 * abs(A), c.size
    )
    base, scaled = lc.fit_curve(c, y), lc.fit_curve(c, k * y)
    assert scaled.alpha == base.alpha
    assert scaled.A == k * base.A
    assert scaled.status is base.status or {scaled.status, base.status} == {
        lc.FitStatus.OK,
        lc.FitStatus.DECLINING,
    }


@given(
    alpha=alphas,
    A=amplitudes,
    cmax=c_max,
    k=st.floats(1e-3, 1e3).flatmap(lambda v: st.sampled_from([v, -v])),
    seed=seeds,
)
def test_scaling_returns_scales_A_and_keeps_alpha(alpha, A, cmax, k, seed):
    # Any k: equal up to rounding where the fit is well conditioned (the bend is visible).
    c = grid(50.0, max(cmax, 2.0 * C_STAR / alpha))
    rng = np.random.default_rng(seed)
    y = A * np.tanh(alpha * c / C_STAR) + rng.normal(0.0, 0.05 * abs(A), c.size)
    base, scaled = lc.fit_curve(c, y), lc.fit_curve(c, k * y)
    assert scaled.alpha == pytest.approx(base.alpha, rel=1e-7)
    assert scaled.A == pytest.approx(k * base.A, rel=1e-7)
    assert scaled.rmse == pytest.approx(abs(k) * base.rmse, rel=1e-6)


@given(alpha=alphas, A=amplitudes, cmax=c_max, seed=seeds)
def test_fit_is_invariant_to_point_order(alpha, A, cmax, seed):
    # Reordering changes summation order only, so the fit agrees to rounding wherever the
    # data determine it; we check it where the bend is visible (well-conditioned fits).
    c = grid(0.0, max(cmax, 2.0 * C_STAR / alpha))
    rng = np.random.default_rng(seed)
    y = A * np.tanh(alpha * c / C_STAR) + rng.normal(0.0, 0.05 * abs(A), c.size)
    perm = rng.permutation(c.size)
    a, b = lc.fit_curve(c, y), lc.fit_curve(c[perm], y[perm])
    assert a.status is b.status
    assert b.alpha == pytest.approx(a.alpha, rel=1e-7)
    assert b.A == pytest.approx(a.A, rel=1e-7)


@given(
    curves=st.lists(
        st.tuples(alphas, amplitudes, st.integers(0, 30), seeds), min_size=1, max_size=8
    )
)
def test_batched_fit_equals_one_by_one(curves):
    its, rets = [], []
    for alpha, A, n, seed in curves:
        c = 50.0 * np.arange(1, n + 1)
        rng = np.random.default_rng(seed)
        its.append(c)
        rets.append(A * np.tanh(alpha * c / C_STAR) + rng.normal(0, 0.05 * abs(A), n))
    batch = lc.fit_curves(its, rets)
    for i, (c, y) in enumerate(zip(its, rets, strict=True)):
        one = lc.fit_curve(c, y)
        assert batch[i].status is one.status
        np.testing.assert_allclose([batch[i].A, batch[i].alpha], [one.A, one.alpha], rtol=1e-12)


@given(
    y=st.lists(st.floats(-1e6, 1e6), min_size=0, max_size=40),
    step=st.floats(1.0, 200.0),
)
def test_never_returns_nan_without_saying_so(y, step):
    c = step * np.arange(len(y))
    fit = lc.fit_curve(c, y)
    if fit.status in (
        lc.FitStatus.OK,
        lc.FitStatus.DECLINING,
        lc.FitStatus.LINEAR,
        lc.FitStatus.SATURATED,
    ):
        assert np.isfinite([fit.A, fit.alpha, fit.rmse]).all()
        assert fit.alpha > 0
    elif fit.status is lc.FitStatus.FLAT:
        assert fit.A == 0.0
        assert np.isnan(fit.alpha)
    else:
        assert fit.status is lc.FitStatus.INSUFFICIENT
