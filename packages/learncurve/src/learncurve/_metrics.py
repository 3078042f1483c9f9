"""Curve-derived quantities used by the paper: predictions, convergence iteration, MI ratio."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from learncurve._fit import CurveFit, FitStatus
from learncurve._validate import as_curve, as_vector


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


def mi_ratio(alpha_survivors: ArrayLike, alpha_population: ArrayLike) -> float:
    """AdaControl's statistic ``r = mean(alpha of survivors) / mean(alpha of population)``.

    Raises:
        ValueError: an empty or non-finite input, or a population mean that is not > 0.
    """
    surv = as_vector(np.atleast_1d(np.asarray(alpha_survivors, dtype=float)), "alpha_survivors")
    pop = as_vector(np.atleast_1d(np.asarray(alpha_population, dtype=float)), "alpha_population")
    if surv.size == 0:
        raise ValueError("alpha_survivors is empty: the ratio needs at least one survivor")
    if pop.size == 0:
        raise ValueError("alpha_population is empty: the ratio needs at least one member")
    mean_pop = float(pop.mean())
    if mean_pop <= 0.0:
        raise ValueError(f"mean of alpha_population must be > 0, got {mean_pop!r}")
    return float(surv.mean()) / mean_pop
