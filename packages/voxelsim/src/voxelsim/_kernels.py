"""The numba kernels: one env step of many worlds (physics §3-5).

Each world's arithmetic is exactly the operation order of docs/physics.md §3.2 and §11 (no
fastmath), so its numbers are
the same whether it is stepped alone, in a batch, or in a lane group: ``step_batch`` runs step
groups in a ``prange`` loop, a lone world through ``_step_world`` and three or four worlds of
one topology through ``_step_lanes``, whose RK4 runs in packed instructions across the worlds
(``voxelsim._lanes``) while contacts and the projection run per world through the same phase
helpers. Python never enters the per-substep path.

Performance rules followed here: arrays are taken out of the batch tuples once per env step
(reading a field of a large tuple inside a loop costs reference-count traffic on every
iteration), and the helpers of the per-substep path take explicit arrays or small tuples of
them (LLVM inlines the small ones; numba-level inlining made compiles take minutes, and is
used only for the phases both step paths call once per substep). Indices read from index
arrays are cast to ``np.uint64`` before they index: numba wraps negative signed indices,
which costs four integer operations per access and spills registers in the point and spring
loops.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from voxelsim import constants as K
from voxelsim._jit import PROFILE, cycle_counter, jit, jit_inline, jit_parallel
from voxelsim._lanes import NL, lanes_begin, lanes_store, length_correction, project, rk4

PAIR_MARGIN = 0.04  # Verlet-list margin (simulator units) of the dynamic broad phase
# Slack of the certificate bounds (_box_clearance, _c_clearance) for rounding: the differences of
# coordinates they and the motion tracking take round to half an ulp, 1.2e-10 at 1e6, so the
# bounds hold while every coordinate stays below 1e6 in magnitude (the task worlds span ~100)
CERT_SLACK = 1e-9
CERT_LIFE = 0.0025  # least motion bound growth a new certificate must cover (_contacts)
CERT_BOUND_MAX = 1.0  # a world's motion bound restarts past this (_new_epoch)
# Clearance beyond 2D that lets a certificate drop an open corner whose two sides stay away from
# the other cell (_sides_clearance): large against the rounding of _intersects' parameters, small
# against the ~0.1 by which a diagonal neighbour's far sides miss the cell
SIDE_SLACK = 1e-3
SWEEP_MIN = 32  # surface cells of an object above which list rebuilds sweep (_build_pairs)
_SIDES_AT = np.array([[0, 3], [0, 1], [2, 3], [2, 1]], dtype=np.int64)  # TL, TR, BL, BR
# State.prof columns (voxelsim._pack.PHASES)
_CLEAR, _BOXES, _LIST, _BROAD, _NARROW, _RK4, _PROJECT, _VEL, _STEP = range(9)


@jit
def _lap(prof, w, phase, t):
    """Profiling builds: add the cycles since ``t`` to ``prof[w, phase]``, return the counter.

    In normal builds ``PROFILE`` is a false constant and this is the identity on ``t``.
    """
    if PROFILE:
        now = cycle_counter()
        prof[w, phase] += now - t
        return now
    return t


# ---------------------------------------------------------------- geometry helpers


@jit
def _cell_box(pos, corners, boxes, c):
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
def _overlap(boxes, a, b):
    a, b = np.uint64(a), np.uint64(b)
    return not (
        boxes[a, 1] < boxes[b, 0]
        or boxes[b, 1] < boxes[a, 0]
        or boxes[a, 3] < boxes[b, 2]
        or boxes[b, 3] < boxes[a, 2]
    )


@jit
def _near(boxes, a, b, m):
    """Boxes of cells ``a`` and ``b`` are within ``m`` of each other in both axes."""
    a, b = np.uint64(a), np.uint64(b)
    return not (
        boxes[a, 1] + m < boxes[b, 0]
        or boxes[b, 1] + m < boxes[a, 0]
        or boxes[a, 3] + m < boxes[b, 2]
        or boxes[b, 3] + m < boxes[a, 2]
    )


@jit
def _quirk_c(px, py, tlx, tly, brx, bry):
    """``c = cross(BR - p, TL - p)``, whose exact zero makes ``_inside`` pass (EvoGym's quirk).
    One definition for ``_inside`` and ``_collinear``, which must round it alike, and for
    ``_c_clearance``'s bound."""
    return (brx - px) * (tly - py) - (bry - py) * (tlx - px)


@jit
def _inside(px, py, tlx, tly, trx, try_, blx, bly, brx, bry, x0, x1, y0, y1):
    """Point-in-cell test of physics §5.3 (two triangles, boundaries inside).

    ``c = cross(BR, TL) == 0`` passes the first triangle test whatever ``a`` and ``b`` are (an
    EvoGym quirk kept on purpose), so it is decided first; otherwise the point lies in one of
    the closed triangles only if it lies in the cell's closed bounding box ``[x0, x1] x [y0,
    y1]``, which rejects most points with four comparisons before the other cross products.
    """
    c = _quirk_c(px, py, tlx, tly, brx, bry)
    if c == 0.0:
        return True
    if px < x0 or px > x1 or py < y0 or py > y1:
        return False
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
def _box_clearance(px, py, x0, x1, y0, y1):
    """The largest motion ``D`` (of every point, in either coordinate) under which the point
    stays outside the cell's box: half its distance outside the box (the box edges and the
    point each move at most ``D``), less ``CERT_SLACK`` for the rounding of these differences
    and of the motion. Negative for a point in the box."""
    gap = max(max(x0 - px, px - x1), max(y0 - py, py - y1))
    return (gap - CERT_SLACK) * 0.5


@jit
def _c_clearance(px, py, tlx, tly, brx, bry):
    """The largest motion ``D`` under which ``c = cross(u, v)``, ``u = BR - p``, ``v = TL - p``
    (the quirk of ``_inside``), keeps its sign. Moves of at most ``D`` per coordinate change
    ``c`` by ``dBR x v + u x dTL + dp x (u - v)`` (first order: ``D (|u|_1 + |v|_1 +
    |u - v|_1) = D S``) plus ``dBR x dTL - dBR x dp - dp x dTL`` (at most ``6 D^2``), so
    ``D`` is the positive root of ``6 D^2 + S D = |c|``, less ``CERT_SLACK`` on ``|c|`` for
    its rounding (its differences round to half an ulp of the coordinates) and a relative
    1e-12 for the rounding of the root, written without cancellation."""
    ux, uy, vx, vy = brx - px, bry - py, tlx - px, tly - py
    c = _quirk_c(px, py, tlx, tly, brx, bry)
    S = abs(ux) + abs(uy) + abs(vx) + abs(vy) + abs(ux - vx) + abs(uy - vy)
    r = abs(c) - CERT_SLACK
    return 2.0 * r / (S + math.sqrt(S * S + 24.0 * max(r, 0.0))) * (1.0 - 1e-12)


@jit
def _seg_gap(ax, ay, bx, by, x0, x1, y0, y1):
    """How far segment ``a``-``b`` lies to one side of the box ``[x0, x1] x [y0, y1]``
    (negative if it meets the box's slabs on every side)."""
    gx = max(x0 - max(ax, bx), min(ax, bx) - x1)
    return max(gx, max(y0 - max(ay, by), min(ay, by) - y1))


@jit
def _sides_clearance(pos, ends, main, corner, x0, x1, y0, y1):
    """The largest motion ``D`` under which both sides of cell ``main`` at ``corner`` stay
    clear of the other cell's box (whose sides lie in it): ``_intersects`` of them with any
    side of that cell stays False, so its corner test can pass (through ``c == 0``) without a
    force following, which is what a certificate needs. Separated by ``2 D + SIDE_SLACK``, the
    moved segments stay apart by ``SIDE_SLACK``, and the segment parameters of
    ``_intersects`` (|det| >= 1e-4) stay outside [0, 1] by far more than they round."""
    gap = np.inf
    for k in range(2):
        ms = _SIDES_AT[corner, k]
        a, b = np.uint64(ends[main, ms, 0]), np.uint64(ends[main, ms, 1])
        gap = min(gap, _seg_gap(pos[a, 0], pos[a, 1], pos[b, 0], pos[b, 1], x0, x1, y0, y1))
    return (gap - SIDE_SLACK) * 0.5


@jit
def _stays_outside(px, py, tlx, tly, brx, bry, x0, x1, y0, y1, D):
    """``_inside`` stays False while no point moves more than ``D`` in either coordinate (the
    two clearances ``_narrow`` takes apart; the tests check them through this)."""
    box = _box_clearance(px, py, x0, x1, y0, y1)
    return D <= min(box, _c_clearance(px, py, tlx, tly, brx, bry))


@jit
def _collinear(pos, p, tl, br):
    """``_inside``'s first test on its own: ``c == 0`` exactly (``_quirk_c``)."""
    p, tl, br = np.uint64(p), np.uint64(tl), np.uint64(br)
    return _quirk_c(pos[p, 0], pos[p, 1], pos[tl, 0], pos[tl, 1], pos[br, 0], pos[br, 1]) == 0.0


@jit
def _intersects(pos, p1, p2, q1, q2):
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


# ---------------------------------------------------------------- contact (physics §5)


@jit
def _touch(coll_on, coll_list, coll_n, w, base, q):
    """List point ``q`` of world ``w`` (points from ``base``) as having a collision force."""
    if not coll_on[q]:
        coll_on[q] = True
        coll_list[base + coll_n[w]] = q
        coll_n[w] += 1


@jit
def _narrow(cx, w, buf, n, until0, dmin):
    """resolve(A, B) then resolve(B, A) (physics §5.1, 5.2, 5.4) for the ``n`` pairs in ``buf``.

    The broad phase only collects the overlapping pairs, in canonical order; this one loop
    applies the contact response to all of them (the body of resolve is written inline: a
    call per pair with the arrays it needs costs more than the test itself).
    ``cx = (pos, u, coll, boxes, corners, surface, ends, mirror, free, stamps, cert, cert_c,
    cert_nc, coll_on, coll_list, coll_n, w_pt, cert_q, pair_count)``; a point given a
    collision force is listed (``_touch``) so that the next substep clears only those;
    the collectors never pass a pair of two cells that cannot move.

    A listed pair none of whose corner tests can pass while no point moves more than some
    ``Dc >= dmin`` from where it is now (its clearance: the least over its corners of
    ``_box_clearance`` and ``_c_clearance``) gets a certificate, with
    its mirror: ``cert = until0 + Dc``, the value of the world's motion bound up to which the
    listed-pair collector leaves the pair out (see ``_contacts``), which changes no number.
    A corner that stays clear of the other cell's box but lies near the line through its TL and
    BR corners (diagonal neighbours, whose far corners sit on that line) can only pass through
    ``c == 0``; if its two sides stay clear of the other cell (``_sides_clearance``) that
    cannot give a force, otherwise a few such corners (up to ``cert_c.shape[1]``) go with the
    certificate (``cert_c``: point, TL, BR), and the collector checks just those.
    """
    pos, u, coll, boxes, corners, surface, ends, mirror, free, stamps, cert = cx[:11]
    cert_c, cert_nc = cx[11], cx[12]
    coll_on, coll_list, coll_n, base, cert_q = cx[13], cx[14], cx[15], cx[16][w], cx[17]
    pair_count = cx[18]
    stamp = stamps[w]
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
            if not _inside(px, py, tlx, tly, trx, try_, blx, bly, brx, bry, x0, x1, y0, y1):
                if not sure:
                    continue
                box = _box_clearance(px, py, x0, x1, y0, y1)
                if not box >= dmin:  # (NaN: not sure)
                    sure = False
                    continue
                cc = _c_clearance(px, py, tlx, tly, brx, bry)
                if cc < dmin:  # near c == 0: harmless if its sides stay clear of the cell
                    cc = _sides_clearance(pos, ends, main, corner, x0, x1, y0, y1)
                if cc >= dmin:
                    dc = min(dc, min(box, cc))
                elif nc == cert_c.shape[1]:
                    sure = False
                else:  # only c == 0 could let it pass: checked by the collector
                    cert_c[li, nc, 0], cert_c[li, nc, 1], cert_c[li, nc, 2] = p, r0, r3
                    nc += 1
                    dc = min(dc, box)
                continue
            sure = False
            best = -1
            best_dist = 0.0
            for side in range(4):
                if not surface[ref, side]:
                    continue
                qa, qb = np.uint64(ends[ref, side, 0]), np.uint64(ends[ref, side, 1])
                hit = False
                for k in range(2):
                    ms = _SIDES_AT[corner, k]
                    hit = hit or _intersects(pos, ends[main, ms, 0], ends[main, ms, 1], qa, qb)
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
                continue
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
            _touch(coll_on, coll_list, coll_n, w, base, p)
            _touch(coll_on, coll_list, coll_n, w, base, qa)
            _touch(coll_on, coll_list, coll_n, w, base, qb)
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
            contact = True
        if j % 2 == 1 and li >= 0 and not contact:
            free[li] = stamp
            if sure:
                until = until0 + dc
                # a pair and its mirror have the same cells, hence the same pair count
                quiet = until if nc == 0 and pair_count[li] == 0 else -1.0
                cert[li], cert_nc[li], cert_q[li] = until, nc, quiet
                m = mirror[li]
                if m >= 0:  # its corner tests are the same ones
                    cert[m], cert_nc[m], cert_q[m] = until, nc, quiet
                    for i in range(nc):
                        for k in range(3):
                            cert_c[m, i, k] = cert_c[li, i, k]


@jit
def _lut_range(ox, o, x0, x1, y0, y1):
    """Rows (top first) and columns of static object ``o`` whose cells may touch a box."""
    gx, gy, h, w = ox[4][o], ox[5][o], ox[6][o], ox[7][o]
    if not (math.isfinite(x0) and math.isfinite(x1) and math.isfinite(y0) and math.isfinite(y1)):
        return 0, -1, 0, -1
    c0 = max(math.floor(x0 / K.CELL) - gx - 1, 0)
    c1 = min(math.floor(x1 / K.CELL) - gx + 1, w - 1)
    ylo = max(math.floor(y0 / K.CELL) - gy - 1, 0)
    yhi = min(math.floor(y1 / K.CELL) - gy + 1, h - 1)
    return h - 1 - yhi, h - 1 - ylo, c0, c1


# The broad-phase loops below collect overlapping pairs into the narrow-phase buffer ``buf``.
# They take single arrays and never call the narrow phase themselves: a call that passes the
# narrow phase's tuple of arrays from inside these loops made them 7x slower. When ``buf`` is
# full they return the index of the candidate they stopped at (candidates are counted in loop
# order; a resumed call skips that many), the caller runs the narrow phase on the buffer and
# calls again; -1 means done. Pairs of two cells none of whose points can move are dropped:
# their forces act on points that never move (physics §5.4 step 5), so they cannot change anything.


@jit
def _static_pairs(boxes, static, buf, n, ox, s_obj, d_obj, static_first, start):
    """Pairs of a static object and a dynamic one, in canonical (outer, inner) order.

    ``ox = (obj_surf, surf_cells, lut, obj_lut, obj_gx, obj_gy, obj_h, obj_w, obj_box)``: the
    cells of a static object are looked up through its grid instead of scanned, and a box that
    misses the union of the static object's cell boxes (``obj_box``) overlaps none of them.
    Returns (n, resume).
    """
    obj_surf, surf_cells, lut, obj_lut, ob = ox[0], ox[1], ox[2], ox[3], ox[8]
    u0, u1, v0, v1 = ob[s_obj, 0], ob[s_obj, 1], ob[s_obj, 2], ob[s_obj, 3]
    d0, d1 = obj_surf[d_obj], obj_surf[d_obj + 1]
    if d1 == d0:
        return n, -1
    cap = buf.shape[0]
    w = ox[7][s_obj]
    lut0 = obj_lut[s_obj]
    idx = 0
    if static_first:
        x0, x1, y0, y1 = np.inf, -np.inf, np.inf, -np.inf
        for i in range(d0, d1):
            c = surf_cells[i]
            x0 = min(x0, boxes[c, 0])
            x1 = max(x1, boxes[c, 1])
            y0 = min(y0, boxes[c, 2])
            y1 = max(y1, boxes[c, 3])
        if x1 < u0 or u1 < x0 or y1 < v0 or v1 < y0:
            return n, -1
        r0, r1, c0, c1 = _lut_range(ox, s_obj, x0, x1, y0, y1)
        for r in range(r0, r1 + 1):
            for cc in range(c0, c1 + 1):
                a = lut[lut0 + r * w + cc]
                if a < 0:
                    continue
                for i in range(d0, d1):
                    idx += 1
                    if idx <= start:
                        continue
                    b = surf_cells[i]
                    if _overlap(boxes, a, b) and not (static[a] and static[b]):
                        if n == cap:
                            return n, idx - 1
                        buf[n, 0], buf[n, 1], buf[n, 2] = a, b, -1
                        n += 1
    else:
        for i in range(d0, d1):
            a = np.uint64(surf_cells[i])
            if boxes[a, 1] < u0 or u1 < boxes[a, 0] or boxes[a, 3] < v0 or v1 < boxes[a, 2]:
                continue
            r0, r1, c0, c1 = _lut_range(
                ox, s_obj, boxes[a, 0], boxes[a, 1], boxes[a, 2], boxes[a, 3]
            )
            for r in range(r0, r1 + 1):
                for cc in range(c0, c1 + 1):
                    b = lut[lut0 + r * w + cc]
                    if b < 0:
                        continue
                    idx += 1
                    if idx <= start:
                        continue
                    if _overlap(boxes, a, b) and not (static[a] and static[b]):
                        if n == cap:
                            return n, idx - 1
                        buf[n, 0], buf[n, 1], buf[n, 2] = a, b, -1
                        n += 1
    return n, -1


@jit
def _find_pair(pairs, lo, hi, a, b):
    """Index of pair (a, b) in ``pairs[lo:hi]``, which is sorted by (a, b); -1 if absent."""
    end = hi
    while lo < hi:
        mid = (lo + hi) // 2
        if pairs[mid, 0] < a or (pairs[mid, 0] == a and pairs[mid, 1] < b):
            lo = mid + 1
        else:
            hi = mid
    return lo if lo < end and pairs[lo, 0] == a and pairs[lo, 1] == b else -1


@jit
def _put_pair(pairs, pair_count, mirror, rc, i, a, b, robot_self):
    """List entry ``i`` := pair (a, b), counted for the instability check if it is a robot's
    self pair of cells that are not neighbours."""
    pairs[i, 0], pairs[i, 1] = a, b
    far = abs(rc[a, 0] - rc[b, 0]) > 1 or abs(rc[a, 1] - rc[b, 1]) > 1
    pair_count[i] = robot_self and far
    mirror[i] = -1


@jit
def _finite_x(boxes, surf_cells, i0, i1):
    """The boxes of surface cells ``i0:i1`` have finite x bounds."""
    for i in range(i0, i1):
        c = np.uint64(surf_cells[i])
        if not (math.isfinite(boxes[c, 0]) and math.isfinite(boxes[c, 1])):
            return False
    return True


@jit
def _sweep_order(boxes, surf_cells, j0, j1, order, keys):
    """Order the surface cells ``j0:j1`` of an object by the left edge of their boxes.

    ``order[j0:j1]`` holds offsets into ``surf_cells[j0:j1]`` from the last rebuild and is
    insertion-sorted (cells move little between rebuilds, so this is near linear); ``keys``
    gets the sorted left edges. Returns the widest box, or -1.0 if an x is not finite.
    """
    widest = 0.0
    for i in range(j0, j1):
        c = surf_cells[j0 + order[i]]
        x0, x1 = boxes[c, 0], boxes[c, 1]
        if not (math.isfinite(x0) and math.isfinite(x1)):
            return -1.0
        keys[i] = x0
        widest = max(widest, x1 - x0)
    for i in range(j0 + 1, j1):
        key, o = keys[i], order[i]
        j = i - 1
        while j >= j0 and keys[j] > key:
            keys[j + 1], order[j + 1] = keys[j], order[j]
            j -= 1
        keys[j + 1], order[j + 1] = key, o
    return widest


@jit
def _swept(boxes, static, surf_cells, a, j0, j1, order, keys, widest, cand):
    """Offsets (into ``surf_cells[j0:j1]``, ascending) of the cells whose boxes are within
    ``PAIR_MARGIN`` of cell ``a``'s, found among those whose left edges lie in the one window
    that can hold them (``_sweep_order``); written to ``cand[j0:]``, returns how many.

    The window's lower end is loosened by 1e-9 against rounding; ``_near`` decides."""
    x0 = boxes[np.uint64(a), 0] - PAIR_MARGIN - widest - 1e-9
    x1 = boxes[np.uint64(a), 1] + PAIR_MARGIN
    lo, hi = j0, j1
    while lo < hi:  # first left edge >= x0
        mid = (lo + hi) // 2
        if keys[mid] < x0:
            lo = mid + 1
        else:
            hi = mid
    n = 0
    for i in range(lo, j1):
        if keys[i] > x1:
            break
        b = surf_cells[j0 + order[i]]
        if a == b or (static[a] and static[b]) or not _near(boxes, a, b, PAIR_MARGIN):
            continue
        o = order[i]
        j = j0 + n - 1
        while j >= j0 and cand[j] > o:  # insertion: keep the offsets ascending
            cand[j + 1] = cand[j]
            j -= 1
        cand[j + 1] = o
        n += 1
    return n


@jit
def _build_pairs(topo, st, w):
    """Rebuild world ``w``'s candidate list of dynamic cell pairs (a Verlet list).

    Pairs whose boxes are within ``PAIR_MARGIN`` now are stored in canonical order (object
    pairs in load order, then row-major cells of the first object, then of the second); until
    some dynamic point has moved by more than half the margin, every pair whose boxes overlap
    is in the list, so the list visits exactly the pairs the brute-force loop would, in order.
    For an object with more than ``SWEEP_MIN`` surface cells the second cell comes from a
    sweep over its cells ordered by x (``_swept``: the same pairs, without the quadratic
    loop); with a non-finite x anywhere, every pair is tested.
    """
    base, cap = topo.w_pcap[w], topo.w_pcap[w + 1] - topo.w_pcap[w]
    o0, o1 = topo.w_obj[w], topo.w_obj[w + 1]
    surf_cells, obj_surf, boxes, rc = topo.surf_cells, topo.obj_surf, st.boxes, topo.cell_rc
    pairs, pair_count, static, mirror = st.pairs, st.pair_count, topo.cell_static, st.pair_mirror
    order, keys, cand = st.sweep_order, st.sweep_keys, st.sweep_cand
    k, seg = 0, 0
    for oi in range(o0, o1):
        for oj in range(oi, o1):
            st.pair_seg[w, seg] = k
            seg += 1
            if topo.obj_static[oi] or topo.obj_static[oj]:
                continue
            robot_self = oi == oj and topo.obj_robot[oi]
            k0 = k
            j0, j1 = obj_surf[oj], obj_surf[oj + 1]
            widest = -1.0
            if j1 - j0 > SWEEP_MIN and _finite_x(
                boxes, surf_cells, obj_surf[oi], obj_surf[oi + 1]
            ):
                widest = _sweep_order(boxes, surf_cells, j0, j1, order, keys)
            for ia in range(obj_surf[oi], obj_surf[oi + 1]):
                a = surf_cells[ia]
                if widest >= 0.0:
                    n = _swept(boxes, static, surf_cells, a, j0, j1, order, keys, widest, cand)
                    for i in range(j0, j0 + n):
                        if k < cap:
                            b = surf_cells[j0 + cand[i]]
                            _put_pair(pairs, pair_count, mirror, rc, base + k, a, b, robot_self)
                        k += 1
                    continue
                for ib in range(j0, j1):
                    b = surf_cells[ib]
                    if a == b or (static[a] and static[b]) or not _near(boxes, a, b, PAIR_MARGIN):
                        continue
                    if k < cap:
                        _put_pair(pairs, pair_count, mirror, rc, base + k, a, b, robot_self)
                    k += 1
            if oi == oj and k <= cap:  # self pairs: link (a, b) and (b, a)
                for i in range(base + k0, base + k):
                    if pairs[i, 1] < pairs[i, 0]:  # its mirror came earlier, if listed
                        j = _find_pair(pairs, base + k0, i, pairs[i, 1], pairs[i, 0])
                        if j >= 0:
                            st.pair_mirror[i] = j
                            st.pair_mirror[j] = i
    st.pair_seg[w, seg] = k
    st.overflow[w] = k > cap
    st.list_ok[w] = True
    for i in range(topo.w_dyn[w], topo.w_dyn[w + 1]):
        p = topo.dyn_pts[i]
        st.ref_pos[p, 0] = st.pos[p, 0]
        st.ref_pos[p, 1] = st.pos[p, 1]
    _forget_certificates(topo, st, w)
    _new_epoch(topo, st, w)


@jit
def _forget_certificates(topo, st, w):
    """Void world ``w``'s certificates and restart its motion bound at 0."""
    for i in range(topo.w_pcap[w], topo.w_pcap[w + 1]):
        st.cert[i] = -1.0
        st.cert_q[i] = -1.0
    st.cert_bound[w] = 0.0
    st.cert_moved[w] = 0.0


@jit
def _new_epoch(topo, st, w):
    """Start a certificate epoch of world ``w`` at the current positions (changes no result).

    The world's motion bound (``cert_bound``) grows by the ending epoch's motion
    (``cert_moved``, the largest coordinate change of a point) plus ``CERT_SLACK`` for the
    rounding of that motion and of the sum: by the triangle inequality over epochs, no point
    has moved more than ``bound(t) - bound(tc) + 2 moved(tc)`` between times ``tc`` and
    ``t``, where bound is ``cert_bound + cert_moved`` (see ``_contacts``). Past
    ``CERT_BOUND_MAX`` (or if not finite) the certificates are voided and the bound restarts,
    which keeps its rounding far below the slack.
    """
    st.cert_bound[w] += st.cert_moved[w] + CERT_SLACK
    if not st.cert_bound[w] <= CERT_BOUND_MAX:
        _forget_certificates(topo, st, w)
    st.cert_moved[w] = 0.0
    for i in range(topo.w_dyn[w], topo.w_dyn[w + 1]):
        p = topo.dyn_pts[i]
        st.cert_pos[p, 0] = st.pos[p, 0]
        st.cert_pos[p, 1] = st.pos[p, 1]


@jit
def _brute_pairs(boxes, static, buf, n, ox, rc, oi, oj, start):
    """All overlapping surface-cell pairs of two dynamic objects; returns (n, count, resume)."""
    obj_surf, surf_cells = ox[0], ox[1]
    cap = buf.shape[0]
    count, idx = 0, 0
    for ia in range(obj_surf[oi], obj_surf[oi + 1]):
        a = surf_cells[ia]
        for ib in range(obj_surf[oj], obj_surf[oj + 1]):
            idx += 1
            if idx <= start:
                continue
            b = surf_cells[ib]
            if a == b or not _overlap(boxes, a, b):
                continue
            if not (static[a] and static[b]):
                if n == cap:
                    return n, count, idx - 1
                buf[n, 0], buf[n, 1], buf[n, 2] = a, b, -1
                n += 1
            if oi == oj and (abs(rc[a, 0] - rc[b, 0]) > 1 or abs(rc[a, 1] - rc[b, 1]) > 1):
                count += 1
    return n, count, -1


@jit
def _listed_pairs(boxes, buf, n, pairs, pair_count, cert, bound, lo, hi, pc):
    """The overlapping pairs among candidate-list entries ``lo:hi``; returns (n, count, resume).

    Here the resume index is the list index itself. Pairs certified contact-free while the
    world's motion bound stays within ``cert`` (``_narrow``; ``bound`` is its value now) only
    count for the instability check, once the corners their certificate left open
    (``pc = (pos, cert_c, cert_nc, cert_q)``) are off the line ``c == 0``; a pair with such a
    corner on it loses its certificate and goes to the narrow phase. ``cert_q`` holds the
    certificates of the pairs with nothing else to check (no open corner, not counted): four
    entries at a time, those are passed over with one look each.
    """
    pos, cert_c, cert_nc, cert_q = pc
    cap = buf.shape[0]
    count = 0
    k0 = lo
    while k0 < hi:
        k1 = min(k0 + 4, hi)
        if k1 - k0 == 4:
            quiet = (bound <= cert_q[k0]) & (bound <= cert_q[k0 + 1])
            quiet &= (bound <= cert_q[k0 + 2]) & (bound <= cert_q[k0 + 3])
            if quiet:
                k0 = k1
                continue
        for k in range(k0, k1):
            sure = bound <= cert[k]
            if sure:
                for i in range(cert_nc[k]):
                    if _collinear(pos, cert_c[k, i, 0], cert_c[k, i, 1], cert_c[k, i, 2]):
                        sure = False
                if not sure:
                    cert[k] = -1.0
                    cert_q[k] = -1.0
                elif pair_count[k] == 0:
                    continue
            a, b = pairs[k, 0], pairs[k, 1]
            if _overlap(boxes, a, b):  # the list holds no pair of two cells that cannot move
                if sure:
                    count += pair_count[k]
                    continue
                if n == cap:
                    return n, count, k
                buf[n, 0], buf[n, 1], buf[n, 2] = a, b, k
                n += 1
                count += pair_count[k]
        k0 = k1
    return n, count, -1


# ---------------------------------------------------------------- dynamics (physics §3)


# Columns of State.stage, the RK4 scratch of a point (one row per point keeps a point's stage
# state in one place: one base pointer and stride for every access, ~10 % faster than five
# (P, 2) arrays): stage position, stage velocity, force, increments of x and v.
_XS, _VS, _F, _IX, _IV = 0, 2, 4, 6, 8


@jit
def _spring_forces(sp, S):
    """Add the spring forces of physics §3.2 at the stage positions to the force columns of ``S``.

    ``sp = (a, b, k, rest)`` for the springs touching a dynamic point, in index order (a
    spring's contribution goes to a, then to b); the forces are zero on entry.
    """
    sa, sb, sk, rest = sp
    for i in range(sa.shape[0]):
        a, b = np.uint64(sa[i]), np.uint64(sb[i])  # unsigned: no negative-index wraparound
        dx, dy = S[a, _XS] - S[b, _XS], S[a, _XS + 1] - S[b, _XS + 1]
        d = math.sqrt(dx * dx + dy * dy)
        f = (d - rest[i]) * sk[i] / d
        S[a, _F] -= f * dx
        S[a, _F + 1] -= f * dy
        S[b, _F] += f * dx
        S[b, _F + 1] += f * dy


@jit
def _relax_spring_forces(sp, relax, pos, S):
    """The rest-length relaxation (physics §3.2 step 2) fused with RK4's first spring pass.

    Stage 1 evaluates the springs at the current positions, which is where the relaxation
    has just measured them, so one square root serves both; per spring the operations and
    their order are those of the two separate loops. ``relax = (aspr, goal)``.
    """
    sa, sb, sk, rest = sp
    aspr, goal = relax
    for i in range(sa.shape[0]):
        a, b = np.uint64(sa[i]), np.uint64(sb[i])
        dx, dy = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
        d = math.sqrt(dx * dx + dy * dy)
        r = d + K.RELAX * (goal[np.uint64(aspr[i])] - d)
        rest[i] = r
        f = (d - r) * sk[i] / d
        S[a, _F] -= f * dx
        S[a, _F + 1] -= f * dy
        S[b, _F] += f * dx
        S[b, _F + 1] += f * dy


@jit
def _force(S, coll, p):
    """F(x, v) of point ``p`` at its stage state (springs, drag, gravity, collisions, the
    y < 0 plane; physics §3.2-3.3), and its spring force cleared for the next stage."""
    fx = S[p, _F] + (-K.DRAG) * S[p, _VS]
    fy = S[p, _F + 1] + (-K.DRAG) * S[p, _VS + 1]
    fy = fy - K.GRAVITY * K.MASS
    fx = fx + coll[p, 0]
    fy = fy + coll[p, 1]
    y = S[p, _XS + 1]
    if y < 0.0:
        N = -K.K_PLANE * y
        fy += N
        fx += -K.PLANE_FRICTION * N * math.tanh(K.PLANE_TANH * N * S[p, _VS])
    S[p, _F] = 0.0
    S[p, _F + 1] = 0.0
    return fx, fy


@jit
def _slopes(S, coll, p):
    """RK4 slopes of point ``p`` at its stage state: ``k_x = dt v``, ``k_v = dt F / m``."""
    fx, fy = _force(S, coll, p)
    dt = K.DT
    return dt * S[p, _VS], dt * S[p, _VS + 1], dt * (fx / K.MASS), dt * (fy / K.MASS)


@jit
def _stage_points(dyn, coll, pos, vel, S, stage):
    """Point pass of RK4 stage ``stage``: the increments and the next stage's state.

    One loop per kind of stage, so that no loop tests the stage per point (a loop that did
    cost about twice as much); the slopes are ``_slopes``' in every stage.
    """
    if stage == 0:
        for i in range(dyn.shape[0]):
            p = np.uint64(dyn[i])
            kx, ky, kvx, kvy = _slopes(S, coll, p)
            S[p, _IX], S[p, _IX + 1], S[p, _IV], S[p, _IV + 1] = kx, ky, kvx, kvy
            S[p, _XS], S[p, _XS + 1] = pos[p, 0] + kx / 2, pos[p, 1] + ky / 2
            S[p, _VS], S[p, _VS + 1] = vel[p, 0] + kvx / 2, vel[p, 1] + kvy / 2
    elif stage < 3:
        h = 0.5 if stage == 1 else 1.0  # s0 + k/2 for stage 3, s0 + k for stage 4 (exact)
        for i in range(dyn.shape[0]):
            p = np.uint64(dyn[i])
            kx, ky, kvx, kvy = _slopes(S, coll, p)
            S[p, _IX] = S[p, _IX] + 2 * kx
            S[p, _IX + 1] = S[p, _IX + 1] + 2 * ky
            S[p, _IV] = S[p, _IV] + 2 * kvx
            S[p, _IV + 1] = S[p, _IV + 1] + 2 * kvy
            S[p, _XS], S[p, _XS + 1] = pos[p, 0] + kx * h, pos[p, 1] + ky * h
            S[p, _VS], S[p, _VS + 1] = vel[p, 0] + kvx * h, vel[p, 1] + kvy * h
    else:
        for i in range(dyn.shape[0]):
            p = np.uint64(dyn[i])
            kx, ky, kvx, kvy = _slopes(S, coll, p)
            S[p, _IX] = (S[p, _IX] + kx) / 6
            S[p, _IX + 1] = (S[p, _IX + 1] + ky) / 6
            S[p, _IV] = (S[p, _IV] + kvx) / 6
            S[p, _IV + 1] = (S[p, _IV + 1] + kvy) / 6


@jit
def _rk4(sp, relax, pts, fixed, live, S):
    """Classic RK4 over (x, v) with rest lengths and collision forces held (physics §3.2 step 3).

    Each stage is one pass over the springs and one over the points: a point's force F(x, v)
    (springs, drag, gravity, collisions, the y < 0 plane) needs only its own stage state once
    the spring pass is done, so it is completed, used for the RK4 increments and cleared for
    the next stage in the same loop (``_stage_points``). The force columns of ``S`` are zero
    between calls. Fixed points are integrated inside the stages like any other; only the
    final increment of their x and v is dropped (physics §3.2), which is what lets a fixed anchor
    move within a substep and pull on the free points it shares springs with.
    """
    dyn, coll = pts
    pos, vel = live
    for i in range(dyn.shape[0]):  # stage 1 at s = (x, v)
        p = np.uint64(dyn[i])
        S[p, _XS], S[p, _XS + 1] = pos[p, 0], pos[p, 1]
        S[p, _VS], S[p, _VS + 1] = vel[p, 0], vel[p, 1]
    for stage in range(4):
        if stage == 0:  # xs = pos at stage 1 (points that never move keep xs = pos)
            _relax_spring_forces(sp, relax, pos, S)
        else:
            _spring_forces(sp, S)
        _stage_points(dyn, coll, pos, vel, S, stage)
    for i in range(dyn.shape[0]):
        p = np.uint64(dyn[i])
        if not fixed[p]:
            for k in range(2):
                pos[p, k] = pos[p, k] + S[p, _IX + k]
                vel[p, k] = vel[p, k] + S[p, _IV + k]


@jit
def _limit(pos, a, b, L0, hi, lo, q):
    """Correction of a length projection (physics §3.4) of points ``a``, ``b`` (unsigned indices),
    or (0, 0, False).

    ``q = (q_lo, q_hi)``: a squared length in this range passes the test for sure
    (``_pack._sure_inside``), which spares the square root and the division.
    """
    dx, dy = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
    dd = dx * dx + dy * dy
    if q[0] <= dd <= q[1]:
        return 0.0, 0.0, False
    return length_correction(dx, dy, dd, L0, hi, lo)


@jit
def _project(sp0, dyn, fixed, pos, delta, rigid):
    """Edge-length projection: pass A (simultaneous, all springs), pass B (rigid sides).

    ``sp0 = (a, b, L0, q)`` of the springs touching a dynamic point; ``rigid = (cells, sides,
    spr_a, spr_b, rest0, q)`` for pass B over the rigid cells in load and row-major order.
    """
    sa, sb, L0, qa = sp0
    moved = False  # ``delta`` is zero on the dynamic points between calls
    for i in range(sa.shape[0]):
        a, b = np.uint64(sa[i]), np.uint64(sb[i])
        cx, cy, hit = _limit(pos, a, b, L0[i], K.STRETCH_HI, K.STRETCH_LO, qa[i])
        if not hit:
            continue
        moved = True
        if not fixed[a]:
            delta[a, 0] -= K.STRETCH_CORR * cx
            delta[a, 1] -= K.STRETCH_CORR * cy
        if not fixed[b]:
            delta[b, 0] += K.STRETCH_CORR * cx
            delta[b, 1] += K.STRETCH_CORR * cy
    if moved:
        for i in range(dyn.shape[0]):
            p = np.uint64(dyn[i])
            pos[p, 0] = pos[p, 0] + delta[p, 0]
            pos[p, 1] = pos[p, 1] + delta[p, 1]
            delta[p, 0] = 0.0
            delta[p, 1] = 0.0
    cells, sides, spr_a, spr_b, rest0, qb = rigid
    for i in range(cells.shape[0]):
        for side in range(4):
            s = np.uint64(sides[cells[i], side])
            a, b = np.uint64(spr_a[s]), np.uint64(spr_b[s])
            cx, cy, hit = _limit(pos, a, b, rest0[s], K.RIGID_HI, K.RIGID_LO, qb[s])
            if hit:
                pos[a, 0] -= K.RIGID_CORR * cx
                pos[a, 1] -= K.RIGID_CORR * cy
                pos[b, 0] += K.RIGID_CORR * cx
                pos[b, 1] += K.RIGID_CORR * cy


@jit
def _set_action(topo, st, w, action):
    """Goal lengths from actions: L0 x mean of the actuators touching a spring (physics §4)."""
    goal, touched, springs, rest0 = st.goal, topo.touched, topo.act_springs, topo.rest0
    for i in range(topo.w_touch[w], topo.w_touch[w + 1]):
        goal[touched[i]] = 0.0
    a0 = topo.w_act[w]
    for i in range(a0, topo.w_act[w + 1]):
        act = min(max(action[i - a0], K.ACTION_MIN), K.ACTION_MAX)
        goal[springs[i, 0]] += act
        goal[springs[i, 1]] += act
    for i in range(topo.w_touch[w], topo.w_touch[w + 1]):
        s = touched[i]
        goal[s] = rest0[s] * (goal[s] / topo.act_count[s])


@jit_inline
def _views(topo, st, w):
    """World ``w``'s slices for RK4 and the projection: ``(sp, relax, dyn, sp0, rigid)``."""
    s0, s1 = topo.w_aspr[w], topo.w_aspr[w + 1]
    sa, sb = topo.aspr_a[s0:s1], topo.aspr_b[s0:s1]
    sp = (sa, sb, topo.aspr_k[s0:s1], st.rest[s0:s1])
    sp0 = (sa, sb, topo.aspr_L0[s0:s1], topo.aspr_q[s0:s1])
    rigid = (
        topo.rig_cells[topo.w_rig[w] : topo.w_rig[w + 1]],
        topo.cell_sides,
        topo.spr_a,
        topo.spr_b,
        topo.rest0,
        topo.spr_rq,
    )
    dyn = topo.dyn_pts[topo.w_dyn[w] : topo.w_dyn[w + 1]]
    return sp, (topo.aspr[s0:s1], st.goal), dyn, sp0, rigid


@jit_inline
def _bind(topo, st):
    """The batch arrays of the per-substep phases, taken out of the big tuples once per step:
    ``cx`` for the narrow phase, ``ox`` for static objects, ``lx`` for the broad phase and
    ``vx`` for the end of a substep."""
    pos, u, coll = st.pos, st.u, st.coll
    cx = (
        pos,
        u,
        coll,
        st.boxes,
        topo.cell_corners,
        topo.cell_surface,
        topo.cell_ends,
        st.pair_mirror,
        st.pair_free,
        st.stamp,
        st.cert,
        st.cert_c,
        st.cert_nc,
        st.coll_on,
        st.coll_list,
        st.coll_n,
        topo.w_pt,
        st.cert_q,
        st.pair_count,
    )
    ox = (
        topo.obj_surf,
        topo.surf_cells,
        topo.lut,
        topo.obj_lut,
        topo.obj_gx,
        topo.obj_gy,
        topo.obj_h,
        topo.obj_w,
        topo.obj_box,
    )
    lx = (
        st.boxes,
        topo.cell_static,
        topo.cell_rc,
        st.pairs,
        st.pair_count,
        st.pair_seg,
        st.cert,
        topo.obj_static,
        topo.obj_robot,
        topo.obj_surf,
        st.narrow,
        topo.w_obj,
        topo.w_pcap,
        st.cert_bound,
        st.cert_moved,
        st.overflow,
    )
    vx = (u, st.pos_last, st.ref_pos, st.cert_pos, st.list_ok, st.cert_margin, st.cert_moved)
    return cx, ox, lx, vx


@jit_inline
def _prepare(cx, w, p0, dyn_surf, s0, s1, prof, t):
    """Start a substep of world ``w``: new stamp, collision forces cleared (only the points
    the last narrow phase gave one are not zero), moving boxes."""
    pos, coll, boxes, corners, stamp = cx[0], cx[2], cx[3], cx[4], cx[9]
    coll_on, coll_list, coll_n = cx[13], cx[14], cx[15]
    stamp[w] += 1  # new substep: no pair is known to be contact-free yet
    for i in range(p0, p0 + coll_n[w]):
        q = np.uint64(coll_list[i])
        coll[q, 0] = 0.0
        coll[q, 1] = 0.0
        coll_on[q] = False
    coll_n[w] = 0
    t = _lap(prof, w, _CLEAR, t)
    for i in range(s0, s1):
        _cell_box(pos, corners, boxes, dyn_surf[i])
    return _lap(prof, w, _BOXES, t)


@jit_inline
def _contacts(cx, ox, lx, w, prof, t):
    """Collision forces of world ``w`` from the current state (physics §5) once its pair list is
    valid; returns (the instability verdict, t)."""
    boxes, static, rc, pairs, pair_count, pair_seg, cert = lx[:7]
    obj_static, obj_robot, obj_surf, narrow, w_obj, w_pcap = lx[7:13]
    cert_bound, cert_moved, overflows = lx[13:]
    buf = narrow[w]
    pc = (cx[0], cx[11], cx[12], cx[17])
    o0, o1, base = w_obj[w], w_obj[w + 1], w_pcap[w]
    # The world's motion bound now (_new_epoch). A certificate made now with clearance Dc
    # holds while the bound stays within until0 + Dc (no point has moved more than Dc since;
    # CERT_SLACK covers the rounding of this epoch's motion); dmin makes each last for at
    # least CERT_LIFE of motion.
    moved = cert_moved[w]
    bound = cert_bound[w] + moved
    until0 = cert_bound[w] - moved - CERT_SLACK
    dmin = 2.0 * moved + CERT_LIFE
    overflow = overflows[w]
    unstable = False
    seg, n = 0, 0
    for oi in range(o0, o1):
        count = 0
        for oj in range(oi, o1):
            si, sj = obj_static[oi], obj_static[oj]
            lo, hi = base + pair_seg[w, seg], base + pair_seg[w, seg + 1]
            resume = lo if not (si or sj or overflow) else 0
            while resume >= 0 and not (si and sj):
                if n == buf.shape[0]:
                    t = _lap(prof, w, _BROAD, t)
                    _narrow(cx, w, buf, n, until0, dmin)
                    t = _lap(prof, w, _NARROW, t)
                    n = 0
                c = 0
                if sj:
                    n, resume = _static_pairs(boxes, static, buf, n, ox, oj, oi, False, resume)
                elif si:
                    n, resume = _static_pairs(boxes, static, buf, n, ox, oi, oj, True, resume)
                elif overflow:
                    n, c, resume = _brute_pairs(boxes, static, buf, n, ox, rc, oi, oj, resume)
                else:
                    n, c, resume = _listed_pairs(
                        boxes, buf, n, pairs, pair_count, cert, bound, resume, hi, pc
                    )
                count += c
            seg += 1
        if obj_robot[oi] and count > obj_surf[oi + 1] - obj_surf[oi]:
            unstable = True
    t = _lap(prof, w, _BROAD, t)
    _narrow(cx, w, buf, n, until0, dmin)
    return unstable, _lap(prof, w, _NARROW, t)


@jit_inline
def _track(dyn, pos, vx, w, velocities, prof, t):
    """End a substep of world ``w`` after its projection: true velocities (physics §3.2 step 5;
    unless
    ``velocities`` is False: the lanes' projection made them), motion tracking for the pair
    list and the certificates. Returns (True if a new certificate epoch must start, t)."""
    u, pos_last, ref_pos, cert_pos, list_ok, cert_margin, cert_moved = vx
    # one running maximum per coordinate: four independent chains instead of two twice as
    # long. numba's max keeps the running value when the new one is NaN, so a point that is
    # no longer finite is caught by ``probe`` (x * 0 + y * 0: NaN once it has been NaN or inf)
    mx, my, cx_, cy, probe = 0.0, 0.0, 0.0, 0.0, 0.0
    for i in range(dyn.shape[0]):
        p = np.uint64(dyn[i])
        if velocities:
            for k in range(2):
                u[p, k] = (pos[p, k] - pos_last[p, k]) / K.DT
                pos_last[p, k] = pos[p, k]
        x, y = pos[p, 0], pos[p, 1]
        mx = max(mx, abs(x - ref_pos[p, 0]))
        my = max(my, abs(y - ref_pos[p, 1]))
        cx_ = max(cx_, abs(x - cert_pos[p, 0]))
        cy = max(cy, abs(y - cert_pos[p, 1]))
        probe += x * 0.0 + y * 0.0
    moved, moved_c = max(mx, my), max(cx_, cy)
    finite = probe == 0.0
    if not (moved <= 0.5 * PAIR_MARGIN and finite):  # a NaN box is near everything
        list_ok[w] = False
    cert_moved[w] = moved_c
    return not (moved_c <= cert_margin[w] and finite), t


@jit
def _snapshot(topo, st, w):
    """A completed env step: count it and keep the current and previous snapshots."""
    st.steps[w] += 1
    for p in range(topo.w_pt[w], topo.w_pt[w + 1]):
        for k in range(2):
            st.prev_pos[p, k] = st.snap_pos[p, k]
            st.prev_vel[p, k] = st.snap_vel[p, k]
            st.snap_pos[p, k] = st.pos[p, k]
            st.snap_vel[p, k] = st.vel[p, k]


@jit
def _step_world(topo, st, w, action):
    """One env step of world ``w``; True if unstable (no snapshot, counter not advanced)."""
    prof = st.prof
    t = cycle_counter() if PROFILE else np.uint64(0)
    _set_action(topo, st, w, action)
    views = _views(topo, st, w)
    sp, relax, dyn = views[0], views[1], views[2]
    pos, vel, coll, fixed, delta = st.pos, st.vel, st.coll, topo.fixed, st.delta
    cx, ox, lx, vx = _bind(topo, st)
    p0 = topo.w_pt[w]
    dyn_surf, s0, s1 = topo.dyn_surf, topo.w_dsurf[w], topo.w_dsurf[w + 1]
    list_ok, stage = st.list_ok, st.stage
    t = _lap(prof, w, _STEP, t)
    for _ in range(K.SUBSTEPS):
        # 1. collision forces from the current state (physics §5) and the instability verdict
        t = _prepare(cx, w, p0, dyn_surf, s0, s1, prof, t)
        if not list_ok[w]:
            _build_pairs(topo, st, w)
        t = _lap(prof, w, _LIST, t)
        unstable, t = _contacts(cx, ox, lx, w, prof, t)
        # 2-4. rest-length relaxation with RK4, then the edge-length projection
        _rk4(sp, relax, (dyn, coll), fixed, (pos, vel), stage)
        t = _lap(prof, w, _RK4, t)
        _project(views[3], dyn, fixed, pos, delta, views[4])
        t = _lap(prof, w, _PROJECT, t)
        # 5. true velocities; track motion for the pair list and the certificates
        renew, t = _track(dyn, pos, vx, w, True, prof, t)
        if renew:
            _new_epoch(topo, st, w)
        t = _lap(prof, w, _VEL, t)
        # 6. instability ends the step at once (physics §3.1)
        if unstable:
            return True
    _snapshot(topo, st, w)
    _lap(prof, w, _STEP, t)
    return False


@jit
def _share(prof, ws, live, n_live, phase, t):
    """Profiling builds: ``_lap`` for a phase of a lane group, shared by its live worlds."""
    if PROFILE and n_live > 0:
        now = cycle_counter()
        for lane in range(NL):
            if live[lane]:
                prof[ws[lane], phase] += (now - t) // np.uint64(n_live)
        return now
    return t


@jit
def _step_lanes(topo, st, g, actions, active, unstable):
    """One env step of the worlds of lane group ``g`` (identical topologies, voxelsim._lanes):
    each world's contact phase and projection run alone, the group's RK4 in lanes. Every
    world gets the numbers ``_step_world`` would give it; ``unstable`` gets the verdicts."""
    prof = st.prof
    t = cycle_counter() if PROFILE else np.uint64(0)
    ws, live, unst, src = topo.g_w[g], st.g_live[g], st.g_unst[g], st.g_src[g]
    n_live, first = 0, -1
    for lane in range(NL):
        live[lane] = lane < topo.g_n[g] and active[ws[lane]]
        if lane < topo.g_n[g]:
            unstable[ws[lane]] = False
        if live[lane]:
            n_live += 1
            first = lane if first < 0 else first
    if n_live == 0:
        return
    d0 = st.g_d0[g]
    for lane in range(NL):
        src[lane] = ws[lane] if live[lane] else ws[first]
        d0[lane] = topo.w_dyn[src[lane]]
        if live[lane]:
            _set_action(topo, st, ws[lane], actions[ws[lane]])
    LS = st.lanes[topo.g_ls[g] : topo.g_ls[g + 1]]
    LR = st.lane_rest[topo.g_lr[g] : topo.g_lr[g + 1]]
    LG = st.lane_goal[topo.g_lr[g] : topo.g_lr[g + 1]]
    w0 = ws[first]
    n_dyn = topo.w_dyn[w0 + 1] - topo.w_dyn[w0]
    dfixed = topo.dyn_fixed[topo.w_dyn[w0] : topo.w_dyn[w0 + 1]]
    s0, s1 = topo.w_aspr[w0], topo.w_aspr[w0 + 1]
    lsp = (topo.aspr_la[s0:s1], topo.aspr_lb[s0:s1], topo.aspr_k[s0:s1])
    r0, r1 = 4 * topo.w_rig[w0], 4 * topo.w_rig[w0 + 1]
    proj = (
        lsp[0],
        lsp[1],
        topo.aspr_L0[s0:s1],
        topo.aspr_q[s0:s1],
        topo.rig_la[r0:r1],
        topo.rig_lb[r0:r1],
        topo.rig_L0[r0:r1],
        topo.rig_q[r0:r1],
    )
    pos, vel, coll = st.pos, st.vel, st.coll
    rest, w_aspr, dyn_pts, w_dyn = st.rest, topo.w_aspr, topo.dyn_pts, topo.w_dyn
    lanes_begin(
        LS,
        LR,
        LG,
        src,
        d0,
        dyn_pts,
        n_dyn,
        rest,
        st.goal,
        topo.aspr,
        w_aspr,
        topo.xtra,
        topo.w_xtra,
        (pos, vel),
    )
    cx, ox, lx, vx = _bind(topo, st)
    w_pt, dyn_surf, w_dsurf, list_ok = topo.w_pt, topo.dyn_surf, topo.w_dsurf, st.list_ok
    planed, in_lanes = st.g_plane[g], topo.g_lproj[g]
    t = _share(prof, ws, live, n_live, _STEP, t)
    for _ in range(K.SUBSTEPS):
        for lane in range(NL):
            if not live[lane]:
                continue
            w = ws[lane]
            p0, c0, c1 = w_pt[w], w_dsurf[w], w_dsurf[w + 1]
            t = _prepare(cx, w, p0, dyn_surf, c0, c1, prof, t)
            if not list_ok[w]:
                _build_pairs(topo, st, w)
            t = _lap(prof, w, _LIST, t)
            unst[lane], t = _contacts(cx, ox, lx, w, prof, t)
        planed = rk4(LS, LR, LG, lsp, dyn_pts, d0, dfixed, live, pos, coll, planed, in_lanes)
        t = _share(prof, ws, live, n_live, _RK4, t)
        if in_lanes:
            project(LS, proj, dyn_pts, d0, dfixed, live, pos, st.u, st.pos_last)
        else:  # a group too big for the L1 cache: projection per world
            for lane in range(NL):
                if live[lane]:
                    v = _views(topo, st, ws[lane])
                    _project(v[3], v[2], topo.fixed, pos, st.delta, v[4])
        t = _share(prof, ws, live, n_live, _PROJECT, t)
        for lane in range(NL):
            if not live[lane]:
                continue
            w = ws[lane]
            renew, t = _track(dyn_pts[w_dyn[w] : w_dyn[w + 1]], pos, vx, w, not in_lanes, prof, t)
            if renew:
                _new_epoch(topo, st, w)
            t = _lap(prof, w, _VEL, t)
            if unst[lane]:  # instability ends this world's step at once (physics §3.1)
                unstable[w] = True
                live[lane] = False
                n_live -= 1
                lanes_store(
                    LS, LR, rest, w_aspr[w], w_aspr[w + 1], vel, dyn_pts, d0[lane], n_dyn, lane
                )
        if n_live == 0:
            break
    st.g_plane[g] = planed
    for lane in range(NL):
        if live[lane]:
            w = ws[lane]
            lanes_store(
                LS, LR, rest, w_aspr[w], w_aspr[w + 1], vel, dyn_pts, d0[lane], n_dyn, lane
            )
            _snapshot(topo, st, w)
    _share(prof, ws, live, n_live, _STEP, t)


@jit_parallel
def step_batch(topo, st, actions, active, unstable):
    """Step every world ``w`` with ``active[w]`` once; ``unstable[w]`` gets the verdict.

    Worlds run in step groups (``Topology.g_w``): a lane group together, any other world
    alone. Returns -1, or ``w * actions.shape[1] + i`` for the first non-finite action of an
    existing actuator (``i`` < world ``w``'s actuator count), in which case nothing is stepped.
    """
    for w in range(actions.shape[0]):
        for i in range(topo.w_act[w + 1] - topo.w_act[w]):
            if not math.isfinite(actions[w, i]):
                return w * actions.shape[1] + i
    for g in numba.prange(topo.g_n.shape[0]):
        if topo.g_lanes[g]:
            _step_lanes(topo, st, g, actions, active, unstable)
        else:
            w = topo.g_w[g, 0]
            if active[w]:
                unstable[w] = _step_world(topo, st, w, actions[w])
            else:
                unstable[w] = False
    return -1


@jit
def reset_worlds(topo, st, mask):
    """Reset the worlds in ``mask`` to snapshot 0 (physics §3.1: positions, velocities, u = v)."""
    for w in range(mask.shape[0]):
        if not mask[w]:
            continue
        st.steps[w] = 0
        st.list_ok[w] = False
        for p in range(topo.w_pt[w], topo.w_pt[w + 1]):
            for k in range(2):
                st.pos[p, k] = st.init_pos[p, k]
                st.vel[p, k] = 0.0
                st.pos_last[p, k] = st.init_pos[p, k]
                st.u[p, k] = 0.0
                st.snap_pos[p, k] = st.init_pos[p, k]
                st.snap_vel[p, k] = 0.0
                st.prev_pos[p, k] = st.init_pos[p, k]
                st.prev_vel[p, k] = 0.0
