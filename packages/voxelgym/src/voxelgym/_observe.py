"""One numba pass computing the observations and measurements of many worlds (physics §6, 7).

A task's observation is a list of pieces and its reward reads a list of measurements (see
:mod:`voxelgym.taskspec`); each env compiles them into rows of small integer programs, which
this kernel runs for every env of a simulator at once. The single env and the vector env run
the same kernel, so their numbers are identical; in the vector env it replaces a dozen small
numpy calls per env and step.

Program rows: ``ops[i, j]`` holds the integer fields of a piece's
:class:`~voxelgym.taskspec.OpRow` (columns ``CODE, OBJ, OTHER, COUNT, REACH, VALUE``: object
slots are rows of ``ranges[i]``, the point ranges of the env's objects; -1 where unused) and
``op_float[i, j]`` its real field. The kernel reads a field only where the piece uses it.
Measurement rows: ``mops[i, j] = (code, slot)``.
"""

from __future__ import annotations

import numba
import numpy as np

from voxelgym.taskspec import (
    CEIL,
    FLOOR,
    GOAL_DX,
    M_COM,
    M_HULL,
    M_ORIENT,
    M_SPAN_X,
    M_SPAN_Y,
    OFFSET,
    OP_FIELDS,
    ORIENT,
    POS,
    REL,
    VALUE,
    VEL,
)
from voxelsim._orientation import orientation_of
from voxelsim.constants import CELL

# the columns of a row, by the OpRow field each holds
CODE, OBJ, OTHER = OP_FIELDS.index("code"), OP_FIELDS.index("obj"), OP_FIELDS.index("other")
COUNT, REACH, VALUE_AT = (OP_FIELDS.index(f) for f in ("count", "reach", "value"))

VOXEL = CELL  # EvoGym's VOXEL_SIZE: its sight distances count voxels


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _mean(a, lo, hi, k):
    s = 0.0
    for p in range(lo, hi):
        s += a[p, k]
    return s / (hi - lo)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _ccw(ax, ay, bx, by, cx, cy):
    """EvoGym's turn test of its convex hull (``ShapeBase.CCW``, ``>=`` included)."""
    return (cy - ay) * (bx - ax) >= (by - ay) * (cx - ax)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _hull_area(pos, lo, hi):
    """Signed area of the convex hull of points ``lo:hi`` as EvoGym computes it (physics
    §7): its gift-wrapping march from the first leftmost point, then the shoelace sum."""
    n = hi - lo
    start = lo
    for p in range(lo, hi):
        if pos[p, 0] < pos[start, 0]:
            start = p
    hull = np.empty(n + 1, dtype=np.int64)
    count = 0
    on_hull = start
    while count < n + 1:
        hull[count] = on_hull
        end = lo
        for j in range(lo + 1, hi):
            same = pos[end, 0] == pos[on_hull, 0] and pos[end, 1] == pos[on_hull, 1]
            if same or not _ccw(pos[j, 0], pos[j, 1], pos[on_hull, 0], pos[on_hull, 1],
                                pos[end, 0], pos[end, 1]):  # fmt: skip
                end = j
        count += 1
        on_hull = end
        if pos[end, 0] == pos[hull[0], 0] and pos[end, 1] == pos[hull[0], 1]:
            break
    area = 0.0
    for i in range(count):
        a, b = hull[i], hull[(i + 1) % count]
        area += pos[a, 0] * pos[b, 1] - pos[b, 0] * pos[a, 1]
    return 0.5 * area


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _span(pos, lo, hi, k):
    low, high = pos[lo, k], pos[lo, k]
    for p in range(lo + 1, hi):
        low = min(low, pos[p, k])
        high = max(high, pos[p, k])
    return high - low


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _voxel_sum(pos, lo, n, k):
    """Sum of ``pos[lo:lo + n, k] / VOXEL``, one point after the other: EvoGym takes its
    sight's centre of mass with ``np.mean`` over its ``(2, n)`` column-major position array in
    voxel units, which numpy sums in that order, and terrain points on a column's edge fall
    on either side by its rounding."""
    s = 0.0
    for i in range(n):
        s += pos[lo + i, k] / VOXEL
    return s


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sight(pos, lo, hi, ranges_i, first, count, reach, sight_range, below, out, k, bound):
    """EvoGym's floor (``below``) or ceiling sight of the object ``lo:hi``: for each voxel
    column within ``reach`` of its COM, the distance to the highest terrain point below (the
    lowest above) its COM, at most ``sight_range`` voxels; terrain is the objects in slots
    ``first .. first + count`` (physics §6). Computed in voxel units with EvoGym's own
    operations, then scaled to sim units as its BenchmarkBase does."""
    n = hi - lo
    cx, cy = _voxel_sum(pos, lo, n, 0) / n, _voxel_sum(pos, lo, n, 1) / n
    width = 2 * reach + 1
    found = np.zeros(width, dtype=np.bool_)
    level = np.empty(width)
    left = cx - (reach + 0.5)
    right = cx + (reach + 0.5)
    for s in range(first, first + count):
        for p in range(ranges_i[s, 0], ranges_i[s, 1]):
            tx, ty = pos[p, 0] / VOXEL, pos[p, 1] / VOXEL
            if not (tx > left and tx < right) or (below and not ty < cy):
                continue
            if not below and not ty > cy:
                continue
            for t in range(width):
                col = t - reach
                if tx > cx + (col - 0.5) and tx < cx + (col + 0.5):
                    if not found[t] or (ty > level[t] if below else ty < level[t]):
                        level[t] = ty
                    found[t] = True
    for t in range(width):
        if not found[t]:  # EvoGym's start value: sight_range below (above) the COM
            level[t] = (0.0 - sight_range) + cy if below else (0.0 + sight_range) + cy
        d = cy - level[t] if below else level[t] - cy
        d = min(max(d, 0.0), sight_range) * VOXEL
        out[k + t] = min(max(d, -bound), bound)
    return width


@numba.njit(cache=True, nogil=True, error_model="numpy")
def observe(pos, vel, init, ranges, ops, op_count, op_float, mops, mop_count, values, envs,
            obs, meas, bound):  # fmt: skip
    """For each env ``i`` in ``envs``: its observation into ``obs[i]`` (entries clipped to
    +-bound, the rest of the row left as is) and its measurements into ``meas[i]``."""
    scratch = np.empty(3 * max(1, np.max(ranges[:, :, 1] - ranges[:, :, 0])))  # orientation
    for j in range(envs.shape[0]):
        i = envs[j]
        obs_row = obs[i]
        k = 0
        for o in range(op_count[i]):
            row = ops[i, o]
            code = row[CODE]
            if code == VALUE:  # no object: the episode value alone
                obs_row[k] = min(max(values[i, row[VALUE_AT]], -bound), bound)
                k += 1
                continue
            lo, hi = ranges[i, row[OBJ], 0], ranges[i, row[OBJ], 1]
            if code == VEL:
                obs_row[k] = min(max(_mean(vel, lo, hi, 0), -bound), bound)
                obs_row[k + 1] = min(max(_mean(vel, lo, hi, 1), -bound), bound)
                k += 2
            elif code == POS:
                obs_row[k] = min(max(_mean(pos, lo, hi, 0), -bound), bound)
                obs_row[k + 1] = min(max(_mean(pos, lo, hi, 1), -bound), bound)
                k += 2
            elif code == OFFSET:
                lo2, hi2 = ranges[i, row[OTHER], 0], ranges[i, row[OTHER], 1]
                dx = _mean(pos, lo, hi, 0) - _mean(pos, lo2, hi2, 0)
                dy = _mean(pos, lo, hi, 1) - _mean(pos, lo2, hi2, 1)
                obs_row[k] = min(max(dx, -bound), bound)
                obs_row[k + 1] = min(max(dy, -bound), bound)
                k += 2
            elif code == REL:
                n = hi - lo
                rx, ry = _mean(pos, lo, hi, 0), _mean(pos, lo, hi, 1)
                for p in range(n):
                    obs_row[k + p] = min(max(pos[lo + p, 0] - rx, -bound), bound)
                    obs_row[k + n + p] = min(max(pos[lo + p, 1] - ry, -bound), bound)
                k += 2 * n
            elif code == ORIENT:
                obs_row[k] = min(max(orientation_of(pos, init, lo, hi, scratch), -bound), bound)
                k += 1
            elif code in (FLOOR, CEIL):
                k += _sight(pos, lo, hi, ranges[i], row[OTHER], row[COUNT], row[REACH],
                            op_float[i, o], code == FLOOR, obs_row, k, bound)  # fmt: skip
            elif code == GOAL_DX:
                obs_row[k] = min(max(values[i, row[VALUE_AT]] - _mean(pos, lo, hi, 0), -bound),
                                 bound)  # fmt: skip
                k += 1
        m = 0
        for o in range(mop_count[i]):
            code, a = mops[i, o, 0], mops[i, o, 1]
            lo, hi = ranges[i, a, 0], ranges[i, a, 1]
            if code == M_COM:
                meas[i, m] = _mean(pos, lo, hi, 0)
                meas[i, m + 1] = _mean(pos, lo, hi, 1)
                m += 2
            elif code == M_ORIENT:
                meas[i, m] = orientation_of(pos, init, lo, hi, scratch)
                m += 1
            elif code == M_HULL:
                meas[i, m] = _hull_area(pos, lo, hi)
                m += 1
            elif code == M_SPAN_X:
                meas[i, m] = _span(pos, lo, hi, 0)
                m += 1
            elif code == M_SPAN_Y:
                meas[i, m] = _span(pos, lo, hi, 1)
                m += 1
