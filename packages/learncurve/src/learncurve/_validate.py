"""Input checks at the public boundary: clear ``ValueError`` messages naming the argument."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike


def check_c_star(c_star: float) -> float:
    """Return ``c_star`` as a float, or raise if it is not a finite positive number."""
    try:
        value = float(c_star)
    except (TypeError, ValueError):
        raise ValueError(f"c_star must be a positive number, got {c_star!r}") from None
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"c_star must be a finite number > 0, got {c_star!r}")
    return value


def check_alpha_bounds(bounds: tuple[float, float]) -> tuple[float, float]:
    """Return ``(lo, hi)`` with ``0 < lo < hi < inf`` or raise."""
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"alpha_bounds must be a pair (lo, hi), got {bounds!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise ValueError(f"alpha_bounds must satisfy 0 < lo < hi < inf, got {bounds!r}")
    return lo, hi


def as_vector(values: ArrayLike, name: str) -> np.ndarray:
    """Convert to a finite 1-D float64 array or raise naming ``name``."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 1-D sequence of numbers, got {values!r}") from None
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got an array of shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} must be finite, got {float(arr[i])!r} at position {i}")
    return arr


def as_curve(
    iterations: ArrayLike, returns: ArrayLike, label: str = ""
) -> tuple[np.ndarray, np.ndarray]:
    """Validate one learning curve ``(iterations, returns)``; ``label`` is e.g. ``"[3]"``."""
    it = as_vector(iterations, f"iterations{label}")
    ret = as_vector(returns, f"returns{label}")
    if it.shape != ret.shape:
        raise ValueError(
            f"iterations{label} and returns{label} must have the same length, "
            f"got {it.size} and {ret.size}"
        )
    if (it < 0).any():
        i = int(np.flatnonzero(it < 0)[0])
        raise ValueError(f"iterations{label} must be >= 0, got {float(it[i])!r} at position {i}")
    return it, ret


def as_curves(
    iterations: ArrayLike | Sequence[ArrayLike], returns: ArrayLike | Sequence[ArrayLike]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Validate many curves: ragged sequences, 2-D arrays, or one shared 1-D iteration grid."""
    if isinstance(returns, np.ndarray) and returns.ndim == 1:
        raise ValueError(
            "returns must hold several curves (2-D or a sequence); use fit_curve for one"
        )
    try:
        n_curves = len(returns)  # type: ignore[arg-type]
    except TypeError:
        raise ValueError(f"returns must be a sequence of curves, got {returns!r}") from None
    it_arr = None
    try:
        it_arr = np.asarray(iterations, dtype=np.float64)
    except (TypeError, ValueError):
        it_arr = None  # ragged: handled per curve below
    if it_arr is not None and it_arr.ndim == 1 and n_curves > 0:
        shared = [it_arr] * n_curves  # one grid for every curve
        return [as_curve(shared[i], returns[i], f"[{i}]") for i in range(n_curves)]  # type: ignore[index]
    try:
        n_it = len(iterations)  # type: ignore[arg-type]
    except TypeError:
        raise ValueError(f"iterations must be a sequence of curves, got {iterations!r}") from None
    if n_it != n_curves:
        raise ValueError(
            "iterations and returns must hold the same number of curves, "
            f"got {n_it} and {n_curves}"
        )
    return [as_curve(iterations[i], returns[i], f"[{i}]") for i in range(n_curves)]  # type: ignore[index]
