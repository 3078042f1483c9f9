"""The contact response of physics §5: point-in-cell tests of every collected cell pair in both
directions, and the penalty, damping and friction forces of a corner found inside.

The broad phase (``_broad``) collects the overlapping pairs in canonical order; ``narrow``
applies the response to all of them in one loop, and folds the corner tests that did not pass
into the pair's certificate (``_certificates``, which changes no number).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from voxelsim import _certificates as certificates
from voxelsim import constants as K
from voxelsim._geometry import SIDES_AT, inside, intersects
from voxelsim._jit import jit


class NarrowArrays(NamedTuple):
    """The arrays of the narrow phase, taken out of ``Topology`` and ``State`` once per env step
    (``_kernels._bind``): a field of a large tuple read inside a loop costs reference-count
    traffic on every iteration."""

    pos: np.ndarray
    u: np.ndarray  # true velocities (physics §3.2 step 5): the damping reads them
    coll: np.ndarray  # collision forces of the substep
    boxes: np.ndarray
    corners: np.ndarray  # Topology.cell_corners
    surface: np.ndarray  # Topology.cell_surface
    ends: np.ndarray  # Topology.cell_ends
    mirror: np.ndarray  # State.pair_mirror
    free: np.ndarray  # State.pair_free
    stamp: np.ndarray
    cert: np.ndarray
    cert_c: np.ndarray
    cert_nc: np.ndarray
    coll_on: np.ndarray
    coll_list: np.ndarray
    coll_n: np.ndarray
    w_pt: np.ndarray
    cert_q: np.ndarray
    pair_count: np.ndarray


@jit
def _touch(coll_on, coll_list, coll_n, w, base, q):
    """List point ``q`` of world ``w`` (points from ``base``) as having a collision force."""
    if not coll_on[q]:
        coll_on[q] = True
        coll_list[base + coll_n[w]] = q
        coll_n[w] += 1


@jit
def respond(arrays, w, main, ref, corner, p, px, py):
    """Physics §5.4 steps 2-5 for corner ``corner`` (point ``p`` at ``(px, py)``) of cell
    ``main`` found inside cell ``ref``: the nearest surface side of ``ref`` that one of the
    corner's two sides crosses gets the penalty, damping and friction forces, half on each of
    its ends, and the opposite on ``p``. Returns False if no side is crossed (no force)."""
    pos, u, coll, surface, ends = arrays.pos, arrays.u, arrays.coll, arrays.surface, arrays.ends
    best = -1
    best_dist = 0.0
    for side in range(4):
        if not surface[ref, side]:
            continue
        qa, qb = np.uint64(ends[ref, side, 0]), np.uint64(ends[ref, side, 1])
        hit = False
        for k in range(2):
            ms = SIDES_AT[corner, k]
            hit = hit or intersects(pos, ends[main, ms, 0], ends[main, ms, 1], qa, qb)
        if not hit:
            continue
        ex, ey = pos[qb, 0] - pos[qa, 0], pos[qb, 1] - pos[qa, 1]
        length = math.sqrt(ex * ex + ey * ey)
        if length < K.SHORT_SIDE:
            dist = K.FAR
        else:
            dist = abs(ex * (py - pos[qa, 1]) - ey * (px - pos[qa, 0])) / length
        if best < 0 or dist < best_dist:
            best = side
            best_dist = dist
    if best < 0:
        return False
    qa, qb = np.uint64(ends[ref, best, 0]), np.uint64(ends[ref, best, 1])
    ex, ey = pos[qb, 0] - pos[qa, 0], pos[qb, 1] - pos[qa, 1]
    nx, ny = -ey, ex
    nn = math.sqrt(nx * nx + ny * ny)
    if nn > 0.0:
        nx, ny = nx / nn, ny / nn
    mag = K.K_CONTACT * (K.CONTACT_OFFSET + best_dist)
    fnx, fny = nx * mag, ny * mag
    sp = -K.CONTACT_DAMP * (nx * u[p, 0] + ny * u[p, 1])
    sa = K.CONTACT_DAMP * (nx * u[qa, 0] + ny * u[qa, 1])
    sb = K.CONTACT_DAMP * (nx * u[qb, 0] + ny * u[qb, 1])
    base = arrays.w_pt[w]
    _touch(arrays.coll_on, arrays.coll_list, arrays.coll_n, w, base, p)
    _touch(arrays.coll_on, arrays.coll_list, arrays.coll_n, w, base, qa)
    _touch(arrays.coll_on, arrays.coll_list, arrays.coll_n, w, base, qb)
    coll[p, 0] += fnx + sp * nx
    coll[p, 1] += fny + sp * ny
    coll[qa, 0] -= fnx / 2 + (sa * nx) / 2
    coll[qa, 1] -= fny / 2 + (sa * ny) / 2
    coll[qb, 0] -= fnx / 2 + (sb * nx) / 2
    coll[qb, 1] -= fny / 2 + (sb * ny) / 2
    tx, ty = -ny, nx
    vt = tx * u[p, 0] + ty * u[p, 1]
    if vt < 0.0:
        tx, ty, vt = -tx, -ty, -vt
    fn = math.sqrt(fnx * fnx + fny * fny)
    mu_fn = K.FRICTION_COEF * fn
    g = -K.FRICTION_CONST * mu_fn * math.tanh(vt / mu_fn)
    ffx, ffy = g * tx, g * ty
    coll[p, 0] += ffx
    coll[p, 1] += ffy
    coll[qa, 0] -= ffx / 2
    coll[qa, 1] -= ffy / 2
    coll[qb, 0] -= ffx / 2
    coll[qb, 1] -= ffy / 2
    return True


@jit
def narrow(arrays, w, buf, n, until0, dmin):
    """resolve(A, B) then resolve(B, A) (physics §5.1, 5.2, 5.4) for the ``n`` pairs in ``buf``
    (rows: cell a, cell b, candidate-list index or -1), with the certificates of listed pairs.

    ``arrays`` is the :class:`NarrowArrays` bundle. A point given a collision force is listed
    (``_touch``) so that the next substep clears only those; the collectors never pass a pair
    of two cells that cannot move. A listed pair that made no contact and none of whose
    corner tests can pass for at least ``dmin`` of motion is certified from ``until0`` on
    (``_certificates``: ``add_corner`` per corner test, ``issue`` at the end of the pair).
    """
    pos, boxes, corners, mirror, free = (
        arrays.pos,
        arrays.boxes,
        arrays.corners,
        arrays.mirror,
        arrays.free,
    )
    cert_c, ends = arrays.cert_c, arrays.ends
    stamp = arrays.stamp[w]
    contact, skip, sure, nc, dc = False, False, False, 0, 0.0
    for j in range(2 * n):
        li = buf[j // 2, 2]  # candidate-list index of the pair, -1 if not listed
        a, b = np.uint64(buf[j // 2, 0]), np.uint64(buf[j // 2, 1])
        if j % 2 == 0:
            # A self-contact pair (b, a) repeats the tests of (a, b) with the same positions
            # (physics §5.2's doubled self-contacts): if (a, b) made no contact in this substep,
            # (b, a) makes none either, and skipping it changes no number.
            contact = False
            skip = li >= 0 and 0 <= mirror[li] < li and free[mirror[li]] == stamp
            sure, nc, dc = li >= 0, 0, np.inf
        if skip:
            continue
        main, ref = (a, b) if j % 2 == 0 else (b, a)
        r0, r1 = np.uint64(corners[ref, 0]), np.uint64(corners[ref, 1])
        r2, r3 = np.uint64(corners[ref, 2]), np.uint64(corners[ref, 3])
        tlx, tly, trx, try_ = pos[r0, 0], pos[r0, 1], pos[r1, 0], pos[r1, 1]
        blx, bly, brx, bry = pos[r2, 0], pos[r2, 1], pos[r3, 0], pos[r3, 1]
        x0, x1, y0, y1 = boxes[ref, 0], boxes[ref, 1], boxes[ref, 2], boxes[ref, 3]
        for corner in range(4):
            p = np.uint64(corners[main, corner])
            if p == r0 or p == r1 or p == r2 or p == r3:  # noqa: SIM109 (scalar compares in numba)
                continue
            px, py = pos[p, 0], pos[p, 1]
            if not inside(px, py, tlx, tly, trx, try_, blx, bly, brx, bry):
                if sure:
                    sure, nc, dc = certificates.add_corner(
                        pos,
                        ends,
                        cert_c,
                        li,
                        nc,
                        dc,
                        main,
                        corner,
                        p,
                        r0,
                        r3,
                        (px, py, tlx, tly, brx, bry, x0, x1, y0, y1),
                        dmin,
                    )
                continue
            sure = False
            if respond(arrays, w, main, ref, corner, p, px, py):
                contact = True
        if j % 2 == 1 and li >= 0 and not contact:
            free[li] = stamp
            if sure:
                certificates.issue(
                    arrays.cert,
                    arrays.cert_nc,
                    arrays.cert_q,
                    cert_c,
                    arrays.pair_count,
                    mirror,
                    li,
                    until0 + dc,
                    nc,
                )
