"""The numba kernels: one env step of many worlds (spec sections 3-5).

Each world is stepped by scalar code in exactly the spec's operation order (no fastmath), so a
world's arithmetic is the same whether it is stepped alone or in a batch; ``step_batch`` runs
the worlds of a batch in a ``prange`` loop. Python never enters the per-substep path.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from voxelsim import constants as K
from voxelsim._jit import jit, jit_parallel

_SIDES_AT = np.array([[0, 3], [0, 1], [2, 3], [2, 1]], dtype=np.int64)  # TL, TR, BL, BR


@jit
def _cell_box(pos, corners, boxes, c):
    x0 = x1 = pos[corners[c, 0], 0]
    y0 = y1 = pos[corners[c, 0], 1]
    for k in range(1, 4):
        px, py = pos[corners[c, k], 0], pos[corners[c, k], 1]
        x0 = min(x0, px)
        x1 = max(x1, px)
        y0 = min(y0, py)
        y1 = max(y1, py)
    boxes[c, 0], boxes[c, 1], boxes[c, 2], boxes[c, 3] = x0, x1, y0, y1


@jit
def _overlap(boxes, a, b):
    return not (
        boxes[a, 1] < boxes[b, 0]
        or boxes[b, 1] < boxes[a, 0]
        or boxes[a, 3] < boxes[b, 2]
        or boxes[b, 3] < boxes[a, 2]
    )


@jit
def _inside(pos, ref_corners, px, py):
    """Point-in-cell test of spec 5.3 (two triangles, boundaries inside)."""
    tlx, tly = pos[ref_corners[0], 0] - px, pos[ref_corners[0], 1] - py
    trx, try_ = pos[ref_corners[1], 0] - px, pos[ref_corners[1], 1] - py
    blx, bly = pos[ref_corners[2], 0] - px, pos[ref_corners[2], 1] - py
    brx, bry = pos[ref_corners[3], 0] - px, pos[ref_corners[3], 1] - py
    a = tlx * try_ - tly * trx
    b = trx * bry - try_ * brx
    c = brx * tly - bry * tlx
    if c * a >= 0.0 and c * b >= 0.0:
        return True
    d = tlx * bly - tly * blx
    e = blx * bry - bly * brx
    return c * d >= 0.0 and c * e >= 0.0


@jit
def _intersects(pos, p1, p2, q1, q2):
    """Segment test of spec 5.4 step 2 (|det| < 1e-4 counts as parallel)."""
    d1x, d1y = pos[p2, 0] - pos[p1, 0], pos[p2, 1] - pos[p1, 1]
    d2x, d2y = pos[q2, 0] - pos[q1, 0], pos[q2, 1] - pos[q1, 1]
    det = d2x * d1y - d1x * d2y
    if abs(det) < K.PARALLEL_EPS:
        return False
    wx, wy = pos[q1, 0] - pos[p1, 0], pos[q1, 1] - pos[p1, 1]
    t = (-d2y * wx + d2x * wy) / det
    s = (-d1y * wx + d1x * wy) / det
    return 0.0 <= t <= 1.0 and 0.0 <= s <= 1.0


@jit
def _resolve(topo, st, main, ref):
    """Contact response of the corners of ``main`` inside ``ref`` (spec 5.2, 5.4)."""
    pos, u, coll = st.pos, st.u, st.coll
    rc = topo.cell_corners[ref]
    for corner in range(4):
        p = topo.cell_corners[main, corner]
        if p == rc[0] or p == rc[1] or p == rc[2] or p == rc[3]:
            continue
        px, py = pos[p, 0], pos[p, 1]
        if not _inside(pos, rc, px, py):
            continue
        best = -1
        best_dist = 0.0
        for side in range(4):
            if not topo.cell_surface[ref, side]:
                continue
            qa, qb = topo.cell_ends[ref, side, 0], topo.cell_ends[ref, side, 1]
            hit = False
            for k in range(2):
                ms = _SIDES_AT[corner, k]
                pa, pb = topo.cell_ends[main, ms, 0], topo.cell_ends[main, ms, 1]
                hit = hit or _intersects(pos, pa, pb, qa, qb)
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
        qa, qb = topo.cell_ends[ref, best, 0], topo.cell_ends[ref, best, 1]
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


@jit
def _pair(topo, st, a, b):
    if topo.cell_static[a] and topo.cell_static[b]:
        return
    _resolve(topo, st, a, b)
    _resolve(topo, st, b, a)


@jit
def _lut_range(topo, o, x0, x1, y0, y1):
    """Rows (top first) and columns of static object ``o`` whose cells may touch a box."""
    gx, gy, h, w = topo.obj_gx[o], topo.obj_gy[o], topo.obj_h[o], topo.obj_w[o]
    if not (math.isfinite(x0) and math.isfinite(x1) and math.isfinite(y0) and math.isfinite(y1)):
        return 0, -1, 0, -1
    c0 = max(math.floor(x0 / K.CELL) - gx - 1, 0)
    c1 = min(math.floor(x1 / K.CELL) - gx + 1, w - 1)
    ylo = max(math.floor(y0 / K.CELL) - gy - 1, 0)
    yhi = min(math.floor(y1 / K.CELL) - gy + 1, h - 1)
    return h - 1 - yhi, h - 1 - ylo, c0, c1


@jit
def _static_pairs(topo, st, s_obj, d_obj, static_first):
    """Pairs of a static object and a dynamic one, in canonical (outer, inner) order."""
    boxes = st.boxes
    d0, d1 = topo.obj_surf[d_obj], topo.obj_surf[d_obj + 1]
    if d1 == d0:
        return
    w = topo.obj_w[s_obj]
    lut0 = topo.obj_lut[s_obj]
    if static_first:
        x0, x1, y0, y1 = np.inf, -np.inf, np.inf, -np.inf
        for i in range(d0, d1):
            c = topo.surf_cells[i]
            x0 = min(x0, boxes[c, 0])
            x1 = max(x1, boxes[c, 1])
            y0 = min(y0, boxes[c, 2])
            y1 = max(y1, boxes[c, 3])
        r0, r1, c0, c1 = _lut_range(topo, s_obj, x0, x1, y0, y1)
        for r in range(r0, r1 + 1):
            for cc in range(c0, c1 + 1):
                a = topo.lut[lut0 + r * w + cc]
                if a < 0:
                    continue
                for i in range(d0, d1):
                    b = topo.surf_cells[i]
                    if _overlap(boxes, a, b):
                        _pair(topo, st, a, b)
    else:
        for i in range(d0, d1):
            a = topo.surf_cells[i]
            r0, r1, c0, c1 = _lut_range(
                topo, s_obj, boxes[a, 0], boxes[a, 1], boxes[a, 2], boxes[a, 3]
            )
            for r in range(r0, r1 + 1):
                for cc in range(c0, c1 + 1):
                    b = topo.lut[lut0 + r * w + cc]
                    if b >= 0 and _overlap(boxes, a, b):
                        _pair(topo, st, a, b)


@jit
def _contacts(topo, st, w):
    """Collision forces of world ``w`` (spec 5.1) and its instability verdict (spec 5.6)."""
    for i in range(topo.w_pt[w], topo.w_pt[w + 1]):
        st.coll[i, 0] = 0.0
        st.coll[i, 1] = 0.0
    o0, o1 = topo.w_obj[w], topo.w_obj[w + 1]
    for o in range(o0, o1):
        for i in range(topo.obj_surf[o], topo.obj_surf[o + 1]):
            _cell_box(st.pos, topo.cell_corners, st.boxes, topo.surf_cells[i])
    unstable = False
    for oi in range(o0, o1):
        count = 0
        for oj in range(oi, o1):
            si, sj = topo.obj_static[oi], topo.obj_static[oj]
            if si and sj:
                continue
            if sj:
                _static_pairs(topo, st, oj, oi, False)
                continue
            if si:
                _static_pairs(topo, st, oi, oj, True)
                continue
            for ia in range(topo.obj_surf[oi], topo.obj_surf[oi + 1]):
                a = topo.surf_cells[ia]
                for ib in range(topo.obj_surf[oj], topo.obj_surf[oj + 1]):
                    b = topo.surf_cells[ib]
                    if a == b or not _overlap(st.boxes, a, b):
                        continue
                    _pair(topo, st, a, b)
                    if oi == oj:
                        dr = abs(topo.cell_rc[a, 0] - topo.cell_rc[b, 0])
                        dc = abs(topo.cell_rc[a, 1] - topo.cell_rc[b, 1])
                        if dr > 1 or dc > 1:
                            count += 1
        if topo.obj_robot[oi] and count > topo.obj_surf[oi + 1] - topo.obj_surf[oi]:
            unstable = True
    return unstable


@jit
def _forces(topo, st, w, xs, vs, out):
    """F(x, v) of spec 3.2 on the dynamic points of world ``w``, written to ``out``."""
    for i in range(topo.w_dyn[w], topo.w_dyn[w + 1]):
        p = topo.dyn_pts[i]
        out[p, 0] = 0.0
        out[p, 1] = 0.0
    for i in range(topo.w_aspr[w], topo.w_aspr[w + 1]):
        s = topo.aspr[i]
        a, b = topo.spr_a[s], topo.spr_b[s]
        dx, dy = xs[a, 0] - xs[b, 0], xs[a, 1] - xs[b, 1]
        d = math.sqrt(dx * dx + dy * dy)
        f = (d - st.rest[s]) * topo.stiff[s] / d
        out[a, 0] -= f * dx
        out[a, 1] -= f * dy
        out[b, 0] += f * dx
        out[b, 1] += f * dy
    for i in range(topo.w_dyn[w], topo.w_dyn[w + 1]):
        p = topo.dyn_pts[i]
        fx = out[p, 0] + (-K.DRAG) * vs[p, 0]
        fy = out[p, 1] + (-K.DRAG) * vs[p, 1]
        fy = fy - K.GRAVITY * K.MASS
        fx = fx + st.coll[p, 0]
        fy = fy + st.coll[p, 1]
        y = xs[p, 1]
        if y < 0.0:
            N = -K.K_PLANE * y
            fy += N
            fx += -K.PLANE_FRICTION * N * math.tanh(K.PLANE_TANH * N * vs[p, 0])
        out[p, 0] = fx
        out[p, 1] = fy


@jit
def _rk4(topo, st, w):
    """Classic RK4 over (x, v) with rest lengths and collision forces held (spec 3.2 step 3)."""
    dt = K.DT
    pos, vel, xs, vs, F, ix, iv = st.pos, st.vel, st.xs, st.vs, st.force, st.inc_x, st.inc_v
    d0, d1 = topo.w_dyn[w], topo.w_dyn[w + 1]
    for i in range(d0, d1):  # stage 1 at s = (x, v)
        p = topo.dyn_pts[i]
        xs[p, 0], xs[p, 1] = pos[p, 0], pos[p, 1]
        vs[p, 0], vs[p, 1] = vel[p, 0], vel[p, 1]
    for stage in range(4):
        _forces(topo, st, w, xs, vs, F)
        for i in range(d0, d1):
            p = topo.dyn_pts[i]
            for k in range(2):
                kx = dt * vs[p, k]
                kv = dt * (F[p, k] / K.MASS)
                if stage == 0:
                    ix[p, k] = kx
                    iv[p, k] = kv
                elif stage == 3:
                    ix[p, k] = (ix[p, k] + kx) / 6
                    iv[p, k] = (iv[p, k] + kv) / 6
                else:
                    ix[p, k] = ix[p, k] + 2 * kx
                    iv[p, k] = iv[p, k] + 2 * kv
                if stage < 2:
                    xs[p, k] = pos[p, k] + kx / 2
                    vs[p, k] = vel[p, k] + kv / 2
                elif stage == 2:
                    xs[p, k] = pos[p, k] + kx
                    vs[p, k] = vel[p, k] + kv
    for i in range(d0, d1):
        p = topo.dyn_pts[i]
        if not topo.fixed[p]:
            for k in range(2):
                pos[p, k] = pos[p, k] + ix[p, k]
                vel[p, k] = vel[p, k] + iv[p, k]


@jit
def _limit(pos, a, b, L0, hi, lo):
    """Correction vector of a length projection (spec 3.4), or (0, 0, False)."""
    dx, dy = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
    d = math.sqrt(dx * dx + dy * dy)
    if d / L0 > hi:
        f = (d - hi * L0) / (2 * d)
    elif d / L0 < lo:
        f = (d - lo * L0) / (2 * d)
    else:
        return 0.0, 0.0, False
    return dx * f, dy * f, True


@jit
def _project(topo, st, w):
    """Edge-length projection: pass A (simultaneous, all springs), pass B (rigid sides)."""
    pos, delta = st.pos, st.delta
    d0, d1 = topo.w_dyn[w], topo.w_dyn[w + 1]
    for i in range(d0, d1):
        p = topo.dyn_pts[i]
        delta[p, 0] = 0.0
        delta[p, 1] = 0.0
    moved = False
    for i in range(topo.w_aspr[w], topo.w_aspr[w + 1]):
        s = topo.aspr[i]
        a, b = topo.spr_a[s], topo.spr_b[s]
        cx, cy, hit = _limit(pos, a, b, topo.rest0[s], K.STRETCH_HI, K.STRETCH_LO)
        if not hit:
            continue
        moved = True
        if not topo.fixed[a]:
            delta[a, 0] -= K.STRETCH_CORR * cx
            delta[a, 1] -= K.STRETCH_CORR * cy
        if not topo.fixed[b]:
            delta[b, 0] += K.STRETCH_CORR * cx
            delta[b, 1] += K.STRETCH_CORR * cy
    if moved:
        for i in range(d0, d1):
            p = topo.dyn_pts[i]
            pos[p, 0] = pos[p, 0] + delta[p, 0]
            pos[p, 1] = pos[p, 1] + delta[p, 1]
    for i in range(topo.w_rig[w], topo.w_rig[w + 1]):
        cell = topo.rig_cells[i]
        for side in range(4):
            s = topo.cell_sides[cell, side]
            a, b = topo.spr_a[s], topo.spr_b[s]
            cx, cy, hit = _limit(pos, a, b, topo.rest0[s], K.RIGID_HI, K.RIGID_LO)
            if hit:
                pos[a, 0] -= K.RIGID_CORR * cx
                pos[a, 1] -= K.RIGID_CORR * cy
                pos[b, 0] += K.RIGID_CORR * cx
                pos[b, 1] += K.RIGID_CORR * cy


@jit
def _substep(topo, st, w):
    """One substep of spec 3.2; returns the instability verdict (spec 5.6)."""
    unstable = _contacts(topo, st, w)
    for i in range(topo.w_aspr[w], topo.w_aspr[w + 1]):
        s = topo.aspr[i]
        a, b = topo.spr_a[s], topo.spr_b[s]
        dx, dy = st.pos[a, 0] - st.pos[b, 0], st.pos[a, 1] - st.pos[b, 1]
        d = math.sqrt(dx * dx + dy * dy)
        st.rest[s] = d + K.RELAX * (st.goal[s] - d)
    _rk4(topo, st, w)
    _project(topo, st, w)
    for i in range(topo.w_dyn[w], topo.w_dyn[w + 1]):
        p = topo.dyn_pts[i]
        for k in range(2):
            st.u[p, k] = (st.pos[p, k] - st.pos_last[p, k]) / K.DT
            st.pos_last[p, k] = st.pos[p, k]
    return unstable


@jit
def _set_action(topo, st, w, action):
    """Goal lengths from actions: L0 x mean of the actuators touching a spring (spec 4)."""
    for i in range(topo.w_touch[w], topo.w_touch[w + 1]):
        st.goal[topo.touched[i]] = 0.0
    a0 = topo.w_act[w]
    for i in range(a0, topo.w_act[w + 1]):
        act = min(max(action[i - a0], K.ACTION_MIN), K.ACTION_MAX)
        st.goal[topo.act_springs[i, 0]] += act
        st.goal[topo.act_springs[i, 1]] += act
    for i in range(topo.w_touch[w], topo.w_touch[w + 1]):
        s = topo.touched[i]
        st.goal[s] = topo.rest0[s] * (st.goal[s] / topo.act_count[s])


@jit
def _step_world(topo, st, w, action):
    """One env step of world ``w``; True if unstable (no snapshot, counter not advanced)."""
    _set_action(topo, st, w, action)
    for _ in range(K.SUBSTEPS):
        if _substep(topo, st, w):
            return True
    st.steps[w] += 1
    for p in range(topo.w_pt[w], topo.w_pt[w + 1]):
        for k in range(2):
            st.prev_pos[p, k] = st.snap_pos[p, k]
            st.prev_vel[p, k] = st.snap_vel[p, k]
            st.snap_pos[p, k] = st.pos[p, k]
            st.snap_vel[p, k] = st.vel[p, k]
    return False


@jit_parallel
def step_batch(topo, st, actions, active, unstable):
    """Step every world ``w`` with ``active[w]`` once; ``unstable[w]`` gets the verdict."""
    for w in numba.prange(actions.shape[0]):
        if active[w]:
            unstable[w] = _step_world(topo, st, w, actions[w])
        else:
            unstable[w] = False


@jit
def reset_worlds(topo, st, mask):
    """Reset the worlds in ``mask`` to snapshot 0 (spec 3.1: positions, velocities, u = v)."""
    for w in range(mask.shape[0]):
        if not mask[w]:
            continue
        st.steps[w] = 0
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
