"""An object's orientation as EvoGym computes it, to the bit (physics §6).

EvoGym's formula rounds in a way that matters: an unturned object's dot products sit at 1 to
the last bit, and each one that rounds above 1 is clamped to 0.99999 (acos 4.5e-3), so the
reset orientation is a sum of such clamps. Reproducing its value needs its operations in its
order: the centre of mass summed as Eigen's partial reduction sums columns (the first, then
groups of four added pairwise, then the rest one by one) and the three totals summed as Eigen's
vectorised reduction of two-double packets does (``_eigen_sum``). A zero vector's unit vector is
0/0 in EvoGym, so its cross product is NaN and the sign test fails.
"""

from __future__ import annotations

import math

import numpy as np

from voxelsim._jit import jit

PI = 3.1415926  # EvoGym's constant for the clockwise branch


@jit
def _com(pos, lo, hi, k):
    """Mean of coordinate ``k`` of points ``lo:hi`` in Eigen's column order for a 2 x n sum."""
    n = hi - lo
    total = pos[lo, k]
    i = 1
    grouped = (n - 1) & ~3
    while i < grouped:
        p = lo + i
        total = total + ((pos[p, k] + pos[p + 1, k]) + (pos[p + 2, k] + pos[p + 3, k]))
        i += 4
    while i < n:
        total = total + pos[lo + i, k]
        i += 1
    return total / n


@jit
def _eigen_sum(values, n):
    """Sum of ``values[:n]`` in Eigen's order for a vectorised reduction: two accumulators of
    two-double packets over whole groups of four, a last whole packet, the packet's two lanes,
    then an odd last value."""
    lane0 = lane1 = lane2 = lane3 = 0.0
    whole4 = (n // 4) * 4
    for i in range(0, whole4, 4):
        lane0 += values[i]
        lane1 += values[i + 1]
        lane2 += values[i + 2]
        lane3 += values[i + 3]
    lane0 = lane0 + lane2
    lane1 = lane1 + lane3
    whole2 = (n // 2) * 2
    if whole2 > whole4:
        lane0 += values[whole4]
        lane1 += values[whole4 + 1]
    total = lane0 + lane1
    if n > whole2:
        total += values[whole2]
    return total


@jit
def orientation_of(pos, init, lo, hi, scratch):
    """Orientation in [0, 2 pi] (counter-clockwise) of points ``lo:hi`` of ``pos`` against the
    same points of ``init``; ``scratch`` holds at least ``3 (hi - lo)`` floats."""
    n = hi - lo
    cx, cy = _com(pos, lo, hi, 0), _com(pos, lo, hi, 1)
    qx0, qy0 = _com(init, lo, hi, 0), _com(init, lo, hi, 1)
    weighted, weights, crosses = scratch[:n], scratch[n : 2 * n], scratch[2 * n : 3 * n]
    for i in range(n):
        p = lo + i
        px, py = pos[p, 0] - cx, pos[p, 1] - cy
        qx, qy = init[p, 0] - qx0, init[p, 1] - qy0
        m = math.sqrt(px * px + py * py)
        q = math.sqrt(qx * qx + qy * qy)
        px, py, qx, qy = px / m, py / m, qx / q, qy / q  # 0/0 is NaN, as in EvoGym
        dot = px * qx + py * qy
        if m * q < 1e-7:
            dot = 0.99999
        if dot > 1.0:
            dot = 0.99999
        elif dot < -1.0:
            dot = -0.99999
        weighted[i] = math.acos(dot) * q
        weights[i] = q
        crosses[i] = px * qy - py * qx
    theta = _eigen_sum(weighted, n) / _eigen_sum(weights, n)
    if _eigen_sum(crosses, n) > 0.0:
        theta = 2 * PI - theta
    return theta


def orientation(points: np.ndarray, initial: np.ndarray) -> float:
    """EvoGym's orientation of ``points`` ``(n, 2)`` relative to ``initial`` (physics §6)."""
    pos = np.ascontiguousarray(points, dtype=np.float64)
    init = np.ascontiguousarray(initial, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2 or pos.shape != init.shape or not len(pos):
        raise ValueError(f"orientation needs two (n, 2) arrays of one shape, got {pos.shape} "
                         f"and {init.shape}")  # fmt: skip
    return float(orientation_of(pos, init, 0, len(pos), np.empty(3 * len(pos))))
