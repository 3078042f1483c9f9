"""Which fitted alphas count as a body's MI, and how a group's MI is averaged: one rule for
AdaControl's ratio and for every report of MI, so the two never disagree.

``paper``: alpha searched in learncurve's default range (1e-3, 1e3); a curve that looks
linear or saturated gets a bound value; arithmetic means (Algorithm 1 as published).

``robust``: alpha searched in the range the curve's evaluation points can identify
(:func:`learncurve.identifiable_alpha_bounds`), so a linear or saturated curve is censored at
the edge of what its points say; geometric means (mean of ``log alpha``), so no single member
moves a mean by more than that range allows.

``learners`` (this toolkit's own rule, not the paper's): the paper's range and arithmetic
means, over the bodies whose curve rose within its points (status ``ok`` or ``linear``)
only. A flat, falling (``declining``) or ``saturated`` curve (on its plateau at every point)
is left out of both means: at the paper's settings such a curve usually belongs to a body
that learned nothing, which the paper's rule counts as an instant learner (alpha at the
upper bound), so those bodies set the population's mean (docs/reproduction.md, "At the
paper's scale"). The price: a body that reached its plateau before its first curve point is
left out too, since its curve cannot be told from a non-learner's.

Under all three, a curve that determines no alpha (flat, or fewer than two positive
iterations) is left out.

The estimator is a choice of its own (:class:`MIFit`): ``exact`` (learncurve's global
least-squares fit) or ``gd``, the paper's gradient descent from a random start
(:func:`learncurve.fit_curves_descent`), seeded per curve from the run seed, the member and
the budget so that a run stays a pure function of its config. Under ``robust``, a ``gd``
alpha is censored at the same identifiable range as an exact one.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

import learncurve as lc

MI_RULES = ("paper", "robust", "learners")
# the statuses of curves that rose within their points: the only ones ``learners`` counts
RISING = (lc.FitStatus.OK, lc.FitStatus.LINEAR)
MI_FITS = ("exact", "gd")


def check_fit(kind: str) -> str:
    """``kind`` if it is one of :data:`MI_FITS`, else a ValueError naming them."""
    if kind not in MI_FITS:
        raise ValueError(f"mi_fit must be one of {MI_FITS}, got {kind!r}")
    return kind


@dataclass(frozen=True)
class MIFit:
    """Which estimator fits a curve for its MI.

    Attributes:
        kind: ``exact`` (learncurve's exact least squares) or ``gd`` (the paper's gradient
            descent from a random start).
        descent: The descent's optimiser settings (``gd`` only).
        seed: Run seed; each curve's start is drawn from ``(seed, member, budget)``.
    """

    kind: str = "exact"
    descent: lc.DescentSettings = field(default_factory=lc.DescentSettings)
    seed: int = 0

    def __post_init__(self) -> None:
        check_fit(self.kind)
        if not isinstance(self.descent, lc.DescentSettings):
            raise ValueError("descent must be a learncurve.DescentSettings")


EXACT = MIFit()


def curve_seed(run_seed: int, member: Hashable, budget: int) -> int:
    """The descent's seed for one member's curve at one budget: a pure function of the three,
    so a resumed or replayed pseudo step draws the same start."""
    key = member if isinstance(member, int) else zlib.crc32(repr(member).encode())
    entropy = [int(run_seed), int(key) & 0xFFFFFFFFFFFFFFFF, int(budget)]
    return int(np.random.SeedSequence(entropy).generate_state(1, dtype=np.uint64)[0])


def check_rule(rule: str) -> str:
    """``rule`` if it is one of :data:`MI_RULES`, else a ValueError naming them."""
    if rule not in MI_RULES:
        raise ValueError(f"mi_rule must be one of {MI_RULES}, got {rule!r}")
    return rule


def alpha_bounds(iterations: Sequence[float], c_star: float, rule: str) -> tuple[float, float]:
    """The alpha search range of a curve observed at ``iterations`` under ``rule``."""
    positive = [c for c in iterations if c > 0]
    if check_rule(rule) != "robust" or not positive:
        return lc.DEFAULT_ALPHA_BOUNDS
    return lc.identifiable_alpha_bounds(positive, c_star)


def fit_mi(
    curves: Sequence[tuple],
    c_star: float,
    rule: str,
    estimator: MIFit = EXACT,
    keys: Sequence[tuple[Hashable, int]] | None = None,
) -> list[lc.CurveFit]:
    """The fit of each ``(iterations, returns)`` curve under ``rule`` with ``estimator``.

    ``keys`` names each curve's ``(member, budget)``, from which a ``gd`` fit seeds its start;
    it is required for ``gd`` and ignored by ``exact``."""
    check_rule(rule)
    if not curves:
        return []
    if estimator.kind == "gd":
        return _fit_descent(curves, c_star, rule, estimator, keys)
    if rule != "robust":
        its, rets = ([list(c[0]) for c in curves], [list(c[1]) for c in curves])
        return [_counted(f, rule) for f in lc.fit_curves(its, rets, c_star=c_star)]
    return [
        lc.fit_curve(it, ret, c_star=c_star, alpha_bounds=alpha_bounds(list(it), c_star, rule))
        for it, ret in curves
    ]


def _fit_descent(curves, c_star, rule, estimator, keys) -> list[lc.CurveFit]:
    if keys is None or len(keys) != len(curves):
        raise ValueError("a gd fit needs one (member, budget) key per curve to seed its start")
    seeds = [curve_seed(estimator.seed, member, budget) for member, budget in keys]
    return descent_fits(curves, c_star, rule, estimator.descent, seeds)


def descent_fits(
    curves: Sequence[tuple],
    c_star: float,
    rule: str,
    descent: lc.DescentSettings,
    seeds: Sequence[int],
) -> list[lc.CurveFit]:
    """``gd`` fits of ``curves`` from explicit per-curve ``seeds`` under ``rule``: flat curves
    get no alpha, ``robust`` censors at the identifiable range. One batch of many starts (a
    replay over seeds) gives each curve what :func:`fit_mi` gives it alone."""
    its, rets = ([list(c[0]) for c in curves], [list(c[1]) for c in curves])
    fits = lc.fit_curves_descent(its, rets, seeds=list(seeds), c_star=c_star, settings=descent)
    out = []
    for (it, _), fit in zip(curves, fits, strict=True):
        if fit.status in (lc.FitStatus.FLAT, lc.FitStatus.INSUFFICIENT):
            fit = replace(fit, alpha=math.nan)  # determines no alpha: left out, as exact's
        elif check_rule(rule) == "robust":
            lo, hi = alpha_bounds(list(it), c_star, rule)
            fit = replace(fit, alpha=min(max(fit.alpha, lo), hi))
        out.append(_counted(fit, rule))
    return out


def _counted(fit: lc.CurveFit, rule: str) -> lc.CurveFit:
    """The fit as ``rule`` counts it: under ``learners`` a curve that did not rise has no
    alpha (left out of both means); the other rules keep every alpha."""
    if rule == "learners" and fit.status not in RISING:
        return replace(fit, alpha=math.nan)
    return fit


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
