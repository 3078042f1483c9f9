"""Which fitted alphas count as a body's MI, and how a group's MI is averaged: one rule for
AdaControl's ratio and for every report of MI, so the two never disagree.

``paper``: alpha searched in learncurve's default range (1e-3, 1e3); a curve that looks
linear or saturated gets a bound value; arithmetic means (Algorithm 1 as published).

``robust``: alpha searched in the range the curve's evaluation points can identify
(:func:`learncurve.identifiable_alpha_bounds`), so a linear or saturated curve is censored at
the edge of what its points say; geometric means (mean of ``log alpha``), so no single member
moves a mean by more than that range allows.

Under both, a curve that determines no alpha (flat, or fewer than two positive iterations)
is left out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

import learncurve as lc

MI_RULES = ("paper", "robust")


def check_rule(rule: str) -> str:
    """``rule`` if it is one of :data:`MI_RULES`, else a ValueError naming them."""
    if rule not in MI_RULES:
        raise ValueError(f"mi_rule must be one of {MI_RULES}, got {rule!r}")
    return rule


def alpha_bounds(iterations: Sequence[float], c_star: float, rule: str) -> tuple[float, float]:
    """The alpha search range of a curve observed at ``iterations`` under ``rule``."""
    positive = [c for c in iterations if c > 0]
    if check_rule(rule) == "paper" or not positive:
        return lc.DEFAULT_ALPHA_BOUNDS
    return lc.identifiable_alpha_bounds(positive, c_star)


def fit_mi(curves: Sequence[tuple], c_star: float, rule: str) -> list[lc.CurveFit]:
    """The fit of each ``(iterations, returns)`` curve under ``rule``."""
    if check_rule(rule) == "paper":
        its, rets = ([list(c[0]) for c in curves], [list(c[1]) for c in curves])
        return list(lc.fit_curves(its, rets, c_star=c_star)) if curves else []
    return [
        lc.fit_curve(it, ret, c_star=c_star, alpha_bounds=alpha_bounds(list(it), c_star, rule))
        for it, ret in curves
    ]


def mean_mi(alphas: Sequence[float], rule: str) -> float:
    """The group's MI under ``rule`` over the alphas that exist (NaN when none does)."""
    a = np.asarray(alphas, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return math.nan
    if check_rule(rule) == "robust":
        return math.exp(float(np.log(a).mean()))
    return float(a.mean())


def mi_ratio(survivors: Sequence[float], population: Sequence[float], rule: str) -> float:
    """AdaControl's ``r``: survivors' MI over the population's under ``rule`` (NaN when either
    group has no alpha)."""
    s = np.asarray(survivors, dtype=float)
    p = np.asarray(population, dtype=float)
    s, p = s[np.isfinite(s)], p[np.isfinite(p)]
    if s.size == 0 or p.size == 0:
        return math.nan
    mean = "geometric" if check_rule(rule) == "robust" else "arithmetic"
    return lc.mi_ratio(s, p, mean=mean)
