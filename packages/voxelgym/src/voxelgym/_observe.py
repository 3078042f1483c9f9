"""One numba pass computing observations and centres of mass of many worlds (physics §6, 7).

Both the single env and the vector env use it, so their numbers are identical; in the vector
env it replaces a dozen small numpy calls per env and step.
"""

from __future__ import annotations

import math

import numba
import numpy as np

WALKER, BOX, BRIDGE = 0, 1, 2


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _mean(a, lo, hi, k):
    s = 0.0
    for p in range(lo, hi):
        s += a[p, k]
    return s / (hi - lo)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _orientation(pos, init, lo, hi):
    """EvoGym's orientation of the points ``lo:hi`` against their initial positions
    (physics §6)."""
    cx, cy = _mean(pos, lo, hi, 0), _mean(pos, lo, hi, 1)
    qx0, qy0 = _mean(init, lo, hi, 0), _mean(init, lo, hi, 1)
    num = 0.0
    den = 0.0
    cross = 0.0
    for p in range(lo, hi):
        px, py = pos[p, 0] - cx, pos[p, 1] - cy
        qx, qy = init[p, 0] - qx0, init[p, 1] - qy0
        m = math.sqrt(px * px + py * py)
        q = math.sqrt(qx * qx + qy * qy)
        if m > 0.0:
            px, py = px / m, py / m
        if q > 0.0:
            qx, qy = qx / q, qy / q
        dot = px * qx + py * qy
        if m * q < 1e-7:
            dot = 0.99999
        if dot > 1.0:
            dot = 0.99999
        elif dot < -1.0:
            dot = -0.99999
        num += math.acos(dot) * q
        den += q
        cross += px * qy - py * qx
    theta = num / den
    if cross > 0.0:
        theta = 2 * 3.1415926 - theta
    return theta


@numba.njit(cache=True, nogil=True, error_model="numpy")
def observe(pos, vel, init, robot, box, kind, envs, obs, com, bound):
    """For each env ``i`` in ``envs``: observation into ``obs[i]`` (clipped to +-bound, rest
    left as is) and ``com[i] = (robot x, robot y, box x, box y)`` (NaN without a box).

    ``robot`` and ``box`` are ``(n, 2)`` point ranges in the snapshot arrays (box -1 if none).
    """
    for j in range(envs.shape[0]):
        i = envs[j]
        lo, hi = robot[i, 0], robot[i, 1]
        n = hi - lo
        rx, ry = _mean(pos, lo, hi, 0), _mean(pos, lo, hi, 1)
        vx, vy = _mean(vel, lo, hi, 0), _mean(vel, lo, hi, 1)
        com[i, 0], com[i, 1], com[i, 2], com[i, 3] = rx, ry, np.nan, np.nan
        head = [vx, vy]
        if kind[i] == BOX:
            b0, b1 = box[i, 0], box[i, 1]
            bx, by = _mean(pos, b0, b1, 0), _mean(pos, b0, b1, 1)
            com[i, 2], com[i, 3] = bx, by
            head = [vx, vy, bx - rx, by - ry, _mean(vel, b0, b1, 0), _mean(vel, b0, b1, 1)]
        elif kind[i] == BRIDGE:
            head = [vx, vy, _orientation(pos, init, lo, hi)]
        h = len(head)
        for k in range(h):
            obs[i, k] = min(max(head[k], -bound), bound)
        for p in range(n):
            obs[i, h + p] = min(max(pos[lo + p, 0] - rx, -bound), bound)
            obs[i, h + n + p] = min(max(pos[lo + p, 1] - ry, -bound), bound)


def observe_worlds(sim, robot, box, kind, envs, obs, com, bound) -> None:
    """Run :func:`observe` for worlds ``envs`` of ``sim`` at its current snapshot."""
    pos, vel = sim.snapshot("current")
    init, _ = sim.snapshot("initial")
    observe(pos, vel, init, robot, box, kind, np.asarray(envs, dtype=np.int64), obs, com, bound)
