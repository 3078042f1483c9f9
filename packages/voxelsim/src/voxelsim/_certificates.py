"""Certificates: exact proofs that a listed cell pair can make no contact for a while.

They change no number (physics §5 is applied to every pair that could touch); they let the
broad phase (``_broad.listed_pairs``) pass over a pair without the narrow phase. The rule:

- Motion bound. Each world keeps ``bound = cert_bound + cert_moved``: the largest coordinate
  change of any point in each ended epoch plus ``CERT_SLACK``, summed, plus the current
  epoch's change. By the triangle inequality over epochs, no point has moved more than
  ``bound(t) - bound(tc) + 2 moved(tc)`` in either coordinate between times ``tc`` and ``t``.
- Clearance. A pair none of whose corner tests (``_geometry.inside``, both directions) can
  pass while no point moves more than ``Dc`` from where it is now gets the certificate
  ``cert = bound(tc) - 2 moved(tc) - CERT_SLACK + Dc`` (``epoch_terms``' ``until0`` + ``Dc``),
  and the broad phase skips it while ``bound <= cert``. ``Dc`` is the least, over the
  corners, of the point's clearance from the cell's box (``box_clearance``) and from the line
  of EvoGym's ``c == 0`` quirk (``c_clearance``), or, near that line, of the gap between the
  corner's two sides and the cell (``sides_clearance``: ``c == 0`` may pass, no force can
  follow). A corner with neither is left open (up to ``CERT_C`` per pair) and checked exactly
  each substep (``open_corners_clear``). Certificates are made only with ``Dc >= dmin =
  2 moved + CERT_LIFE``, so each lasts at least ``CERT_LIFE`` of motion.
- Epochs. One ends when some point has moved ``CERT_MARGIN`` since it began
  (``_kernels._track``); the bound restarts, voiding every certificate, at each pair-list
  rebuild and past ``CERT_BOUND_MAX``. ``CERT_SLACK`` covers the rounding of the differences
  of coordinates below 1e6 in magnitude (the task worlds span ~100).

The hypothesis tests in tests/test_certificates.py check each clearance against every
allowed motion and the bound against the measured motion.
"""

from __future__ import annotations

import math

import numpy as np

from voxelsim._geometry import SIDES_AT, quirk_c, seg_gap
from voxelsim._jit import jit

CERT_SLACK = 1e-9  # rounding slack of the bounds and the motion (valid below 1e6)
CERT_LIFE = 0.0025  # least motion bound growth a new certificate must cover
CERT_BOUND_MAX = 1.0  # a world's motion bound restarts past this (new_epoch)
CERT_MARGIN = 0.0025  # motion (simulator units) that ends a certificate epoch
CERT_C = 4  # corners a certificate may leave open to an exact c == 0 check
# Clearance beyond 2D that lets a certificate drop an open corner whose two sides stay away from
# the other cell (sides_clearance): large against the rounding of intersects' parameters, small
# against the ~0.1 by which a diagonal neighbour's far sides miss the cell
SIDE_SLACK = 1e-3


@jit
def box_clearance(px, py, x0, x1, y0, y1):
    """The largest motion ``D`` (of every point, in either coordinate) under which the point
    stays outside the cell's box: half its distance outside the box (the box edges and the
    point each move at most ``D``), less ``CERT_SLACK`` for the rounding of these differences
    and of the motion. Negative for a point in the box."""
    gap = max(max(x0 - px, px - x1), max(y0 - py, py - y1))
    return (gap - CERT_SLACK) * 0.5


@jit
def c_clearance(px, py, tlx, tly, brx, bry):
    """The largest motion ``D`` under which ``c = cross(u, v)``, ``u = BR - p``, ``v = TL - p``
    (the quirk of ``_geometry.inside``), keeps its sign. Moves of at most ``D`` per coordinate
    change ``c`` by ``dBR x v + u x dTL + dp x (u - v)`` (first order: ``D (|u|_1 + |v|_1 +
    |u - v|_1) = D S``) plus ``dBR x dTL - dBR x dp - dp x dTL`` (at most ``6 D^2``), so
    ``D`` is the positive root of ``6 D^2 + S D = |c|``, less ``CERT_SLACK`` on ``|c|`` for
    its rounding (its differences round to half an ulp of the coordinates) and a relative
    1e-12 for the rounding of the root, written without cancellation."""
    ux, uy, vx, vy = brx - px, bry - py, tlx - px, tly - py
    c = quirk_c(px, py, tlx, tly, brx, bry)
    S = abs(ux) + abs(uy) + abs(vx) + abs(vy) + abs(ux - vx) + abs(uy - vy)
    r = abs(c) - CERT_SLACK
    return 2.0 * r / (S + math.sqrt(S * S + 24.0 * max(r, 0.0))) * (1.0 - 1e-12)


@jit
def sides_clearance(pos, ends, main, corner, x0, x1, y0, y1):
    """The largest motion ``D`` under which both sides of cell ``main`` at ``corner`` stay
    clear of the other cell's box (whose sides lie in it): ``_geometry.intersects`` of them with
    any side of that cell stays False, so its corner test can pass (through ``c == 0``) without a
    force following, which is what a certificate needs. Separated by ``2 D + SIDE_SLACK``, the
    moved segments stay apart by ``SIDE_SLACK``, and the segment parameters of
    ``_geometry.intersects`` (|det| >= 1e-4) stay outside [0, 1] by far more than they round."""
    gap = np.inf
    for k in range(2):
        ms = SIDES_AT[corner, k]
        a, b = np.uint64(ends[main, ms, 0]), np.uint64(ends[main, ms, 1])
        gap = min(gap, seg_gap(pos[a, 0], pos[a, 1], pos[b, 0], pos[b, 1], x0, x1, y0, y1))
    return (gap - SIDE_SLACK) * 0.5


@jit
def stays_outside(px, py, tlx, tly, brx, bry, x0, x1, y0, y1, D):
    """``_geometry.inside`` stays False while no point moves more than ``D`` in either
    coordinate (the two clearances ``add_corner`` takes apart; the tests check them this way)."""
    box = box_clearance(px, py, x0, x1, y0, y1)
    return D <= min(box, c_clearance(px, py, tlx, tly, brx, bry))


@jit
def epoch_terms(cert_bound, cert_moved, w):
    """World ``w``'s motion bound now, the ``until0`` a certificate made now adds its clearance
    to, and the least clearance ``dmin`` it may be made with (see the module docstring)."""
    moved = cert_moved[w]
    bound = cert_bound[w] + moved
    until0 = cert_bound[w] - moved - CERT_SLACK
    return bound, until0, 2.0 * moved + CERT_LIFE


@jit
def add_corner(pos, ends, cert_c, li, nc, dc, main, corner, p, tl, br, corner_box, dmin):
    """Fold one corner test that did not pass into list entry ``li``'s certificate in making.

    ``corner_box = (px, py, tlx, tly, brx, bry, x0, x1, y0, y1)``: the corner point ``p``,
    the other cell's TL and BR corners (points ``tl``, ``br``) and its box. Returns
    ``(sure, nc, dc)``: whether the pair can still be certified, its open corners so far
    (written to ``cert_c[li]``) and its clearance so far.
    """
    px, py, tlx, tly, brx, bry, x0, x1, y0, y1 = corner_box
    box = box_clearance(px, py, x0, x1, y0, y1)
    if not box >= dmin:  # (NaN: not sure)
        return False, nc, dc
    cc = c_clearance(px, py, tlx, tly, brx, bry)
    if cc < dmin:  # near c == 0: harmless if its sides stay clear of the cell
        cc = sides_clearance(pos, ends, main, corner, x0, x1, y0, y1)
    if cc >= dmin:
        return True, nc, min(dc, min(box, cc))
    if nc == cert_c.shape[1]:
        return False, nc, dc
    cert_c[li, nc, 0], cert_c[li, nc, 1], cert_c[li, nc, 2] = p, tl, br  # only c == 0 passes
    return True, nc + 1, min(dc, box)


@jit
def issue(cert, cert_nc, cert_q, cert_c, pair_count, mirror, li, until, nc):
    """Certify list entry ``li`` and its mirror (the same corner tests) up to bound ``until``.

    ``cert_q`` also gets it when the pair has nothing else to check (no open corner, not
    counted for the instability check): the broad phase passes over those four at a time.
    """
    quiet = until if nc == 0 and pair_count[li] == 0 else -1.0  # a mirror has the same count
    cert[li], cert_nc[li], cert_q[li] = until, nc, quiet
    m = mirror[li]
    if m >= 0:
        cert[m], cert_nc[m], cert_q[m] = until, nc, quiet
        for i in range(nc):
            for k in range(3):
                cert_c[m, i, k] = cert_c[li, i, k]


@jit
def open_corners_clear(pos, cert_c, cert_nc, k):
    """No open corner of list entry ``k``'s certificate lies on its line ``c == 0``."""
    for i in range(cert_nc[k]):
        p, tl, br = (
            np.uint64(cert_c[k, i, 0]),
            np.uint64(cert_c[k, i, 1]),
            np.uint64(cert_c[k, i, 2]),
        )
        if quirk_c(pos[p, 0], pos[p, 1], pos[tl, 0], pos[tl, 1], pos[br, 0], pos[br, 1]) == 0.0:
            return False
    return True


@jit
def forget(topo, st, w):
    """Void world ``w``'s certificates and restart its motion bound at 0."""
    for i in range(topo.w_pcap[w], topo.w_pcap[w + 1]):
        st.cert[i] = -1.0
        st.cert_q[i] = -1.0
    st.cert_bound[w] = 0.0
    st.cert_moved[w] = 0.0


@jit
def new_epoch(topo, st, w):
    """Start a certificate epoch of world ``w`` at the current positions (changes no result).

    The world's motion bound (``cert_bound``) grows by the ending epoch's motion
    (``cert_moved``, the largest coordinate change of a point) plus ``CERT_SLACK`` for the
    rounding of that motion and of the sum: by the triangle inequality over epochs, no point
    has moved more than ``bound(t) - bound(tc) + 2 moved(tc)`` between times ``tc`` and
    ``t``, where bound is ``cert_bound + cert_moved`` (see ``epoch_terms``). Past
    ``CERT_BOUND_MAX`` (or if not finite) the certificates are voided and the bound restarts,
    which keeps its rounding far below the slack.
    """
    st.cert_bound[w] += st.cert_moved[w] + CERT_SLACK
    if not st.cert_bound[w] <= CERT_BOUND_MAX:
        forget(topo, st, w)
    st.cert_moved[w] = 0.0
    for i in range(topo.w_dyn[w], topo.w_dyn[w + 1]):
        p = topo.dyn_pts[i]
        st.cert_pos[p, 0] = st.pos[p, 0]
        st.cert_pos[p, 1] = st.pos[p, 1]
