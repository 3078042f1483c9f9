"""The gradient-descent fit (the paper's estimator): seeded, batched, and where alpha is
identifiable equal to the exact fit (issue 32)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import learncurve as lc

C_STAR = 3000.0
alphas = st.floats(0.05, 20.0)
amplitudes = st.floats(0.1, 100.0).flatmap(lambda a: st.sampled_from([a, -a]))
spacings = st.sampled_from([25.0, 50.0, 100.0])
seeds = st.integers(0, 2**32 - 1)


def bent_grid(alpha, spacing, extra):
    """Points from 0 to a C_max at which the curve has bent (alpha * C_max / C_star >= 2)."""
    cmax = max(500.0, 2.0 * C_STAR / alpha) + extra * spacing
    return np.arange(0.0, cmax + 1.0, spacing)


# Each example runs 2000 Adam steps (~0.1 s): 30 examples keep the file under a minute.
@settings(max_examples=30)
@given(alpha=alphas, A=amplitudes, spacing=spacings, extra=st.integers(0, 20), seed=seeds)
def test_noiseless_identifiable_curves_give_the_true_values(alpha, A, spacing, extra, seed):
    c = bent_grid(alpha, spacing, extra)
    fit = lc.fit_curve_descent(c, A * np.tanh(alpha * c / C_STAR), seed=seed)
    assert fit.identifiable
    assert fit.alpha == pytest.approx(alpha, rel=0.01)
    assert fit.A == pytest.approx(A, rel=0.01)


@settings(max_examples=30)
@given(
    alpha=alphas,
    A=amplitudes,
    spacing=spacings,
    extra=st.integers(0, 20),
    noise=st.floats(0.0, 0.1),
    seed=seeds,
)
def test_noisy_identifiable_curves_agree_with_the_exact_fit(alpha, A, spacing, extra, noise, seed):
    c = bent_grid(alpha, spacing, extra)
    rng = np.random.default_rng(seed)
    y = A * np.tanh(alpha * c / C_STAR) + rng.normal(0.0, noise * abs(A), c.size)
    exact = lc.fit_curve(c, y)
    if not exact.identifiable:  # noise can hide the bend; then there is nothing to agree on
        return
    fit = lc.fit_curve_descent(c, y, seed=seed)
    assert fit.status is exact.status
    assert fit.alpha == pytest.approx(exact.alpha, rel=0.01)
    assert fit.A == pytest.approx(exact.A, rel=0.01)


@given(
    slope=st.floats(-0.05, 0.05),
    level=st.floats(-50.0, 50.0),
    n=st.integers(2, 12),
    seed=seeds,
    init_scale=st.floats(0.1, 5.0),
    steps=st.integers(0, 300),
)
def test_unidentifiable_curves_give_finite_values(slope, level, n, seed, init_scale, steps):
    """Lines that have not bent, plateaus, falling and all-zero curves: never NaN."""
    c = np.arange(1, n + 1) * 50.0
    settings = lc.DescentSettings(steps=steps, init_scale=init_scale)
    for y in (slope * c, np.full(n, level), level - slope * c, np.zeros(n)):
        fit = lc.fit_curve_descent(c, y, seed=seed, settings=settings)
        assert np.isfinite([fit.A, fit.alpha, fit.rmse]).all()
        assert fit.alpha > 0


def test_same_seed_same_fit_bit_for_bit_and_other_seeds_differ_on_a_valley():
    c = np.arange(0.0, 501.0, 50.0)
    y = 0.01 * c  # linear: alpha is not determined, so the start decides where it stops
    short = lc.DescentSettings(steps=200)
    one = lc.fit_curve_descent(c, y, seed=7, settings=short)
    assert lc.fit_curve_descent(c, y, seed=7, settings=short) == one
    others = {lc.fit_curve_descent(c, y, seed=s, settings=short).alpha for s in range(8)}
    assert len(others) == 8
    assert one.status is lc.FitStatus.LINEAR


def test_batch_equals_one_by_one_for_ragged_curves():
    rng = np.random.default_rng(3)
    curves = []
    for n in (2, 5, 11, 11, 40, 1, 0):
        c = np.arange(n) * 50.0
        curves.append((c, rng.normal(size=n).cumsum()))
    curves.append((np.arange(1, 8) * 50.0, np.zeros(7)))
    seeds_ = list(range(100, 100 + len(curves)))
    fits = lc.fit_curves_descent([c for c, _ in curves], [y for _, y in curves], seeds=seeds_)
    for i, (c, y) in enumerate(curves):
        alone = lc.fit_curve_descent(c, y, seed=seeds_[i])
        assert fits[i].status is alone.status
        np.testing.assert_array_equal(
            [fits[i].A, fits[i].alpha, fits[i].rmse], [alone.A, alone.alpha, alone.rmse]
        )


def test_status_is_the_data_s_and_insufficient_curves_stay_nan():
    fits = lc.fit_curves_descent(
        [[0.0, 50.0], [50.0, 100.0, 150.0], [50.0, 100.0]],
        [[0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 1.0]],
        seeds=[0, 1, 2],
    )
    assert [f.status for f in fits] == [
        lc.FitStatus.INSUFFICIENT,
        lc.FitStatus.FLAT,
        lc.FitStatus.SATURATED,
    ]
    assert np.isnan(fits[0].alpha)
    assert np.isnan(fits[0].A)
    assert np.isfinite(fits[1].alpha)
    assert np.isfinite(fits[2].alpha)


def test_zero_steps_returns_the_random_start():
    c = np.arange(0.0, 501.0, 50.0)
    y = 8.0 * np.tanh(c / 300.0)
    fit = lc.fit_curve_descent(c, y, seed=5, settings=lc.DescentSettings(steps=0, init_scale=2.0))
    u, v = np.random.default_rng(5).normal(0.0, 2.0, 2)
    assert fit.alpha == np.exp(u)
    assert fit.A == v * np.abs(y).max()  # A is drawn in units of the curve's largest |return|


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"steps": -1}, "steps must be an integer >= 0"),
        ({"steps": 2.5}, "steps must be an integer >= 0"),
        ({"learning_rate": 0.0}, "learning_rate must be a finite number > 0"),
        ({"init_scale": float("nan")}, "init_scale must be a finite number > 0"),
        ({"beta1": 1.0}, r"beta1 must be in \[0, 1\)"),
    ],
)
def test_bad_settings_name_the_setting(kwargs, message):
    with pytest.raises(ValueError, match=message):
        lc.DescentSettings(**kwargs)


def test_bad_seeds_are_refused_with_one_line():
    with pytest.raises(ValueError, match="one entry per curve: 2 curves, 1 seeds"):
        lc.fit_curves_descent([[50.0, 100.0]] * 2, [[1.0, 2.0]] * 2, seeds=[0])
    with pytest.raises(ValueError, match=r"seeds\[0\] must be an integer >= 0, got -1"):
        lc.fit_curve_descent([50.0, 100.0], [1.0, 2.0], seed=-1)
    with pytest.raises(ValueError, match=r"returns must be finite"):
        lc.fit_curve_descent([50.0, 100.0], [1.0, float("nan")], seed=0)


_SCRIPT = """
import json, numpy as np, learncurve as lc
rng = np.random.default_rng(0)
c = np.arange(0.0, 501.0, 50.0)
ys = [rng.normal(size=c.size).cumsum() for _ in range(25)]
fits = lc.fit_curves_descent([c] * 25, ys, seeds=list(range(25)))
print(json.dumps([float(a).hex() for a in fits.alpha] + [float(a).hex() for a in fits.A]))
"""


def test_result_does_not_depend_on_the_thread_count():
    outputs = []
    for threads in ("1", "2"):
        env = dict(os.environ, OMP_NUM_THREADS=threads, OPENBLAS_NUM_THREADS=threads,
                   MKL_NUM_THREADS=threads)  # fmt: skip
        out = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True,
                             text=True, check=True)  # fmt: skip
        outputs.append(json.loads(out.stdout))
    assert outputs[0] == outputs[1]
