"""RK4 and the edge-length projection over lanes of worlds: up to four worlds of one topology,
the world index innermost.

The four envs of a body share points, springs and stiffnesses, so their stage state can sit
side by side (``NL`` = 4 doubles, one AVX register) and every spring's square root and
division is one packed instruction for all four worlds. Each lane's arithmetic is the
operation-for-operation arithmetic of ``_dynamics.rk4`` and ``_dynamics.project`` (IEEE
packed operations round like scalar ones), so a world's numbers do not depend on whether it
was stepped in a lane group.

Layout: one flat float64 buffer per group, ``NCOL`` columns of ``NL`` lanes per row; rows are
the world's dynamic points in ``dyn_pts`` order, then the fixed ends of its active springs
that are not dynamic (their positions never change). Indices are ``row * NC + col * NL +
lane``: with the row stride a compile-time constant, LLVM can tell the columns of a row
apart, which it needs to pack the four lanes (its SLP vectoriser; see ``_jit.slp``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from voxelsim import constants as K
from voxelsim._jit import jit
from voxelsim._laws import length_correction, relaxed_rest, spring_scale

NL = 4  # lanes (worlds) per group
NCOL = 18
NC = NCOL * NL  # floats per row
# columns (each x then y): stage x and v, spring force, RK4 increments of x and v, the
# substep's starting x and v, collision force, plane force terms of the stage
XS, VS, F, IX, IV, X0, V0, C, PL = 0, 2, 4, 6, 8, 10, 12, 14, 16


class LaneSprings(NamedTuple):
    """A group's active springs with lane rows as ends (``Topology.aspr_la`` / ``aspr_lb``)."""

    a: np.ndarray
    b: np.ndarray
    k: np.ndarray


class LaneProjection(NamedTuple):
    """Projection pass A's springs and pass B's rigid sides of a group, ends as lane rows."""

    a: np.ndarray
    b: np.ndarray
    L0: np.ndarray
    sure: np.ndarray  # (n, 2) squared lengths surely within bounds (_pack._sure_inside)
    rigid_a: np.ndarray
    rigid_b: np.ndarray
    rigid_L0: np.ndarray
    rigid_sure: np.ndarray


@jit
def _ix(row, col, lane):
    """Flat index of ``(row, col, lane)`` (unsigned: no negative-index wraparound)."""
    return np.uint64(row * NC + col * NL + lane)


@jit
def lanes_begin(
    LS, LR, LG, src, d0, dyn_pts, n_dyn, rest, goal, aspr, w_aspr, xtra, w_xtra, pos, vel
):
    """Start an env step: velocities, rest and goal lengths of each lane's world, and the
    positions of its fixed spring ends.

    ``src[l]`` is the world of lane ``l`` (a dead lane repeats a live world; it is computed
    and never stored). Within a step the velocities live in the lanes (nothing else reads
    them before the step ends); they and the rest lengths go back with :func:`lanes_store`.
    """
    for lane in range(NL):
        for j in range(n_dyn):
            q = np.uint64(dyn_pts[d0[lane] + j])
            LS[_ix(j, V0, lane)] = vel[q, 0]
            LS[_ix(j, V0 + 1, lane)] = vel[q, 1]
        w = src[lane]
        s0 = w_aspr[w]
        for i in range(w_aspr[w + 1] - s0):
            LR[np.uint64(i * NL + lane)] = rest[s0 + i]
            LG[np.uint64(i * NL + lane)] = goal[np.uint64(aspr[s0 + i])]
        x0 = w_xtra[w]
        for k in range(w_xtra[w + 1] - x0):
            q = np.uint64(xtra[x0 + k])
            for c in (XS, X0):  # stage 1 reads X0, the others XS
                LS[_ix(n_dyn + k, c, lane)] = pos[q, 0]
                LS[_ix(n_dyn + k, c + 1, lane)] = pos[q, 1]


@jit
def lanes_store(LS, LR, rest, s0, s1, vel, dyn_pts, d0, n_dyn, lane):
    """Write lane ``lane``'s rest lengths and velocities back to its world (``rest[s0:s1]``,
    dynamic points from ``dyn_pts[d0]``)."""
    for i in range(s1 - s0):
        rest[s0 + i] = LR[np.uint64(i * NL + lane)]
    for j in range(n_dyn):
        q = np.uint64(dyn_pts[d0 + j])
        vel[q, 0] = LS[_ix(j, V0, lane)]
        vel[q, 1] = LS[_ix(j, V0 + 1, lane)]


@jit
def _springs(springs, LR, LG, LS, relax):
    """Spring forces of physics §3.2 for four lanes; stage 1 (``relax``) relaxes the rest
    lengths first, with the same square root (as ``_dynamics.relax_spring_forces``), and reads
    the positions from X0 (stage 1's positions: XS is not written for it).

    All loads of a spring come before its stores, so the four lanes pack into vectors.
    """
    xs = X0 if relax else XS
    sa, sb, sk = springs.a, springs.b, springs.k
    for i in range(sa.shape[0]):
        a, b, k = sa[i], sb[i], sk[i]
        dx0 = LS[_ix(a, xs, 0)] - LS[_ix(b, xs, 0)]
        dx1 = LS[_ix(a, xs, 1)] - LS[_ix(b, xs, 1)]
        dx2 = LS[_ix(a, xs, 2)] - LS[_ix(b, xs, 2)]
        dx3 = LS[_ix(a, xs, 3)] - LS[_ix(b, xs, 3)]
        dy0 = LS[_ix(a, xs + 1, 0)] - LS[_ix(b, xs + 1, 0)]
        dy1 = LS[_ix(a, xs + 1, 1)] - LS[_ix(b, xs + 1, 1)]
        dy2 = LS[_ix(a, xs + 1, 2)] - LS[_ix(b, xs + 1, 2)]
        dy3 = LS[_ix(a, xs + 1, 3)] - LS[_ix(b, xs + 1, 3)]
        d0 = math.sqrt(dx0 * dx0 + dy0 * dy0)
        d1 = math.sqrt(dx1 * dx1 + dy1 * dy1)
        d2 = math.sqrt(dx2 * dx2 + dy2 * dy2)
        d3 = math.sqrt(dx3 * dx3 + dy3 * dy3)
        r = np.uint64(i * NL)
        if relax:
            r0 = relaxed_rest(d0, LG[r])
            r1 = relaxed_rest(d1, LG[r + 1])
            r2 = relaxed_rest(d2, LG[r + 2])
            r3 = relaxed_rest(d3, LG[r + 3])
            LR[r], LR[r + 1], LR[r + 2], LR[r + 3] = r0, r1, r2, r3
        else:
            r0, r1, r2, r3 = LR[r], LR[r + 1], LR[r + 2], LR[r + 3]
        f0 = spring_scale(d0, r0, k)
        f1 = spring_scale(d1, r1, k)
        f2 = spring_scale(d2, r2, k)
        f3 = spring_scale(d3, r3, k)
        LS[_ix(a, F, 0)] -= f0 * dx0
        LS[_ix(a, F, 1)] -= f1 * dx1
        LS[_ix(a, F, 2)] -= f2 * dx2
        LS[_ix(a, F, 3)] -= f3 * dx3
        LS[_ix(a, F + 1, 0)] -= f0 * dy0
        LS[_ix(a, F + 1, 1)] -= f1 * dy1
        LS[_ix(a, F + 1, 2)] -= f2 * dy2
        LS[_ix(a, F + 1, 3)] -= f3 * dy3
        LS[_ix(b, F, 0)] += f0 * dx0
        LS[_ix(b, F, 1)] += f1 * dx1
        LS[_ix(b, F, 2)] += f2 * dx2
        LS[_ix(b, F, 3)] += f3 * dx3
        LS[_ix(b, F + 1, 0)] += f0 * dy0
        LS[_ix(b, F + 1, 1)] += f1 * dy1
        LS[_ix(b, F + 1, 2)] += f2 * dy2
        LS[_ix(b, F + 1, 3)] += f3 * dy3


@jit
def _acceleration(LS, p, lane, VS):
    """F(x, v) / m of a point at its stage state (as in ``_dynamics.rk4``; stage velocity in
    column ``VS``); clears the spring force. Out of contact with the y < 0 plane its terms
    are -0.0, which added to any number leaves it unchanged, bit for bit."""
    fx = LS[_ix(p, F, lane)] + (-K.DRAG) * LS[_ix(p, VS, lane)]
    fy = LS[_ix(p, F + 1, lane)] + (-K.DRAG) * LS[_ix(p, VS + 1, lane)]
    fy = fy - K.GRAVITY * K.MASS
    fx = fx + LS[_ix(p, C, lane)]
    fy = fy + LS[_ix(p, C + 1, lane)]
    fx = fx + LS[_ix(p, PL, lane)]
    fy = fy + LS[_ix(p, PL + 1, lane)]
    LS[_ix(p, F, lane)] = 0.0
    LS[_ix(p, F + 1, lane)] = 0.0
    return fx / K.MASS, fy / K.MASS


@jit
def _plane_terms(LS, n_dyn, XS, VS):
    """The y < 0 plane's force terms at the stage state (physics §3.3; position and velocity in
    columns ``XS`` and ``VS``), -0.0 out of contact."""
    for p in range(n_dyn):
        for lane in range(NL):
            y = LS[_ix(p, XS + 1, lane)]
            if y < 0.0:
                N = -K.K_PLANE * y
                v = LS[_ix(p, VS, lane)]
                LS[_ix(p, PL, lane)] = -K.PLANE_FRICTION * N * math.tanh(K.PLANE_TANH * N * v)
                LS[_ix(p, PL + 1, lane)] = N
            else:
                LS[_ix(p, PL, lane)] = -0.0
                LS[_ix(p, PL + 1, lane)] = -0.0


@jit
def _next_stage(LS, p, lane, h, kx, ky, kvx, kvy):
    """The next stage state of a point, ``s0 + h k``; True if its y is below 0."""
    y = LS[_ix(p, X0 + 1, lane)] + ky * h
    LS[_ix(p, XS, lane)] = LS[_ix(p, X0, lane)] + kx * h
    LS[_ix(p, XS + 1, lane)] = y
    LS[_ix(p, VS, lane)] = LS[_ix(p, V0, lane)] + kvx * h
    LS[_ix(p, VS + 1, lane)] = LS[_ix(p, V0 + 1, lane)] + kvy * h
    return y < 0.0


@jit
def _first_points(LS, n_dyn):
    """Point pass of RK4 stage 1, whose state is the substep's start (X0, V0: :func:`rk4`
    copies nothing to XS and VS): the first increments and stage 2's state; returns how many
    points of stage 2 are below y = 0. ``kx / 2`` is ``kx * 0.5`` (exact)."""
    dt = K.DT
    below = 0
    for p in range(n_dyn):
        for lane in range(NL):
            ax, ay = _acceleration(LS, p, lane, V0)
            kx, ky = dt * LS[_ix(p, V0, lane)], dt * LS[_ix(p, V0 + 1, lane)]
            kvx, kvy = dt * ax, dt * ay
            LS[_ix(p, IX, lane)] = kx
            LS[_ix(p, IX + 1, lane)] = ky
            LS[_ix(p, IV, lane)] = kvx
            LS[_ix(p, IV + 1, lane)] = kvy
            below += _next_stage(LS, p, lane, 0.5, kx, ky, kvx, kvy)
    return below


@jit
def _points(LS, n_dyn, stage):
    """Point pass of RK4 stages 2-3: increments and the next stage state; returns how many
    points of the next stage are below y = 0. ``kx / 2`` is ``kx * 0.5`` (exact)."""
    dt = K.DT
    h = 0.5 if stage < 2 else 1.0
    below = 0
    for p in range(n_dyn):
        for lane in range(NL):
            ax, ay = _acceleration(LS, p, lane, VS)
            kx, ky = dt * LS[_ix(p, VS, lane)], dt * LS[_ix(p, VS + 1, lane)]
            kvx, kvy = dt * ax, dt * ay
            LS[_ix(p, IX, lane)] = LS[_ix(p, IX, lane)] + 2 * kx
            LS[_ix(p, IX + 1, lane)] = LS[_ix(p, IX + 1, lane)] + 2 * ky
            LS[_ix(p, IV, lane)] = LS[_ix(p, IV, lane)] + 2 * kvx
            LS[_ix(p, IV + 1, lane)] = LS[_ix(p, IV + 1, lane)] + 2 * kvy
            below += _next_stage(LS, p, lane, h, kx, ky, kvx, kvy)
    return below


@jit
def _last_points(LS, n_dyn):
    """Point pass of RK4 stage 4: the final increments ``(k1 + 2 k2 + 2 k3 + k4) / 6``."""
    dt = K.DT
    for p in range(n_dyn):
        for lane in range(NL):
            ax, ay = _acceleration(LS, p, lane, VS)
            kx, ky = dt * LS[_ix(p, VS, lane)], dt * LS[_ix(p, VS + 1, lane)]
            kvx, kvy = dt * ax, dt * ay
            LS[_ix(p, IX, lane)] = (LS[_ix(p, IX, lane)] + kx) / 6
            LS[_ix(p, IX + 1, lane)] = (LS[_ix(p, IX + 1, lane)] + ky) / 6
            LS[_ix(p, IV, lane)] = (LS[_ix(p, IV, lane)] + kvx) / 6
            LS[_ix(p, IV + 1, lane)] = (LS[_ix(p, IV + 1, lane)] + kvy) / 6


@jit
def _limit(LS, a, b, lane, L0, hi, lo):
    """``_dynamics._limit`` for one lane whose squared length fell outside the sure range."""
    dx = LS[_ix(a, XS, lane)] - LS[_ix(b, XS, lane)]
    dy = LS[_ix(a, XS + 1, lane)] - LS[_ix(b, XS + 1, lane)]
    return length_correction(dx, dy, dx * dx + dy * dy, L0, hi, lo)


@jit
def _sure(LS, a, b, q0, q1):
    """A bit per lane whose squared length ``a``-``b`` is surely within the projection's
    bounds (``_pack._sure_inside``); 15 when all four are."""
    m = 0
    for lane in range(NL):
        dx = LS[_ix(a, XS, lane)] - LS[_ix(b, XS, lane)]
        dy = LS[_ix(a, XS + 1, lane)] - LS[_ix(b, XS + 1, lane)]
        dd = dx * dx + dy * dy
        m |= np.int64((q0 <= dd) & (dd <= q1)) << lane
    return m


@jit
def _project(LS, proj, n_dyn, dfixed):
    """Edge-length projection (physics §3.4, as ``_dynamics.project``) on the lanes' XS columns:
    pass A over the active springs, simultaneous, with the correction of each lane summed in
    its IX columns (free after RK4); pass B over the rigid cells' sides, in order.

    ``proj`` is a :class:`LaneProjection`. Lanes whose lengths are all surely in bounds (the
    common case) cost one packed test per spring.
    """
    sa, sb, L0, qa = proj.a, proj.b, proj.L0, proj.sure
    ra, rb, rL0, rq = proj.rigid_a, proj.rigid_b, proj.rigid_L0, proj.rigid_sure
    moved = 0  # a bit per lane that pass A corrected
    for i in range(sa.shape[0]):
        a, b = sa[i], sb[i]
        sure = _sure(LS, a, b, qa[i, 0], qa[i, 1])
        if sure == 15:
            continue
        for lane in range(NL):
            if sure >> lane & 1:
                continue
            cx, cy, hit = _limit(LS, a, b, lane, L0[i], K.STRETCH_HI, K.STRETCH_LO)
            if not hit:
                continue
            if moved == 0:  # the corrections start from zero, as _dynamics.project's delta does
                for j in range(n_dyn):
                    for ln in range(NL):
                        LS[_ix(j, IX, ln)] = 0.0
                        LS[_ix(j, IX + 1, ln)] = 0.0
            moved |= 1 << lane
            if a < n_dyn and not dfixed[a]:  # rows past n_dyn are fixed
                LS[_ix(a, IX, lane)] -= K.STRETCH_CORR * cx
                LS[_ix(a, IX + 1, lane)] -= K.STRETCH_CORR * cy
            if b < n_dyn and not dfixed[b]:
                LS[_ix(b, IX, lane)] += K.STRETCH_CORR * cx
                LS[_ix(b, IX + 1, lane)] += K.STRETCH_CORR * cy
    if moved:
        for lane in range(NL):
            if moved >> lane & 1:
                for j in range(n_dyn):
                    for k in range(2):
                        x = LS[_ix(j, XS + k, lane)] + LS[_ix(j, IX + k, lane)]
                        LS[_ix(j, XS + k, lane)] = x
    for i in range(ra.shape[0]):  # pass B (its ends are dynamic: rows < n_dyn)
        a, b = ra[i], rb[i]
        sure = _sure(LS, a, b, rq[i, 0], rq[i, 1])
        if sure == 15:
            continue
        for lane in range(NL):
            if sure >> lane & 1:
                continue
            cx, cy, hit = _limit(LS, a, b, lane, rL0[i], K.RIGID_HI, K.RIGID_LO)
            if hit:
                LS[_ix(a, XS, lane)] -= K.RIGID_CORR * cx
                LS[_ix(a, XS + 1, lane)] -= K.RIGID_CORR * cy
                LS[_ix(b, XS, lane)] += K.RIGID_CORR * cx
                LS[_ix(b, XS + 1, lane)] += K.RIGID_CORR * cy


@jit
def rk4(LS, LR, LG, springs, dyn_pts, d0, dfixed, live, pos, coll, planed, in_lanes):
    """One substep's relaxation and RK4 (physics §3.2 steps 2-3) for the lanes of a group. The
    new positions go to the XS columns for :func:`project` if ``in_lanes``, else straight to
    the ``live`` lanes' worlds; the velocities stay in the lanes (see :func:`lanes_begin`).

    ``springs`` (:class:`LaneSprings`) are the active springs; ``d0[l]`` is the offset of lane
    l's world in ``dyn_pts``.
    ``planed``: the plane columns hold terms of a point in contact (else all are -0.0);
    returns the same for the next call.
    """
    n_dyn = dfixed.shape[0]
    below = 0
    for j in range(n_dyn):
        for lane in range(NL):
            q = np.uint64(dyn_pts[d0[lane] + j])
            for k in range(2):  # stage 1 reads X0 and V0
                LS[_ix(j, X0 + k, lane)] = pos[q, k]
                LS[_ix(j, C + k, lane)] = coll[q, k]
            below += pos[q, 1] < 0.0
    for stage in range(4):
        if below or planed:
            if stage == 0:
                _plane_terms(LS, n_dyn, X0, V0)
            else:
                _plane_terms(LS, n_dyn, XS, VS)
            planed = below > 0
        _springs(springs, LR, LG, LS, stage == 0)
        if stage == 0:
            below = _first_points(LS, n_dyn)
        elif stage < 3:
            below = _points(LS, n_dyn, stage)
        else:
            _last_points(LS, n_dyn)
    for j in range(n_dyn):  # x + dx and v + dv for free points
        free = not dfixed[j]
        if free:
            for lane in range(NL):
                for k in range(2):
                    v = LS[_ix(j, V0 + k, lane)] + LS[_ix(j, IV + k, lane)]
                    LS[_ix(j, V0 + k, lane)] = v
        if in_lanes:  # positions for the projection in the lanes (fixed points stay)
            for lane in range(NL):
                for k in range(2):
                    x = LS[_ix(j, X0 + k, lane)]
                    LS[_ix(j, XS + k, lane)] = x + LS[_ix(j, IX + k, lane)] if free else x
        elif free:
            for lane in range(NL):
                if live[lane]:
                    q = np.uint64(dyn_pts[d0[lane] + j])
                    for k in range(2):
                        pos[q, k] = LS[_ix(j, X0 + k, lane)] + LS[_ix(j, IX + k, lane)]
    return planed


@jit
def project(LS, proj, dyn_pts, d0, dfixed, live, pos, u, pos_last):
    """The edge-length projection (physics §3.4) after :func:`rk4` in the lanes, then the
    ``live`` lanes' positions written back to ``pos`` with their true velocities (physics §3.2
    step 5:
    ``u = (x - x_last) / dt``, x_last being the substep's start, column X0, four lanes in one
    packed division); ``proj`` as in :func:`_project`."""
    n_dyn = dfixed.shape[0]
    _project(LS, proj, n_dyn, dfixed)
    for j in range(n_dyn):
        x0, x1 = LS[_ix(j, XS, 0)], LS[_ix(j, XS, 1)]
        x2, x3 = LS[_ix(j, XS, 2)], LS[_ix(j, XS, 3)]
        y0, y1 = LS[_ix(j, XS + 1, 0)], LS[_ix(j, XS + 1, 1)]
        y2, y3 = LS[_ix(j, XS + 1, 2)], LS[_ix(j, XS + 1, 3)]
        ux0 = (x0 - LS[_ix(j, X0, 0)]) / K.DT
        ux1 = (x1 - LS[_ix(j, X0, 1)]) / K.DT
        ux2 = (x2 - LS[_ix(j, X0, 2)]) / K.DT
        ux3 = (x3 - LS[_ix(j, X0, 3)]) / K.DT
        uy0 = (y0 - LS[_ix(j, X0 + 1, 0)]) / K.DT
        uy1 = (y1 - LS[_ix(j, X0 + 1, 1)]) / K.DT
        uy2 = (y2 - LS[_ix(j, X0 + 1, 2)]) / K.DT
        uy3 = (y3 - LS[_ix(j, X0 + 1, 3)]) / K.DT
        _put(dyn_pts, d0, j, live, 0, x0, y0, ux0, uy0, pos, u, pos_last)
        _put(dyn_pts, d0, j, live, 1, x1, y1, ux1, uy1, pos, u, pos_last)
        _put(dyn_pts, d0, j, live, 2, x2, y2, ux2, uy2, pos, u, pos_last)
        _put(dyn_pts, d0, j, live, 3, x3, y3, ux3, uy3, pos, u, pos_last)


@jit
def _put(dyn_pts, d0, j, live, lane, x, y, ux, uy, pos, u, pos_last):
    """Row ``j``'s end of substep, for lane ``lane`` if it is live (see :func:`project`)."""
    if live[lane]:
        q = np.uint64(dyn_pts[d0[lane] + j])
        pos[q, 0], pos[q, 1] = x, y
        u[q, 0], u[q, 1] = ux, uy
        pos_last[q, 0], pos_last[q, 1] = x, y
