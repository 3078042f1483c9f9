"""Cell geometry: boxes, the point-in-cell test and the segment test (physics §5.3-5.4).

Each is one definition shared by the contact response (``_contact``), the broad phase
(``_broad``) and the certificates (``_certificates``), which must round alike. Indices read
from index arrays are cast to ``np.uint64`` before they index: numba wraps negative signed
indices, which costs four integer operations per access.
"""

from __future__ import annotations

import numpy as np

from voxelsim import constants as K
from voxelsim._jit import jit

SIDES_AT = np.array([[0, 3], [0, 1], [2, 3], [2, 1]], dtype=np.int64)  # sides at TL, TR, BL, BR


@jit
def cell_box(pos, corners, boxes, c):
    c, q = np.uint64(c), np.uint64(corners[c, 0])
    x0 = x1 = pos[q, 0]
    y0 = y1 = pos[q, 1]
    for k in range(1, 4):
        q = np.uint64(corners[c, k])
        px, py = pos[q, 0], pos[q, 1]
        x0 = min(x0, px)
        x1 = max(x1, px)
        y0 = min(y0, py)
        y1 = max(y1, py)
    boxes[c, 0], boxes[c, 1], boxes[c, 2], boxes[c, 3] = x0, x1, y0, y1


@jit
def overlap(boxes, a, b):
    a, b = np.uint64(a), np.uint64(b)
    return not (
        boxes[a, 1] < boxes[b, 0]
        or boxes[b, 1] < boxes[a, 0]
        or boxes[a, 3] < boxes[b, 2]
        or boxes[b, 3] < boxes[a, 2]
    )


@jit
def near(boxes, a, b, m):
    """Boxes of cells ``a`` and ``b`` are within ``m`` of each other in both axes."""
    a, b = np.uint64(a), np.uint64(b)
    return not (
        boxes[a, 1] + m < boxes[b, 0]
        or boxes[b, 1] + m < boxes[a, 0]
        or boxes[a, 3] + m < boxes[b, 2]
        or boxes[b, 3] + m < boxes[a, 2]
    )


@jit
def quirk_c(px, py, tlx, tly, brx, bry):
    """``c = cross(BR - p, TL - p)``, whose exact zero makes ``inside`` pass (EvoGym's quirk).
    One definition for ``inside`` and ``collinear``, which must round it alike, and for
    ``_certificates.c_clearance``'s bound."""
    return (brx - px) * (tly - py) - (bry - py) * (tlx - px)


@jit
def inside(px, py, tlx, tly, trx, try_, blx, bly, brx, bry):
    """Point-in-cell test of physics §5.3 (two triangles, boundaries inside).

    ``c = cross(BR, TL) == 0`` passes the first triangle test whatever ``a`` and ``b`` are (an
    EvoGym quirk kept on purpose), so it is decided first. There is no bounding-box rejection
    before the cross products: it does not pay (docs/benchmarks.md).
    """
    c = quirk_c(px, py, tlx, tly, brx, bry)
    if c == 0.0:
        return True
    tlx, tly, brx, bry = tlx - px, tly - py, brx - px, bry - py
    trx, try_ = trx - px, try_ - py
    a = tlx * try_ - tly * trx
    b = trx * bry - try_ * brx
    if c * a >= 0.0 and c * b >= 0.0:
        return True
    blx, bly = blx - px, bly - py
    d = tlx * bly - tly * blx
    e = blx * bry - bly * brx
    return c * d >= 0.0 and c * e >= 0.0


@jit
def seg_gap(ax, ay, bx, by, x0, x1, y0, y1):
    """How far segment ``a``-``b`` lies to one side of the box ``[x0, x1] x [y0, y1]``
    (negative if it meets the box's slabs on every side)."""
    gx = max(x0 - max(ax, bx), min(ax, bx) - x1)
    return max(gx, max(y0 - max(ay, by), min(ay, by) - y1))


@jit
def intersects(pos, p1, p2, q1, q2):
    """Segment test of physics §5.4 step 2 (|det| < 1e-4 counts as parallel)."""
    p1, p2, q1, q2 = np.uint64(p1), np.uint64(p2), np.uint64(q1), np.uint64(q2)
    d1x, d1y = pos[p2, 0] - pos[p1, 0], pos[p2, 1] - pos[p1, 1]
    d2x, d2y = pos[q2, 0] - pos[q1, 0], pos[q2, 1] - pos[q1, 1]
    det = d2x * d1y - d1x * d2y
    if abs(det) < K.PARALLEL_EPS:
        return False
    wx, wy = pos[q1, 0] - pos[p1, 0], pos[q1, 1] - pos[p1, 1]
    t = (-d2y * wx + d2x * wy) / det
    s = (-d1y * wx + d1x * wy) / det
    return 0.0 <= t <= 1.0 and 0.0 <= s <= 1.0
