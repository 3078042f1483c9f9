"""The dynamics of one world (physics §3-4): actions to goal lengths, the rest-length
relaxation with RK4, and the edge-length projection.

Each function is the operation order of docs/physics.md §3.2 and §11; the lanes
(``voxelsim._lanes``) compute the same numbers for four worlds at once, and both take the
spring and length laws from ``voxelsim._laws``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from voxelsim import constants as K
from voxelsim._jit import jit, jit_inline
from voxelsim._laws import length_correction, relaxed_rest, spring_scale


class Springs(NamedTuple):
    """The springs touching a dynamic point (``Topology.aspr`` order)."""

    a: np.ndarray  # first end
    b: np.ndarray  # second end
    k: np.ndarray  # stiffness
    rest: np.ndarray  # current rest length (State.rest)


class Relaxation(NamedTuple):
    """What the rest-length relaxation reads besides the springs."""

    spring: np.ndarray  # the batch index of each spring (into goal)
    goal: np.ndarray  # goal lengths from the actions (State.goal)


class Limits(NamedTuple):
    """Projection pass A: the same springs with their original rest lengths."""

    a: np.ndarray
    b: np.ndarray
    L0: np.ndarray
    sure: np.ndarray  # (n, 2) squared lengths surely within bounds (_pack._sure_inside)


class RigidSides(NamedTuple):
    """Projection pass B: the rigid cells and every cell's sides."""

    cells: np.ndarray  # rigid cells of the world, load and row-major order
    sides: np.ndarray  # Topology.cell_sides
    spr_a: np.ndarray
    spr_b: np.ndarray
    rest0: np.ndarray
    sure: np.ndarray  # Topology.spr_rq


class WorldView(NamedTuple):
    """One world's slices of the batch for RK4 and the projection (``views``)."""

    springs: Springs
    relaxation: Relaxation
    dyn: np.ndarray  # dynamic points
    limits: Limits
    rigid: RigidSides


# Columns of State.stage, the RK4 scratch of a point (one row per point keeps a point's stage
# state in one place: one base pointer and stride for every access, ~10 % faster than five
# (P, 2) arrays): stage position, stage velocity, force, increments of x and v.
_XS, _VS, _F, _IX, _IV = 0, 2, 4, 6, 8


@jit
def spring_forces(springs, S):
    """Add the spring forces of physics §3.2 at the stage positions to the force columns of ``S``.

    ``springs`` (:class:`Springs`) are those touching a dynamic point, in index order (a
    spring's contribution goes to a, then to b); the forces are zero on entry.
    """
    sa, sb, sk, rest = springs.a, springs.b, springs.k, springs.rest
    for i in range(sa.shape[0]):
        a, b = np.uint64(sa[i]), np.uint64(sb[i])  # unsigned: no negative-index wraparound
        dx, dy = S[a, _XS] - S[b, _XS], S[a, _XS + 1] - S[b, _XS + 1]
        d = math.sqrt(dx * dx + dy * dy)
        f = spring_scale(d, rest[i], sk[i])
        S[a, _F] -= f * dx
        S[a, _F + 1] -= f * dy
        S[b, _F] += f * dx
        S[b, _F + 1] += f * dy


@jit
def relax_spring_forces(springs, relaxation, pos, S):
    """The rest-length relaxation (physics §3.2 step 2) fused with RK4's first spring pass.

    Stage 1 evaluates the springs at the current positions, which is where the relaxation
    has just measured them, so one square root serves both; per spring the operations and
    their order are those of the two separate loops.
    """
    sa, sb, sk, rest = springs.a, springs.b, springs.k, springs.rest
    aspr, goal = relaxation.spring, relaxation.goal
    for i in range(sa.shape[0]):
        a, b = np.uint64(sa[i]), np.uint64(sb[i])
        dx, dy = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
        d = math.sqrt(dx * dx + dy * dy)
        r = relaxed_rest(d, goal[np.uint64(aspr[i])])
        rest[i] = r
        f = spring_scale(d, r, sk[i])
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
def rk4(view, coll, fixed, pos, vel, S):
    """Classic RK4 over (x, v) with rest lengths and collision forces held (physics §3.2 step 3).

    Each stage is one pass over the springs and one over the points: a point's force F(x, v)
    (springs, drag, gravity, collisions, the y < 0 plane) needs only its own stage state once
    the spring pass is done, so it is completed, used for the RK4 increments and cleared for
    the next stage in the same loop (``_stage_points``). The force columns of ``S`` are zero
    between calls. Fixed points are integrated inside the stages like any other; only the
    final increment of their x and v is dropped (physics §3.2), which is what lets a fixed anchor
    move within a substep and pull on the free points it shares springs with. ``view`` is the
    world's :class:`WorldView`.
    """
    dyn, springs = view.dyn, view.springs
    for i in range(dyn.shape[0]):  # stage 1 at s = (x, v)
        p = np.uint64(dyn[i])
        S[p, _XS], S[p, _XS + 1] = pos[p, 0], pos[p, 1]
        S[p, _VS], S[p, _VS + 1] = vel[p, 0], vel[p, 1]
    for stage in range(4):
        if stage == 0:  # xs = pos at stage 1 (points that never move keep xs = pos)
            relax_spring_forces(springs, view.relaxation, pos, S)
        else:
            spring_forces(springs, S)
        _stage_points(dyn, coll, pos, vel, S, stage)
    for i in range(dyn.shape[0]):
        p = np.uint64(dyn[i])
        if not fixed[p]:
            for k in range(2):
                pos[p, k] = pos[p, k] + S[p, _IX + k]
                vel[p, k] = vel[p, k] + S[p, _IV + k]


@jit
def _limit(pos, a, b, L0, hi, lo, sure, i):
    """Correction of a length projection (physics §3.4) of points ``a``, ``b`` (unsigned indices),
    or (0, 0, False).

    ``sure[i] = (q_lo, q_hi)``: a squared length in this range passes the test for sure
    (``_pack._sure_inside``), which spares the square root and the division.
    """
    dx, dy = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
    dd = dx * dx + dy * dy
    if sure[i, 0] <= dd <= sure[i, 1]:
        return 0.0, 0.0, False
    return length_correction(dx, dy, dd, L0, hi, lo)


@jit
def project(view, fixed, pos, delta):
    """Edge-length projection: pass A (simultaneous, all springs), pass B (rigid sides).

    ``view.limits`` (:class:`Limits`) for the springs touching a dynamic point, ``view.rigid``
    (:class:`RigidSides`) for pass B over the rigid cells in load and row-major order.
    """
    dyn, limits = view.dyn, view.limits
    sa, sb, L0, qa = limits.a, limits.b, limits.L0, limits.sure
    moved = False  # ``delta`` is zero on the dynamic points between calls
    for i in range(sa.shape[0]):
        a, b = np.uint64(sa[i]), np.uint64(sb[i])
        cx, cy, hit = _limit(pos, a, b, L0[i], K.STRETCH_HI, K.STRETCH_LO, qa, i)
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
    rigid = view.rigid
    cells, sides, spr_a, spr_b = rigid.cells, rigid.sides, rigid.spr_a, rigid.spr_b
    rest0, qb = rigid.rest0, rigid.sure
    for i in range(cells.shape[0]):
        for side in range(4):
            s = np.uint64(sides[cells[i], side])
            a, b = np.uint64(spr_a[s]), np.uint64(spr_b[s])
            cx, cy, hit = _limit(pos, a, b, rest0[s], K.RIGID_HI, K.RIGID_LO, qb, s)
            if hit:
                pos[a, 0] -= K.RIGID_CORR * cx
                pos[a, 1] -= K.RIGID_CORR * cy
                pos[b, 0] += K.RIGID_CORR * cx
                pos[b, 1] += K.RIGID_CORR * cy


@jit
def set_action(topo, st, w, action):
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
def views(topo, st, w):
    """World ``w``'s slices of the batch for RK4 and the projection (a :class:`WorldView`)."""
    s0, s1 = topo.w_aspr[w], topo.w_aspr[w + 1]
    sa, sb = topo.aspr_a[s0:s1], topo.aspr_b[s0:s1]
    return WorldView(
        springs=Springs(sa, sb, topo.aspr_k[s0:s1], st.rest[s0:s1]),
        relaxation=Relaxation(topo.aspr[s0:s1], st.goal),
        dyn=topo.dyn_pts[topo.w_dyn[w] : topo.w_dyn[w + 1]],
        limits=Limits(sa, sb, topo.aspr_L0[s0:s1], topo.aspr_q[s0:s1]),
        rigid=RigidSides(
            topo.rig_cells[topo.w_rig[w] : topo.w_rig[w + 1]],
            topo.cell_sides,
            topo.spr_a,
            topo.spr_b,
            topo.rest0,
            topo.spr_rq,
        ),
    )
