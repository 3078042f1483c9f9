"""Tests that let the kernels skip work: contact-free certificates of listed pairs
(the clearances of voxelsim._certificates: box_clearance, c_clearance, sides_clearance) and the
projection's sure-inside lengths.

A certificate lets the narrow phase skip a pair while no point has moved more than the
pair's clearance; it must never skip a corner test that could pass. The trajectories with
certificates are compared with brute force (no pair list, hence no certificates) in
test_properties.py; here the geometric bounds themselves are checked against perturbed cells.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import random_body, seeds

import voxelsim as vs
from voxelsim._broad import OpenCorners, listed_pairs
from voxelsim._certificates import CERT_C, box_clearance, sides_clearance, stays_outside
from voxelsim._geometry import SIDES_AT, inside, intersects
from voxelsim._pack import _sure_inside

coord = st.floats(-0.3, 0.3, allow_nan=False)


def _box(quad):
    return quad[:, 0].min(), quad[:, 0].max(), quad[:, 1].min(), quad[:, 1].max()


VERTICES = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T  # moves of p, TL, BR


@settings(max_examples=300)
@given(
    corners=st.lists(st.tuples(coord, coord), min_size=4, max_size=4),
    point=st.tuples(coord, coord),
    D=st.floats(1e-4, 0.05),
    seed=st.integers(0, 2**32 - 1),
)
def test_a_certified_corner_stays_outside_under_every_allowed_motion(corners, point, D, seed):
    """c = cross(BR - p, TL - p) is multilinear in the six coordinates of p, TL and BR, so it
    keeps its sign over the whole box of moves iff it does at the box's 64 vertices; there
    the perturbed point must also fail inside (with TR and BL moved at random)."""
    quad = np.array(corners) + np.array([[0, 0.1], [0.1, 0.1], [0, 0], [0.1, 0]])  # TL TR BL BR
    p = np.array(point)
    x0, x1, y0, y1 = _box(quad)
    (tlx, tly), (brx, bry) = quad[0], quad[3]
    if not stays_outside(p[0], p[1], tlx, tly, brx, bry, x0, x1, y0, y1, D):
        return
    rng = np.random.default_rng(seed)
    signs = set()
    for v in VERTICES * D:
        q = quad + np.vstack([v[2:4], rng.uniform(-D, D, (2, 2)), v[4:6]])
        pp = p + v[:2]
        u, w = q[3] - pp, q[0] - pp
        signs.add(np.sign(u[0] * w[1] - u[1] * w[0]))
        assert not inside(pp[0], pp[1], *q[0], *q[1], *q[2], *q[3])
    assert len(signs) == 1
    assert 0.0 not in signs


SIDES = np.array([[0, 1], [1, 3], [2, 3], [0, 2]])  # top, right, bottom, left (TL TR BL BR)


@settings(max_examples=300)
@given(
    main=st.lists(st.tuples(coord, coord), min_size=4, max_size=4),
    ref=st.lists(st.tuples(coord, coord), min_size=4, max_size=4),
    corner=st.integers(0, 3),
    D=st.floats(1e-4, 0.02),
    seed=st.integers(0, 2**32 - 1),
)
def test_an_open_corner_whose_sides_stay_clear_never_meets_a_side(main, ref, corner, D, seed):
    """An open corner (one that may pass inside through c == 0) is dropped from a certificate
    when both its cell's sides at it clear the other cell's box by 2D + SIDE_SLACK
    (``sides_clearance`` >= D): under every allowed motion, neither may then intersect a side
    of the other cell, so a passing corner test finds no side to push against."""
    unit = np.array([[0, 0.1], [0.1, 0.1], [0, 0], [0.1, 0]])
    qm, qr = np.array(main) * 0.5 + unit, np.array(ref) + unit
    x0, x1, y0, y1 = _box(qr)
    ends = np.zeros((1, 4, 2), dtype=np.int64)
    ends[0] = SIDES
    sides = [SIDES[s] for s in SIDES_AT[corner]]
    if sides_clearance(qm, ends, 0, corner, x0, x1, y0, y1) < D:
        return
    rng = np.random.default_rng(seed)
    for trial in range(40):
        pos = np.vstack([qm, qr]) + rng.uniform(-D, D, (8, 2))
        if trial < 16:  # extreme moves: each coordinate by D towards or away from the other
            pos += D * np.sign(rng.uniform(-1, 1, (8, 2)))
            pos = np.clip(pos, np.vstack([qm, qr]) - D, np.vstack([qm, qr]) + D)
        for a, b in sides:
            for qa, qb in SIDES + 4:
                assert not intersects(pos, a, b, qa, qb)


def test_collinear_corner_is_never_certified():
    """c == 0 passes inside's first test outside the box (EvoGym's quirk): no certificate."""
    quad = np.array([[0.1, 0.1], [0.2, 0.1], [0.1, 0.0], [0.2, 0.0]])  # TL TR BL BR
    p = (0.0, 0.2)  # on the line through TL and BR, up-left of the cell
    x0, x1, y0, y1 = _box(quad)
    assert inside(*p, *quad[0], *quad[1], *quad[2], *quad[3])
    assert not stays_outside(*p, *quad[0], *quad[3], x0, x1, y0, y1, 1e-6)


@settings(max_examples=300)
@given(
    corners=st.lists(st.tuples(coord, coord), min_size=4, max_size=4),
    t=st.floats(-3.0, 3.0),
    off=st.floats(-0.01, 0.01),
    D=st.floats(1e-4, 0.02),
    seed=st.integers(0, 2**32 - 1),
)
def test_an_open_corner_can_only_pass_through_c_zero(corners, t, off, D, seed):
    """A corner clear of the box but with a small ``c_clearance`` (near the line through TL
    and BR: the far corner of a diagonal neighbour) is certified with an exact ``c == 0``
    check left open: under every allowed motion, ``inside`` must equal that check."""
    quad = np.array(corners) + np.array([[0, 0.1], [0.1, 0.1], [0, 0], [0.1, 0]])  # TL TR BL BR
    tl, br = quad[0], quad[3]
    p = tl + t * (br - tl) + np.array([off, -off])  # on or near the diagonal's line
    x0, x1, y0, y1 = _box(quad)
    if box_clearance(p[0], p[1], x0, x1, y0, y1) < D:
        return
    rng = np.random.default_rng(seed)
    for v in [*(VERTICES * D), *rng.uniform(-D, D, (20, 6))]:
        q = quad + np.vstack([v[2:4], rng.uniform(-D, D, (2, 2)), v[4:6]])
        pp = p + v[:2]
        (tlx, tly), (brx, bry) = q[0] - pp, q[3] - pp
        c_zero = brx * tly - bry * tlx == 0.0
        assert inside(pp[0], pp[1], *q[0], *q[1], *q[2], *q[3]) == c_zero


def test_a_collinear_open_corner_sends_its_pair_to_the_narrow_phase():
    """The collector checks a certificate's open corners with ``inside``'s own arithmetic:
    off the line the pair is skipped, exactly on it the pair loses its certificate and goes to
    the narrow phase."""
    pos = np.array([[0.1, 0.1], [0.2, 0.0], [0.0, 0.2], [0.0, 0.25]])  # TL, BR, on, off the line
    boxes = np.array([[0.0, 1.0, 0.0, 1.0]] * 2)  # the two cells overlap
    pairs, pair_count = np.array([[0, 1], [0, 1]]), np.zeros(2, dtype=np.int64)
    cert_c = np.zeros((2, CERT_C, 3), dtype=np.int64)
    cert_c[0, 0], cert_c[1, 0] = (3, 0, 1), (2, 0, 1)
    cert, cert_nc = np.array([0.5, 0.5]), np.array([1, 1])
    cert_q = np.array([-1.0, -1.0])  # an open corner: never passed over unseen
    buf = np.zeros((4, 3), dtype=np.int64)
    corners = OpenCorners(pos, cert_c, cert_nc, cert_q)
    n, count, resume = listed_pairs(boxes, buf, 0, pairs, pair_count, cert, 0.25, 0, 2, corners)
    assert (n, count, resume) == (1, 0, -1)
    assert buf[0].tolist() == [0, 1, 1]
    assert cert.tolist() == [0.5, -1.0]


def test_a_certificate_ends_when_the_motion_bound_passes_it():
    """A certified pair is skipped while the world's motion bound is at most its ``cert``
    value and collected once the bound is past it."""
    pos = np.zeros((4, 2))
    boxes = np.array([[0.0, 1.0, 0.0, 1.0]] * 2)
    pairs, pair_count = np.array([[0, 1], [1, 0]]), np.zeros(2, dtype=np.int64)
    cert_c, cert_nc = np.zeros((2, CERT_C, 3), dtype=np.int64), np.zeros(2, dtype=np.int64)
    buf = np.zeros((4, 3), dtype=np.int64)
    for bound, collected in [(0.3, [1]), (0.2, []), (0.5, [0, 1])]:
        cert = np.array([0.4, 0.2])
        pc = OpenCorners(pos, cert_c, cert_nc, cert.copy())
        n, _, _ = listed_pairs(boxes, buf, 0, pairs, pair_count, cert, bound, 0, 2, pc)
        assert buf[:n, 2].tolist() == collected


@settings(max_examples=60)
@given(
    data=st.data(),
    size=st.integers(1, 13),
    bound=st.sampled_from([0.0, 0.2, 0.3, 0.5]),
    cap=st.integers(1, 6),
)
def test_passing_over_quiet_entries_four_at_a_time_changes_nothing(data, size, bound, cap):
    """``cert_q`` lets the collector pass over four quiet certified entries with one look; it
    collects the same pairs, counts and resume points as visiting every entry (``cert_q`` all
    -1), buffer-full pauses included."""
    levels = st.sampled_from([-1.0, 0.2, 0.3, 0.5])
    cert = np.array(data.draw(st.lists(levels, min_size=size, max_size=size)))
    counted = np.array(data.draw(st.lists(st.booleans(), min_size=size, max_size=size)))
    apart = data.draw(st.lists(st.booleans(), min_size=size, max_size=size))
    pos = np.zeros((4, 2))
    boxes = np.array([[0.0, 1.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [2.0, 3.0, 0.0, 1.0]])
    pairs = np.array([[0, 2] if far else [0, 1] for far in apart])
    pair_count = counted.astype(np.int64)
    cert_c = np.zeros((size, CERT_C, 3), dtype=np.int64)
    cert_nc = np.zeros(size, dtype=np.int64)
    quiet = np.where(pair_count == 0, cert, -1.0)
    runs = []
    for cert_q in (quiet, np.full(size, -1.0)):
        buf, c, got, lo = np.zeros((cap, 3), dtype=np.int64), cert.copy(), [], 0
        pc = OpenCorners(pos, cert_c, cert_nc, cert_q)
        while lo >= 0:  # resume after each full buffer, as _kernels._contacts does
            n, count, lo = listed_pairs(boxes, buf, 0, pairs, pair_count, c, bound, lo, size, pc)
            got.append((buf[:n].tolist(), count, lo))
        runs.append(got)
    assert runs[0] == runs[1]


def _bound(state) -> np.ndarray:
    """Each world's motion bound now (voxelsim._certificates.epoch_terms)."""
    return state.cert_bound + state.cert_moved


@settings(max_examples=3)
@given(seed=seeds)
def test_the_motion_bound_never_falls_short_of_the_motion(seed):
    """Certificates rest on the motion bound of ``new_epoch``: between any two env steps of
    one bound's run (no list rebuild between), no point moves more in either coordinate than
    ``bound(t) - bound(tc) + 2 moved(tc)``; with margin 0 every substep is an epoch, the
    tightest case for the rounding slack."""
    for margin in (0.005, 0.0):
        worlds = [vs.worlds.TASK_WORLDS[t](random_body(seed)) for t in ("Walker-v0", "Carrier-v0")]
        sim = vs.Simulator(worlds)
        sim._state.cert_margin[:] = margin
        rng = np.random.default_rng(seed)
        seen = [[] for _ in worlds]  # (positions, bound, moved, ref_pos) since a restart
        checked = 0
        for _ in range(40):
            sim.step(rng.uniform(0.6, 1.6, (len(worlds), sim.max_actuators)))
            bound, st_ = _bound(sim._state), sim._state
            for w in range(len(worlds)):
                x, ref = sim.positions(w), st_.ref_pos[sim._range(w, None)]
                if seen[w] and (bound[w] < seen[w][-1][1] or (ref != seen[w][-1][3]).any()):
                    seen[w] = []  # restarted: past its maximum, or a new list (new ref_pos)
                for x0, b0, m0, _ in seen[w]:
                    assert np.abs(x - x0).max() <= bound[w] - b0 + 2 * m0
                    checked += 1
                seen[w].append((x, bound[w], st_.cert_moved[w], ref.copy()))
        assert checked >= 20  # not vacuous: many intervals were compared


@settings(max_examples=4)
@given(seed=seeds, margin=st.sampled_from([0.0, 0.002, 0.02]))
def test_certificate_margin_never_changes_a_result(seed, margin):
    """Any margin is exact (0 makes nearly every epoch one substep long): trajectories equal
    the default margin's bit for bit, and certificates are in use, among them ones of
    diagonal neighbours, whose far corners lie on the line c == 0 and are left out because
    their sides stay clear (``sides_clearance``)."""
    worlds = [vs.worlds.TASK_WORLDS[t](random_body(seed)) for t in sorted(vs.worlds.TASK_WORLDS)]
    normal, other = vs.Simulator(worlds), vs.Simulator(worlds)
    other._state.cert_margin[:] = margin
    acts = np.random.default_rng(seed).uniform(0.6, 1.6, (40, len(worlds), normal.max_actuators))
    used = diagonal = 0
    rc = normal._topo.cell_rc
    in_world = np.repeat(np.arange(len(worlds)), np.diff(normal._topo.w_pcap))
    for a in acts:
        verdicts = [sim.step(a) for sim in (normal, other)]
        np.testing.assert_array_equal(verdicts[0], verdicts[1])
        for sim in (normal, other):
            sim.reset(verdicts[0])
        st_ = normal._state
        used += int((st_.cert >= 0.0).sum())  # certified at some time
        live = (st_.cert >= _bound(st_)[in_world]) & (st_.cert_nc == 0)  # no corner left open
        d = np.abs(rc[st_.pairs[live, 0]] - rc[st_.pairs[live, 1]])
        diagonal += int(((d[:, 0] == 1) & (d[:, 1] == 1)).sum())
    assert used > 0
    assert diagonal > 0  # BridgeWalker's deck has diagonal neighbours
    for w in range(len(worlds)):
        np.testing.assert_array_equal(other.positions(w), normal.positions(w))
        np.testing.assert_array_equal(other.velocities(w), normal.velocities(w))


@settings(max_examples=300)
@given(
    L0=st.floats(0.01, 1.0),
    bounds=st.sampled_from([(0.75, 1.25), (0.97, 1.03)]),
    t=st.floats(0.0, 1.0),
)
def test_sure_inside_lengths_pass_the_projection_test(L0, bounds, t):
    """The projection skips its square root and division for squared lengths in
    ``_sure_inside``'s range: those must pass physics §3.4's test ``lo <= d / L0 <= hi``."""
    lo, hi = bounds
    q_lo, q_hi = _sure_inside(np.array([L0]), lo, hi)[0]
    assert q_lo < q_hi
    for q in (q_lo, q_hi, q_lo + t * (q_hi - q_lo)):
        r = np.sqrt(q) / L0
        assert lo <= r <= hi
    # and the range is tight: just outside the bounds by 1e-8 it is left to the full test
    assert (lo * L0 * (1 - 1e-8)) ** 2 < q_lo
    assert (hi * L0 * (1 + 1e-8)) ** 2 > q_hi
