"""Curve-derived quantities used by the paper: predictions, convergence iteration, MI ratio,
and the range of alpha a curve's evaluation points can identify."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from learncurve._fit import CurveFit, FitStatus
from learncurve._validate import as_curve, as_vector, check_c_star


def predict(fit: CurveFit, iterations: ArrayLike) -> np.ndarray:
    """Evaluate the fitted curve ``A * tanh(alpha * C / C_star)`` at ``iterations``.

    LINEAR and SATURATED fits predict well inside the observed range only.

    Raises:
        ValueError: the fit determined no curve (status FLAT predicts 0; INSUFFICIENT raises),
            or ``iterations`` is not a finite non-negative 1-D sequence.
    """
    c = np.atleast_1d(as_vector(np.atleast_1d(np.asarray(iterations, dtype=float)), "iterations"))
    if (c < 0).any():
        raise ValueError(f"iterations must be >= 0, got {float(c[c < 0][0])!r}")
    if fit.status is FitStatus.FLAT:
        return np.zeros_like(c)
    if fit.status is FitStatus.INSUFFICIENT:
        raise ValueError(
            "cannot predict from a fit with status 'insufficient' (A and alpha are NaN)"
        )
    return fit.A * np.tanh(fit.alpha * c / fit.c_star)


def convergence_iteration(iterations: ArrayLike, returns: ArrayLike, tol: float = 0.05) -> float:
    """First iteration whose return is within ``tol`` (relative) of the curve's peak.

    "Within 5 % of the peak" means ``return >= peak - tol * |peak|`` (paper, Table 1); points
    are taken in iteration order, so the input need not be sorted.

    Raises:
        ValueError: empty curve, ``tol`` outside [0, 1], or invalid curve values.
    """
    it, ret = as_curve(iterations, returns)
    if it.size == 0:
        raise ValueError("convergence_iteration needs at least one point, got an empty curve")
    if not 0.0 <= float(tol) <= 1.0:
        raise ValueError(f"tol must be in [0, 1], got {tol!r}")
    order = np.argsort(it, kind="stable")
    it, ret = it[order], ret[order]
    peak = ret.max()
    reached = ret >= peak - float(tol) * abs(peak)
    return float(it[np.argmax(reached)])


def mi_ratio(
    alpha_survivors: ArrayLike, alpha_population: ArrayLike, mean: str = "arithmetic"
) -> float:
    """AdaControl's statistic ``r = mean(alpha of survivors) / mean(alpha of population)``.

    ``mean="arithmetic"`` is the paper's; ``"geometric"`` (``exp`` of the mean of
    ``log alpha``) bounds what one member can do to ``r`` when alphas are censored at the
    ends of an identifiable range (see :func:`identifiable_alpha_bounds`).

    Raises:
        ValueError: an empty or non-finite input, a population mean that is not > 0, or a
            non-positive alpha with the geometric mean.
    """
    surv = as_vector(np.atleast_1d(np.asarray(alpha_survivors, dtype=float)), "alpha_survivors")
    pop = as_vector(np.atleast_1d(np.asarray(alpha_population, dtype=float)), "alpha_population")
    if surv.size == 0:
        raise ValueError("alpha_survivors is empty: the ratio needs at least one survivor")
    if pop.size == 0:
        raise ValueError("alpha_population is empty: the ratio needs at least one member")
    if mean == "geometric":
        if (surv <= 0).any() or (pop <= 0).any():
            raise ValueError("the geometric mean needs alphas > 0")
        return math.exp(float(np.log(surv).mean()) - float(np.log(pop).mean()))
    if mean != "arithmetic":
        raise ValueError(f"mean must be 'arithmetic' or 'geometric', got {mean!r}")
    mean_pop = float(pop.mean())
    if mean_pop <= 0.0:
        raise ValueError(f"mean of alpha_population must be > 0, got {mean_pop!r}")
    return float(surv.mean()) / mean_pop


def _linear_limit(tol: float) -> float:
    """The x below which ``tanh(x)`` is within ``tol`` (relative) of its tangent ``x``
    (bisection: ``tanh(x) / x`` falls monotonically from 1)."""
    lo, hi = 1e-9, 20.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if math.tanh(mid) / mid > 1.0 - tol:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi)


def identifiable_alpha_bounds(
    iterations: ArrayLike, c_star: float = 3000.0, tol: float = 0.05
) -> tuple[float, float]:
    """The alphas that evaluations at ``iterations`` can tell apart from a line or a step.

    Below ``lo``, ``tanh(alpha C / C*)`` stays within ``tol`` (relative) of its tangent up
    to the last iteration: the curve looks linear and only ``A alpha`` is seen. Above ``hi``,
    it is within ``tol`` of its plateau already at the first positive iteration: the curve
    looks like a step and only ``A`` is seen. Fitting with these bounds puts such curves at
    the edge of what their points say instead of at an arbitrary ``1e-3`` or ``1e3``.

    Raises:
        ValueError: no positive iteration, a ``c_star`` that is not > 0, or ``tol`` outside
            (0, 0.5).
    """
    c_star = check_c_star(c_star)
    if not 0.0 < float(tol) < 0.5:
        raise ValueError(f"tol must be in (0, 0.5), got {tol!r}")
    it = as_vector(np.atleast_1d(np.asarray(iterations, dtype=float)), "iterations")
    positive = it[it > 0]
    if positive.size == 0:
        raise ValueError("identifiable_alpha_bounds needs at least one positive iteration")
    lo = _linear_limit(float(tol)) * c_star / float(positive.max())
    hi = math.atanh(1.0 - float(tol)) * c_star / float(positive.min())
    return lo, hi
