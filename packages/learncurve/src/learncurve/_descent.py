"""The paper's estimator: ``A * tanh(alpha * C / C_star)`` fitted by gradient descent.

The AdaControl paper fits each curve by gradient descent on the mean squared error from a
random start, with ``alpha = exp(alpha~)`` and ``A`` unconstrained. Where a curve identifies
``alpha`` this lands where the exact fit does; where it does not (a curve that has not bent
yet, a flat one) the descent stops somewhere along a flat valley, at a place set by its start
and its number of steps. This module makes every one of those choices explicit and seeded.

Parametrisation: ``alpha = exp(u)`` and ``A = scale * v`` with ``scale`` the curve's largest
``|return|``; the loss is the mean squared residual divided by ``scale**2``, which has the
same minimiser as the plain MSE and lets one step size serve curves of any return scale.
Optimiser: Adam (Kingma & Ba 2015) with a fixed number of steps and no early stop, so that a
curve follows the same steps whatever else is in its batch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from learncurve._fit import DEFAULT_C_STAR, CurveFit, CurveFits, FitStatus, fit_curves
from learncurve._validate import as_curve, as_curves, check_c_star

_LOG_ALPHA_LIMIT = 30.0  # |u| kept below this: exp(u) stays finite, gradients never NaN


@dataclass(frozen=True)
class DescentSettings:
    """How the gradient-descent fit runs; every default is stated with its reason.

    Attributes:
        steps: Adam steps per curve. 2000 brings identifiable curves to the exact optimum
            (tested: ``alpha`` and ``A`` within 1 %); fewer steps leave unidentified curves
            closer to their random start.
        learning_rate: Adam's step size in ``u = log(alpha)`` and in ``v = A / scale``. 0.05
            moves ``alpha`` by at most ~5 % and ``A`` by 5 % of the curve's scale per step.
        init_scale: Standard deviation of the random start: ``u`` and ``v`` are drawn from
            ``N(0, init_scale**2)``, so ``alpha`` starts near 1 (``C_star`` is the scale of
            learning) and ``A`` within the curve's return scale ("initialized randomly").
        beta1: Adam's first-moment decay (Adam's own default).
        beta2: Adam's second-moment decay (Adam's own default).
        epsilon: Adam's denominator guard (Adam's own default).
    """

    steps: int = 2000
    learning_rate: float = 0.05
    init_scale: float = 1.0
    beta1: float = 0.9
    beta2: float = 0.999
    epsilon: float = 1e-8

    def __post_init__(self) -> None:
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 0:
            raise ValueError(f"steps must be an integer >= 0, got {self.steps!r}")
        for name, low, high in (
            ("learning_rate", 0.0, math.inf),
            ("init_scale", 0.0, math.inf),
            ("epsilon", 0.0, math.inf),
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and low < value < high):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("beta1", "beta2"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise ValueError(f"{name} must be in [0, 1), got {value!r}")


def _check_seeds(seeds: Sequence[int] | ArrayLike, n_curves: int) -> list[int]:
    out = []
    for i, seed in enumerate(np.asarray(seeds, dtype=object).reshape(-1)):
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seeds[{i}] must be an integer >= 0, got {seed!r}")
        out.append(int(seed))
    if len(out) != n_curves:
        raise ValueError(
            f"seeds must have one entry per curve: {n_curves} curves, {len(out)} seeds"
        )
    return out


def fit_curve_descent(
    iterations: ArrayLike,
    returns: ArrayLike,
    *,
    seed: int,
    c_star: float = DEFAULT_C_STAR,
    settings: DescentSettings = DescentSettings(),
) -> CurveFit:
    """Fit one learning curve by gradient descent (the paper's estimator).

    Args:
        iterations: PPO iterations ``C`` of the points, shape ``(n,)``, >= 0.
        returns: Evaluation return at each iteration, shape ``(n,)``.
        seed: Seed of the random start (an integer >= 0).
        c_star: Saturation budget ``C_star`` (paper: 3000).
        settings: Optimiser, step size, steps and start distribution.

    Returns:
        ``A`` and ``alpha`` where the descent stopped; ``status`` says what the data determine
        (the exact fit's classification), so a LINEAR or SATURATED status marks an ``alpha``
        that depends on the start and the number of steps.
    """
    it, ret = as_curve(iterations, returns)
    seeds = _check_seeds([seed], 1)
    return _descend([(it, ret)], seeds, check_c_star(c_star), settings)[0]


def fit_curves_descent(
    iterations: ArrayLike | Sequence[ArrayLike],
    returns: ArrayLike | Sequence[ArrayLike],
    *,
    seeds: Sequence[int] | ArrayLike,
    c_star: float = DEFAULT_C_STAR,
    settings: DescentSettings = DescentSettings(),
) -> CurveFits:
    """Fit many curves by gradient descent at once; curve ``i`` starts from ``seeds[i]``.

    Accepts the same curve layouts as :func:`learncurve.fit_curves`. Each entry equals
    :func:`fit_curve_descent` on that curve with its seed, bit for bit.
    """
    curves = as_curves(iterations, returns)
    if not isinstance(settings, DescentSettings):
        raise ValueError(f"settings must be a DescentSettings, got {type(settings).__name__}")
    return _descend(curves, _check_seeds(seeds, len(curves)), check_c_star(c_star), settings)


def _descend(
    curves: list[tuple[np.ndarray, np.ndarray]],
    seeds: list[int],
    c_star: float,
    settings: DescentSettings,
) -> CurveFits:
    exact = fit_curves([c[0] for c in curves], [c[1] for c in curves], c_star=c_star)
    n_curves = len(curves)
    width = max((c[0].size for c in curves), default=0)
    # (points, curves), zero-padded: a padded point has x = y = 0, so its residual is exactly
    # 0 and numpy's sequential sums over the leading axis are those of the curve alone. One
    # all-zero column more than there are curves: with a single column numpy would sum the
    # contiguous axis pairwise, in another order than the column of a batch.
    x = np.zeros((max(width, 1), n_curves + 1))
    y = np.zeros_like(x)
    for b, (it, ret) in enumerate(curves):
        x[: it.size, b] = it / c_star
        y[: it.size, b] = ret
    counts = np.array([max(c[0].size, 1) for c in curves] + [1], dtype=float)
    scale = np.abs(y).max(axis=0, initial=0.0)
    scale = np.where(scale > 0.0, scale, 1.0)
    target = y / scale

    start = np.array(
        [np.random.default_rng(s).normal(0.0, settings.init_scale, 2) for s in seeds] + [[0, 0]]
    )
    params = np.ascontiguousarray(start.T)  # rows: u = log(alpha), v = A / scale
    u, v = params[0], params[1]  # views: Adam updates params in place
    first = np.zeros_like(params)
    second = np.zeros_like(params)
    grads = np.empty_like(params)
    b1, b2, lr, eps = settings.beta1, settings.beta2, settings.learning_rate, settings.epsilon
    two_over_n = 2.0 / counts
    for step in range(1, settings.steps + 1):
        alpha = np.exp(u)
        g = np.tanh(alpha * x)
        r = v * g - target
        grads[0] = (r * (1.0 - g * g) * x).sum(axis=0) * (v * alpha * two_over_n)
        grads[1] = (r * g).sum(axis=0) * two_over_n
        first *= b1
        first += (1.0 - b1) * grads
        second *= b2
        second += (1.0 - b2) * (grads * grads)
        step_size = lr / (1.0 - b1**step)
        params -= step_size * first / (np.sqrt(second / (1.0 - b2**step)) + eps)
        np.clip(u, -_LOG_ALPHA_LIMIT, _LOG_ALPHA_LIMIT, out=u)

    alpha = np.exp(u)
    A = v * scale
    residual = A * np.tanh(alpha * x) - y
    rmse = np.sqrt((residual * residual).sum(axis=0) / counts)[:n_curves]
    alpha, A = alpha[:n_curves], A[:n_curves]
    insufficient = np.array([s is FitStatus.INSUFFICIENT for s in exact.status])
    A = np.where(insufficient, np.nan, A)
    alpha = np.where(insufficient, np.nan, alpha)
    rmse = np.where(insufficient, np.nan, rmse)
    return CurveFits(
        A=A,
        alpha=alpha,
        rmse=rmse,
        n_points=exact.n_points,
        status=exact.status,
        c_star=c_star,
        A_se=np.where(exact.identifiable, exact.A_se, np.inf),
        alpha_se=np.where(exact.identifiable, exact.alpha_se, np.inf),
    )
