"""Least-squares fit of ``f(C) = A * tanh(alpha * C / C_star)`` (paper Eq. 1).

For a fixed ``alpha`` the optimal ``A`` is linear least squares in closed form,
``A(alpha) = sum(g*y) / sum(g*g)`` with ``g = tanh(alpha*C/C_star)``, so the fit is a
one-dimensional search over ``log(alpha)``: a dense log grid finds the basin of the
global minimum, then repeated re-gridding of the bracketing grid cells refines it
to ~1e-11 in ``log(alpha)``. All curves of a batch are solved together
on padded arrays, which is what makes a population of curves cheap.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from learncurve._validate import as_curve, as_curves, check_alpha_bounds, check_c_star

DEFAULT_C_STAR = 3000.0
DEFAULT_ALPHA_BOUNDS = (1e-3, 1e3)
_GRID_PER_DECADE = 12
_REFINE_POINTS = 15  # odd: the best point of a round stays on the next round's grid
_SEARCH_TOL = 1e-11  # final bracket width in log(alpha)
_PLATEAU = 1.0 - 1e-9  # tanh above this at every observed point: on the plateau
_BOUND_TOL = 1e-8  # in log(alpha): optimum this close to a bound sits on the bound


class FitStatus(enum.StrEnum):
    """What a fit determined. Only ``OK`` and ``DECLINING`` identify both ``A`` and ``alpha``."""

    OK = "ok"
    """Interior optimum with ``A > 0``: ``A`` is the ceiling, ``alpha`` the learning speed."""
    DECLINING = "declining"
    """Interior optimum with ``A < 0``: the curve falls towards ``A`` at rate ``alpha``."""
    LINEAR = "linear"
    """Optimum at the lower ``alpha`` bound: no saturation is visible yet, so only the initial
    slope ``A*alpha/C_star`` is determined; ``alpha`` is the bound and ``A`` its partner."""
    SATURATED = "saturated"
    """The fitted curve is on its plateau at every observed iteration (or ``alpha`` hit the upper
    bound): ``A`` is the plateau, ``alpha`` only a lower bound on the speed."""
    FLAT = "flat"
    """Every return at a positive iteration is exactly 0: ``A = 0``, ``alpha`` is NaN."""
    INSUFFICIENT = "insufficient"
    """Fewer than 2 distinct positive iterations: nothing is determined (``A``, ``alpha`` NaN)."""

    @property
    def identifiable(self) -> bool:
        """True when both ``A`` and ``alpha`` are determined by the data."""
        return self in (FitStatus.OK, FitStatus.DECLINING)


@dataclass(frozen=True)
class CurveFit:
    """The fit of one learning curve.

    Attributes:
        A: True potential (ceiling of the curve), in return units.
        alpha: Morphological intelligence (learning speed), dimensionless, > 0.
        rmse: Root-mean-square residual over all points, in return units.
        n_points: Number of points fitted (iteration 0 included).
        status: What the data determine; see :class:`FitStatus`.
        c_star: The saturation budget ``C_star`` the fit used.
        A_se: Asymptotic standard error of ``A`` (Gauss-Newton); ``inf`` unless the status is
            OK or DECLINING, or when fewer than 3 points leave no residual degree of freedom.
        alpha_se: Asymptotic standard error of ``alpha``; ``inf`` under the same conditions.
    """

    A: float
    alpha: float
    rmse: float
    n_points: int
    status: FitStatus
    c_star: float
    A_se: float
    alpha_se: float

    @property
    def identifiable(self) -> bool:
        """True when both ``A`` and ``alpha`` are determined (status OK or DECLINING)."""
        return self.status.identifiable

    @property
    def slope(self) -> float:
        """Initial slope ``A*alpha/C_star`` in returns per iteration (LINEAR fits too)."""
        return self.A * self.alpha / self.c_star


@dataclass(frozen=True)
class CurveFits:
    """Fits of many curves as arrays (one entry per curve); index it for a :class:`CurveFit`."""

    A: np.ndarray
    alpha: np.ndarray
    rmse: np.ndarray
    n_points: np.ndarray
    status: tuple[FitStatus, ...]
    c_star: float
    A_se: np.ndarray
    alpha_se: np.ndarray

    def __len__(self) -> int:
        return len(self.status)

    def __getitem__(self, i: int) -> CurveFit:
        return CurveFit(
            A=float(self.A[i]),
            alpha=float(self.alpha[i]),
            rmse=float(self.rmse[i]),
            n_points=int(self.n_points[i]),
            status=self.status[i],
            c_star=self.c_star,
            A_se=float(self.A_se[i]),
            alpha_se=float(self.alpha_se[i]),
        )

    def __iter__(self) -> Iterator[CurveFit]:
        return (self[i] for i in range(len(self)))

    @property
    def identifiable(self) -> np.ndarray:
        """Boolean mask of the curves whose ``A`` and ``alpha`` are both determined."""
        return np.array([s.identifiable for s in self.status], dtype=bool)


def fit_curve(
    iterations: ArrayLike,
    returns: ArrayLike,
    *,
    c_star: float = DEFAULT_C_STAR,
    alpha_bounds: tuple[float, float] = DEFAULT_ALPHA_BOUNDS,
) -> CurveFit:
    """Fit one learning curve with ``A * tanh(alpha * C / c_star)``.

    Args:
        iterations: PPO iterations ``C`` at which the curve was evaluated, shape ``(n,)``, >= 0.
            Order does not matter; repeated iterations are allowed.
        returns: Evaluation return at each iteration, shape ``(n,)``.
        c_star: Saturation budget ``C_star`` (paper: 3000).
        alpha_bounds: Search range of ``alpha``; a fit on a bound is flagged LINEAR/SATURATED.

    Returns:
        The global least-squares fit within ``alpha_bounds`` and its :class:`FitStatus`.

    Raises:
        ValueError: mismatched lengths, non-finite values, negative iterations, bad ``c_star``.
    """
    it, ret = as_curve(iterations, returns)
    return _fit_validated([(it, ret)], check_c_star(c_star), check_alpha_bounds(alpha_bounds))[0]


def fit_curves(
    iterations: ArrayLike | Sequence[ArrayLike],
    returns: ArrayLike | Sequence[ArrayLike],
    *,
    c_star: float = DEFAULT_C_STAR,
    alpha_bounds: tuple[float, float] = DEFAULT_ALPHA_BOUNDS,
) -> CurveFits:
    """Fit many learning curves at once (vectorised over the batch).

    Args:
        iterations: One 1-D grid shared by all curves, a 2-D array ``(n_curves, n)``, or a
            sequence of 1-D arrays of any lengths (ragged).
        returns: A 2-D array ``(n_curves, n)`` or a sequence of 1-D arrays matching ``iterations``.
        c_star: Saturation budget ``C_star`` (paper: 3000).
        alpha_bounds: Search range of ``alpha``.

    Returns:
        :class:`CurveFits` with one entry per curve, in input order; each entry equals
        ``fit_curve`` on that curve.
    """
    curves = as_curves(iterations, returns)
    return _fit_validated(curves, check_c_star(c_star), check_alpha_bounds(alpha_bounds))


def _profile(log_alpha: np.ndarray, x: np.ndarray, y: np.ndarray):
    """SSE and optimal ``A`` for each ``alpha`` in ``exp(log_alpha)`` of shape ``(B, K)``.

    ``x = C/C_star`` and ``y`` are zero-padded ``(N, B)`` arrays, points first (a padded point
    has ``g = tanh(0) = 0`` and ``y = 0``, so it adds exactly nothing):
    numpy reduces a leading axis by plain sequential addition, so padding a curve with zeros
    leaves every sum bit-identical and a batched fit equals the fit of the curve alone.
    Residuals are formed explicitly (not as ``sum(y^2) - sum(gy)^2/sum(g^2)``) so that the SSE
    stays accurate near a perfect fit, which is what pins ``alpha`` on noiseless curves.
    """
    g = np.tanh(np.exp(log_alpha)[None, :, :] * x[:, :, None])
    sgg = (g * g).sum(axis=0)
    sgy = (g * y[:, :, None]).sum(axis=0)
    amp = sgy / np.where(sgg > 0.0, sgg, 1.0)
    r = y[:, :, None] - amp[None, :, :] * g
    return (r * r).sum(axis=0), amp


def _fit_validated(
    curves: list[tuple[np.ndarray, np.ndarray]], c_star: float, bounds: tuple[float, float]
) -> CurveFits:
    n_curves = len(curves)
    width = max((c[0].size for c in curves), default=0)
    x = np.zeros((max(width, 1), n_curves))  # (points, curves): see _profile
    y = np.zeros_like(x)
    n_points = np.zeros(n_curves, dtype=np.int64)
    for b, (it, ret) in enumerate(curves):
        k = it.size
        x[:k, b] = it / c_star
        y[:k, b] = ret
        n_points[b] = k
    pos = x > 0  # zero padding and points at C = 0 carry no information on (A, alpha)
    xs_sorted = np.sort(np.where(pos, x, -1.0), axis=0)  # padding and C = 0 sort first
    new_value = np.diff(xs_sorted, axis=0, prepend=-2.0) != 0.0
    n_distinct = (new_value & (xs_sorted > 0)).sum(axis=0)
    flat = ~np.any(pos & (y != 0.0), axis=0)
    insufficient = n_distinct < 2
    flat &= ~insufficient
    solve = ~(flat | insufficient)

    A = np.full(n_curves, np.nan)
    alpha = np.full(n_curves, np.nan)
    sse = np.full(n_curves, np.nan)
    status = [FitStatus.INSUFFICIENT] * n_curves
    for b in np.flatnonzero(flat):
        A[b], sse[b], status[b] = 0.0, float((y[:, b] ** 2).sum(axis=0)), FitStatus.FLAT

    idx = np.flatnonzero(solve)
    if idx.size:
        xs, ys = x[:, idx], y[:, idx]
        lo, hi = math.log(bounds[0]), math.log(bounds[1])
        best_la = _search(lo, hi, xs, ys)
        final_sse, amp = _profile(best_la[:, None], xs, ys)
        sse[idx], A[idx], alpha[idx] = final_sse[:, 0], amp[:, 0], np.exp(best_la)
        xmin = np.where(pos[:, idx], xs, np.inf).min(axis=0)
        on_plateau = np.tanh(alpha[idx] * xmin) >= _PLATEAU
        for j, b in enumerate(idx):
            if best_la[j] <= lo + _BOUND_TOL:
                status[b] = FitStatus.LINEAR
            elif best_la[j] >= hi - _BOUND_TOL or on_plateau[j]:
                status[b] = FitStatus.SATURATED
            else:
                status[b] = FitStatus.OK if A[b] > 0 else FitStatus.DECLINING
    rmse = np.sqrt(sse / np.maximum(n_points, 1))
    identified = np.array([s.identifiable for s in status], dtype=bool)
    A_se, alpha_se = _standard_errors(A, alpha, sse, x, n_points, identified)
    return CurveFits(
        A=A,
        alpha=alpha,
        rmse=rmse,
        n_points=n_points,
        status=tuple(status),
        c_star=c_star,
        A_se=A_se,
        alpha_se=alpha_se,
    )


def _search(lo: float, hi: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Global minimiser of the profiled SSE over ``log(alpha)`` in ``[lo, hi]``, per curve.

    A log grid (12 points per decade, steps of 21 %) locates the best grid point; then the
    bracket of its two neighbours is re-gridded with 15 interior points, repeatedly, shrinking
    8-fold per round until it is narrower than 1e-11. Each round keeps the best point so far at
    its centre, so the SSE never increases and the result is never worse than the grid optimum.
    """
    rows = np.arange(x.shape[1])
    n_grid = max(math.ceil((hi - lo) / math.log(10.0) * _GRID_PER_DECADE) + 1, 3)
    pts = np.broadcast_to(np.linspace(lo, hi, n_grid), (x.shape[1], n_grid))
    # A fixed number of rounds (not "until converged"): every curve then follows the same steps
    # whatever else is in the batch, which keeps batched fits identical to single ones.
    width = 2.0 * (hi - lo) / (n_grid - 1)
    rounds = math.ceil(math.log(width / _SEARCH_TOL) / math.log((_REFINE_POINTS + 1) / 2.0))
    for _ in range(rounds + 1):
        sse = _profile(pts, x, y)[0]
        k = np.argmin(sse, axis=1)
        best = pts[rows, k]
        a = pts[rows, np.maximum(k - 1, 0)]
        b = pts[rows, np.minimum(k + 1, pts.shape[1] - 1)]
        pts = a[:, None] + (b - a)[:, None] * np.linspace(0.0, 1.0, _REFINE_POINTS + 2)
    return best


def _standard_errors(A, alpha, sse, x, n_points, solved):
    """Asymptotic standard errors from the Gauss-Newton approximation ``s^2 (J^T J)^-1``."""
    A_se = np.full(A.shape, np.inf)
    alpha_se = np.full(A.shape, np.inf)
    dof = n_points - 2
    ok = solved & (dof > 0)
    if not ok.any():
        return A_se, alpha_se
    g = np.tanh(alpha[ok] * x[:, ok])
    j1 = g
    j2 = A[ok] * (1.0 - g * g) * x[:, ok]
    s11, s12, s22 = (j1 * j1).sum(0), (j1 * j2).sum(0), (j2 * j2).sum(0)
    det = s11 * s22 - s12 * s12
    s2 = sse[ok] / dof[ok]
    with np.errstate(divide="ignore", invalid="ignore"):
        va = np.where(det > 0, s2 * s22 / det, np.inf)
        vb = np.where(det > 0, s2 * s11 / det, np.inf)
    A_se[ok] = np.sqrt(va)
    alpha_se[ok] = np.sqrt(vb)
    return A_se, alpha_se
