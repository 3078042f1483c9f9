"""The broad phase of physics §5.1: which cell pairs overlap, collected in canonical order.

Static objects are looked up through their grids (``static_pairs``); pairs of dynamic cells
come from a Verlet list (``build_pairs``) while it is valid, passing over certified pairs
(``_certificates``), and from a brute-force loop when the list overflowed. The collectors fill
the narrow-phase buffer ``buf`` (rows: cell a, cell b, list index or -1) and never call the
narrow phase themselves: a call that passes the narrow phase's arrays from inside these loops
made them 7x slower. When ``buf`` is full they return the index of the candidate they stopped
at (candidates are counted in loop order; a resumed call skips that many), the caller runs the
narrow phase on the buffer and calls again; -1 means done. Pairs of two cells none of whose
points can move are dropped: their forces act on points that never move (physics §5.4 step
5), so they cannot change anything.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from voxelsim import _certificates as certificates
from voxelsim import constants as K
from voxelsim._geometry import near, overlap
from voxelsim._jit import jit

PAIR_MARGIN = 0.04  # Verlet-list margin (simulator units) of the dynamic broad phase
SWEEP_MIN = 32  # surface cells of an object above which list rebuilds sweep (build_pairs)


class ObjectCells(NamedTuple):
    """Each object's surface cells and, for static objects, their grid look-up (Topology)."""

    obj_surf: np.ndarray  # (O+1,) offsets into surf_cells
    surf_cells: np.ndarray
    lut: np.ndarray
    obj_lut: np.ndarray
    obj_gx: np.ndarray
    obj_gy: np.ndarray
    obj_h: np.ndarray
    obj_w: np.ndarray
    obj_box: np.ndarray


class OpenCorners(NamedTuple):
    """What the list collector needs to check the certificates' open corners (State)."""

    pos: np.ndarray
    cert_c: np.ndarray
    cert_nc: np.ndarray
    cert_q: np.ndarray


@jit
def _lut_range(objects, o, x0, x1, y0, y1):
    """Rows (top first) and columns of static object ``o`` whose cells may touch a box."""
    gx, gy = objects.obj_gx[o], objects.obj_gy[o]
    h, w = objects.obj_h[o], objects.obj_w[o]
    if not (math.isfinite(x0) and math.isfinite(x1) and math.isfinite(y0) and math.isfinite(y1)):
        return 0, -1, 0, -1
    c0 = max(math.floor(x0 / K.CELL) - gx - 1, 0)
    c1 = min(math.floor(x1 / K.CELL) - gx + 1, w - 1)
    ylo = max(math.floor(y0 / K.CELL) - gy - 1, 0)
    yhi = min(math.floor(y1 / K.CELL) - gy + 1, h - 1)
    return h - 1 - yhi, h - 1 - ylo, c0, c1


@jit
def static_pairs(boxes, static, buf, n, objects, s_obj, d_obj, static_first, start):
    """Pairs of a static object and a dynamic one, in canonical (outer, inner) order.

    ``objects`` is the :class:`ObjectCells` bundle: the cells of a static object are looked
    up through its grid instead of scanned, and a box that
    misses the union of the static object's cell boxes (``obj_box``) overlaps none of them.
    Returns (n, resume).
    """
    obj_surf, surf_cells, lut = objects.obj_surf, objects.surf_cells, objects.lut
    obj_lut, ob = objects.obj_lut, objects.obj_box
    u0, u1, v0, v1 = ob[s_obj, 0], ob[s_obj, 1], ob[s_obj, 2], ob[s_obj, 3]
    d0, d1 = obj_surf[d_obj], obj_surf[d_obj + 1]
    if d1 == d0:
        return n, -1
    cap = buf.shape[0]
    w = objects.obj_w[s_obj]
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
        r0, r1, c0, c1 = _lut_range(objects, s_obj, x0, x1, y0, y1)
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
                    if overlap(boxes, a, b) and not (static[a] and static[b]):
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
                objects, s_obj, boxes[a, 0], boxes[a, 1], boxes[a, 2], boxes[a, 3]
            )
            for r in range(r0, r1 + 1):
                for cc in range(c0, c1 + 1):
                    b = lut[lut0 + r * w + cc]
                    if b < 0:
                        continue
                    idx += 1
                    if idx <= start:
                        continue
                    if overlap(boxes, a, b) and not (static[a] and static[b]):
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

    The window's lower end is loosened by 1e-9 against rounding; ``near`` decides."""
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
        if a == b or (static[a] and static[b]) or not near(boxes, a, b, PAIR_MARGIN):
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
def build_pairs(topo, st, w):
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
                    if a == b or (static[a] and static[b]) or not near(boxes, a, b, PAIR_MARGIN):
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
    certificates.forget(topo, st, w)
    certificates.new_epoch(topo, st, w)


@jit
def brute_pairs(boxes, static, buf, n, objects, rc, oi, oj, start):
    """All overlapping surface-cell pairs of two dynamic objects; returns (n, count, resume)."""
    obj_surf, surf_cells = objects.obj_surf, objects.surf_cells
    cap = buf.shape[0]
    count, idx = 0, 0
    for ia in range(obj_surf[oi], obj_surf[oi + 1]):
        a = surf_cells[ia]
        for ib in range(obj_surf[oj], obj_surf[oj + 1]):
            idx += 1
            if idx <= start:
                continue
            b = surf_cells[ib]
            if a == b or not overlap(boxes, a, b):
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
def listed_pairs(boxes, buf, n, pairs, pair_count, cert, bound, lo, hi, open_corners):
    """The overlapping pairs among candidate-list entries ``lo:hi``; returns (n, count, resume).

    Here the resume index is the list index itself. Pairs certified contact-free while the
    world's motion bound stays within ``cert`` (``_contact.narrow``; ``bound`` is its value
    now) only count for the instability check, once the corners their certificate left open
    (``open_corners``: :class:`OpenCorners`) are off the line ``c == 0``; a pair with such a
    corner on it loses its certificate and goes to the narrow phase. ``cert_q`` holds the
    certificates of the pairs with nothing else to check (no open corner, not counted): four
    entries at a time, those are passed over with one look each.
    """
    pos, cert_c, cert_nc = open_corners.pos, open_corners.cert_c, open_corners.cert_nc
    cert_q = open_corners.cert_q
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
                sure = certificates.open_corners_clear(pos, cert_c, cert_nc, k)
                if not sure:
                    cert[k] = -1.0
                    cert_q[k] = -1.0
                elif pair_count[k] == 0:
                    continue
            a, b = pairs[k, 0], pairs[k, 1]
            if overlap(boxes, a, b):  # the list holds no pair of two cells that cannot move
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
