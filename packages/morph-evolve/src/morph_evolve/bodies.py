"""Voxel bodies: validity, hashing, sampling and mutation exactly as EvoGym's GA
(physics §8.1-8.2)."""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import ArrayLike

EMPTY, RIGID, SOFT, H_ACT, V_ACT = 0, 1, 2, 3, 4
ACTUATORS = (H_ACT, V_ACT)
# EvoGym's relative weights for (empty, rigid, soft, H, V): normalised 3/7, 1/7, 1/7, 1/7, 1/7
WEIGHTS = np.array([0.6, 0.2, 0.2, 0.2, 0.2])
_CDF = np.cumsum(WEIGHTS / WEIGHTS.sum())


def as_body(body: ArrayLike, name: str = "body") -> np.ndarray:
    """``body`` as a 2-D int64 grid of materials 0..4, or a ValueError saying what is wrong."""
    try:
        arr = np.asarray(body)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 2-D grid of materials 0..4") from None
    if arr.ndim != 2 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 2-D grid, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer) or arr.dtype == bool:
        raise ValueError(f"{name} must hold integer materials 0..4, got dtype {arr.dtype}")
    bad = (arr < EMPTY) | (arr > V_ACT)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise ValueError(f"{name} has unknown material {arr[r, c]} at row {r}, column {c}")
    return arr.astype(np.int64)


def is_connected(body: ArrayLike) -> bool:
    """Flood fill (4-neighbours) from the first non-empty cell reaches every non-empty cell.

    An all-empty grid is not connected (physics §8.1).
    """
    grid = as_body(body)
    cells = np.argwhere(grid != EMPTY)
    if cells.size == 0:
        return False
    h, w = grid.shape
    seen = np.zeros_like(grid, dtype=bool)
    r0, c0 = cells[0]
    seen[r0, c0] = True
    todo = deque([(r0, c0)])
    while todo:
        r, c = todo.popleft()
        for rr, cc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if 0 <= rr < h and 0 <= cc < w and grid[rr, cc] != EMPTY and not seen[rr, cc]:
                seen[rr, cc] = True
                todo.append((rr, cc))
    return int(seen.sum()) == len(cells)


def has_actuator(body: ArrayLike) -> bool:
    """Any horizontal (3) or vertical (4) actuator cell."""
    return bool(np.isin(as_body(body), ACTUATORS).any())


def is_valid_body(body: ArrayLike) -> bool:
    """Connected and with at least one actuator: what EvoGym accepts as a robot."""
    return is_connected(body) and has_actuator(body)


def body_hash(body: ArrayLike) -> str:
    """Stable design key: ``"HxW:"`` and the materials as digits, row-major (EvoGym's digits).

    Equal exactly when shape and every cell are equal; the same on every run and platform.
    """
    grid = as_body(body)
    return f"{grid.shape[0]}x{grid.shape[1]}:" + "".join(str(int(v)) for v in grid.ravel())


def _draw(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Materials by inverse CDF over EvoGym's normalised weights, one uniform number a cell."""
    return np.searchsorted(_CDF, rng.random(shape), side="right").astype(np.int64)


def sample_body(
    shape: tuple[int, int] = (5, 5), rng: np.random.Generator | None = None
) -> np.ndarray:
    """A random valid body: every cell drawn independently, whole grid redrawn until it is
    connected and has an actuator (physics §8.1)."""
    rng = rng if rng is not None else np.random.default_rng()
    if len(shape) != 2 or min(shape) < 1:
        raise ValueError(f"shape must be two positive integers, got {shape!r}")
    while True:
        grid = _draw(rng, tuple(int(s) for s in shape))
        if is_valid_body(grid):
            return grid


def mutate(
    parent: ArrayLike,
    rng: np.random.Generator,
    rate: float = 0.1,
    attempts: int = 50,
) -> np.ndarray | None:
    """EvoGym's mutation (physics §8.2), or None when no valid child was found.

    Each attempt redraws every cell with probability ``rate`` (it may draw its old value);
    mutations accumulate over attempts on the same copy, and the first valid result is
    returned. With ``rate=0`` the child is an identical copy of the parent: a population
    rejects it as a design already seen.
    """
    child = as_body(parent, "parent").copy()
    if not 0.0 <= rate <= 1.0:
        raise ValueError(f"rate must be in [0, 1], got {rate!r}")
    if attempts < 1:
        raise ValueError(f"attempts must be >= 1, got {attempts!r}")
    for _ in range(attempts):
        redraw = rng.random(child.shape) < rate
        fresh = _draw(rng, child.shape)
        child = np.where(redraw, fresh, child)
        if is_valid_body(child):
            return child
    return None
