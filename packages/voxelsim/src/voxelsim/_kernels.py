"""The step kernels: one env step of many worlds (physics §3-5), composed from the phases.

Each world's arithmetic is exactly the operation order of docs/physics.md §3.2 and §11 (no
fastmath), so its numbers are the same whether it is stepped alone, in a batch, or in a lane
group, on one thread or many: ``step_batch`` runs step groups in a ``prange`` loop
(``step_serial`` in a plain one), a lone world through ``_step_world`` and three or four
worlds of one topology through ``_step_lanes``, whose RK4 and (for groups that fit the L1
cache) projection run in packed instructions across the worlds (``voxelsim._lanes``) while
contacts run per world through the same phase helpers.
Python never enters the per-substep path.

The phases live in their own modules: ``_broad`` (which cell pairs overlap), ``_contact`` (the
contact response), ``_certificates`` (which pairs cannot touch for a while), ``_dynamics``
(actions, relaxation, RK4, projection), ``_lanes`` (the same for four worlds at once),
``_geometry`` and ``_laws`` (the shared tests and laws).

Performance rules followed here: arrays are taken out of the batch tuples once per env step
into named bundles (``_bind``; reading a field of a large tuple inside a loop costs
reference-count traffic on every iteration), and the helpers of the per-substep path take
explicit arrays or small bundles of them (LLVM inlines the small ones; numba-level inlining
made compiles take minutes, and is used only for the phases both step paths call once per
substep). Indices read from index arrays are cast to ``np.uint64`` before they index: numba
wraps negative signed indices, which costs four integer operations per access and spills
registers in the point and spring loops.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from voxelsim import _certificates as certificates
from voxelsim import _dynamics, _lanes
from voxelsim import constants as K
from voxelsim._broad import (
    PAIR_MARGIN,
    ObjectCells,
    OpenCorners,
    brute_pairs,
    build_pairs,
    listed_pairs,
    static_pairs,
)
from voxelsim._contact import NarrowArrays, narrow
from voxelsim._geometry import cell_box
from voxelsim._jit import (
    PROFILE,
    call_group_stepper,
    call_world_stepper,
    cycle_counter,
    jit,
    jit_inline,
    jit_parallel,
)

NL = _lanes.NL
# State.prof columns (voxelsim._pack.PHASES)
_CLEAR, _BOXES, _LIST, _BROAD, _NARROW, _RK4, _PROJECT, _VEL, _STEP = range(9)


class BroadArrays(NamedTuple):
    """The arrays of the contact phase besides the narrow phase's (``_contacts``)."""

    boxes: np.ndarray
    cell_static: np.ndarray
    cell_rc: np.ndarray
    pairs: np.ndarray
    pair_count: np.ndarray
    pair_seg: np.ndarray
    cert: np.ndarray
    obj_static: np.ndarray
    obj_robot: np.ndarray
    obj_surf: np.ndarray
    narrow: np.ndarray  # State.narrow: the narrow-phase buffers
    w_obj: np.ndarray
    w_pcap: np.ndarray
    cert_bound: np.ndarray
    cert_moved: np.ndarray
    overflow: np.ndarray


class TrackArrays(NamedTuple):
    """The arrays of the end of a substep (``_track``)."""

    u: np.ndarray
    pos_last: np.ndarray
    ref_pos: np.ndarray
    cert_pos: np.ndarray
    list_ok: np.ndarray
    cert_margin: np.ndarray
    cert_moved: np.ndarray


class Bundles(NamedTuple):
    """Everything the per-substep phases read, bound once per env step (``_bind``)."""

    narrow: NarrowArrays
    objects: ObjectCells
    broad: BroadArrays
    track: TrackArrays
    open_corners: OpenCorners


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


@jit_inline
def _bind(topo, st):
    """The batch arrays of the per-substep phases, taken out of the big tuples once per step."""
    pos, u = st.pos, st.u
    return Bundles(
        narrow=NarrowArrays(
            pos=pos,
            u=u,
            coll=st.coll,
            boxes=st.boxes,
            corners=topo.cell_corners,
            surface=topo.cell_surface,
            ends=topo.cell_ends,
            mirror=st.pair_mirror,
            free=st.pair_free,
            stamp=st.stamp,
            cert=st.cert,
            cert_c=st.cert_c,
            cert_nc=st.cert_nc,
            coll_on=st.coll_on,
            coll_list=st.coll_list,
            coll_n=st.coll_n,
            w_pt=topo.w_pt,
            cert_q=st.cert_q,
            pair_count=st.pair_count,
        ),
        objects=ObjectCells(
            obj_surf=topo.obj_surf,
            surf_cells=topo.surf_cells,
            lut=topo.lut,
            obj_lut=topo.obj_lut,
            obj_gx=topo.obj_gx,
            obj_gy=topo.obj_gy,
            obj_h=topo.obj_h,
            obj_w=topo.obj_w,
            obj_box=topo.obj_box,
        ),
        broad=BroadArrays(
            boxes=st.boxes,
            cell_static=topo.cell_static,
            cell_rc=topo.cell_rc,
            pairs=st.pairs,
            pair_count=st.pair_count,
            pair_seg=st.pair_seg,
            cert=st.cert,
            obj_static=topo.obj_static,
            obj_robot=topo.obj_robot,
            obj_surf=topo.obj_surf,
            narrow=st.narrow,
            w_obj=topo.w_obj,
            w_pcap=topo.w_pcap,
            cert_bound=st.cert_bound,
            cert_moved=st.cert_moved,
            overflow=st.overflow,
        ),
        track=TrackArrays(
            u=u,
            pos_last=st.pos_last,
            ref_pos=st.ref_pos,
            cert_pos=st.cert_pos,
            list_ok=st.list_ok,
            cert_margin=st.cert_margin,
            cert_moved=st.cert_moved,
        ),
        open_corners=OpenCorners(pos=pos, cert_c=st.cert_c, cert_nc=st.cert_nc, cert_q=st.cert_q),
    )


@jit_inline
def _prepare(arrays, w, p0, dyn_surf, s0, s1, prof, t):
    """Start a substep of world ``w``: new stamp, collision forces cleared (only the points
    the last narrow phase gave one are not zero), moving boxes (``arrays``: NarrowArrays)."""
    pos, coll, boxes, corners = arrays.pos, arrays.coll, arrays.boxes, arrays.corners
    coll_on, coll_list, coll_n = arrays.coll_on, arrays.coll_list, arrays.coll_n
    arrays.stamp[w] += 1  # new substep: no pair is known to be contact-free yet
    for i in range(p0, p0 + coll_n[w]):
        q = np.uint64(coll_list[i])
        coll[q, 0] = 0.0
        coll[q, 1] = 0.0
        coll_on[q] = False
    coll_n[w] = 0
    t = _lap(prof, w, _CLEAR, t)
    for i in range(s0, s1):
        cell_box(pos, corners, boxes, dyn_surf[i])
    return _lap(prof, w, _BOXES, t)


@jit_inline
def _contacts(bundles, w, prof, t):
    """Collision forces of world ``w`` from the current state (physics §5) once its pair list is
    valid; returns (the instability verdict, t)."""
    broad, objects = bundles.broad, bundles.objects
    boxes, static, rc, pairs, pair_count = (
        broad.boxes,
        broad.cell_static,
        broad.cell_rc,
        broad.pairs,
        broad.pair_count,
    )
    pair_seg, cert, obj_static, obj_robot, obj_surf = (
        broad.pair_seg,
        broad.cert,
        broad.obj_static,
        broad.obj_robot,
        broad.obj_surf,
    )
    buf = broad.narrow[w]
    o0, o1, base = broad.w_obj[w], broad.w_obj[w + 1], broad.w_pcap[w]
    bound, until0, dmin = certificates.epoch_terms(broad.cert_bound, broad.cert_moved, w)
    overflow = broad.overflow[w]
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
                    narrow(bundles.narrow, w, buf, n, until0, dmin)
                    t = _lap(prof, w, _NARROW, t)
                    n = 0
                c = 0
                if sj:
                    n, resume = static_pairs(boxes, static, buf, n, objects, oj, oi, False, resume)
                elif si:
                    n, resume = static_pairs(boxes, static, buf, n, objects, oi, oj, True, resume)
                elif overflow:
                    n, c, resume = brute_pairs(boxes, static, buf, n, objects, rc, oi, oj, resume)
                else:
                    n, c, resume = listed_pairs(
                        boxes,
                        buf,
                        n,
                        pairs,
                        pair_count,
                        cert,
                        bound,
                        resume,
                        hi,
                        bundles.open_corners,
                    )
                count += c
            seg += 1
        if obj_robot[oi] and count > obj_surf[oi + 1] - obj_surf[oi]:
            unstable = True
    t = _lap(prof, w, _BROAD, t)
    narrow(bundles.narrow, w, buf, n, until0, dmin)
    return unstable, _lap(prof, w, _NARROW, t)


@jit_inline
def _track(dyn, pos, arrays, w, velocities, prof, t):
    """End a substep of world ``w`` after its projection: true velocities (physics §3.2 step 5;
    unless ``velocities`` is False: the lanes' projection made them), motion tracking for the pair
    list and the certificates (``arrays``: TrackArrays). Returns (True if a new certificate
    epoch must start, t)."""
    u, pos_last, ref_pos, cert_pos = arrays.u, arrays.pos_last, arrays.ref_pos, arrays.cert_pos
    list_ok, cert_margin, cert_moved = arrays.list_ok, arrays.cert_margin, arrays.cert_moved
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
    _dynamics.set_action(topo, st, w, action)
    view = _dynamics.views(topo, st, w)
    pos, vel, coll, fixed, delta = st.pos, st.vel, st.coll, topo.fixed, st.delta
    bundles = _bind(topo, st)
    p0 = topo.w_pt[w]
    dyn_surf, s0, s1 = topo.dyn_surf, topo.w_dsurf[w], topo.w_dsurf[w + 1]
    list_ok, stage = st.list_ok, st.stage
    t = _lap(prof, w, _STEP, t)
    for _ in range(K.SUBSTEPS):
        # 1. collision forces from the current state (physics §5) and the instability verdict
        t = _prepare(bundles.narrow, w, p0, dyn_surf, s0, s1, prof, t)
        if not list_ok[w]:
            build_pairs(topo, st, w)
        t = _lap(prof, w, _LIST, t)
        unstable, t = _contacts(bundles, w, prof, t)
        # 2-4. rest-length relaxation with RK4, then the edge-length projection
        _dynamics.rk4(view, coll, fixed, pos, vel, stage)
        t = _lap(prof, w, _RK4, t)
        _dynamics.project(view, fixed, pos, delta)
        t = _lap(prof, w, _PROJECT, t)
        # 5. true velocities; track motion for the pair list and the certificates
        renew, t = _track(view.dyn, pos, bundles.track, w, True, prof, t)
        if renew:
            certificates.new_epoch(topo, st, w)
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
    each world's contact phase runs alone, the group's RK4 in lanes, and so does its projection
    unless the group is too large for the L1 cache (``Topology.g_lproj``). Every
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
            _dynamics.set_action(topo, st, ws[lane], actions[ws[lane]])
    LS = st.lanes[topo.g_ls[g] : topo.g_ls[g + 1]]
    LR = st.lane_rest[topo.g_lr[g] : topo.g_lr[g + 1]]
    LG = st.lane_goal[topo.g_lr[g] : topo.g_lr[g + 1]]
    w0 = ws[first]
    n_dyn = topo.w_dyn[w0 + 1] - topo.w_dyn[w0]
    dfixed = topo.dyn_fixed[topo.w_dyn[w0] : topo.w_dyn[w0 + 1]]
    s0, s1 = topo.w_aspr[w0], topo.w_aspr[w0 + 1]
    lsp = _lanes.LaneSprings(topo.aspr_la[s0:s1], topo.aspr_lb[s0:s1], topo.aspr_k[s0:s1])
    r0, r1 = 4 * topo.w_rig[w0], 4 * topo.w_rig[w0 + 1]
    proj = _lanes.LaneProjection(
        a=lsp.a,
        b=lsp.b,
        L0=topo.aspr_L0[s0:s1],
        sure=topo.aspr_q[s0:s1],
        rigid_a=topo.rig_la[r0:r1],
        rigid_b=topo.rig_lb[r0:r1],
        rigid_L0=topo.rig_L0[r0:r1],
        rigid_sure=topo.rig_q[r0:r1],
    )
    pos, vel, coll = st.pos, st.vel, st.coll
    rest, w_aspr, dyn_pts, w_dyn = st.rest, topo.w_aspr, topo.dyn_pts, topo.w_dyn
    _lanes.lanes_begin(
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
        pos,
        vel,
    )
    bundles = _bind(topo, st)
    w_pt, dyn_surf, w_dsurf, list_ok = topo.w_pt, topo.dyn_surf, topo.w_dsurf, st.list_ok
    planed, in_lanes = st.g_plane[g], topo.g_lproj[g]
    t = _share(prof, ws, live, n_live, _STEP, t)
    for _ in range(K.SUBSTEPS):
        for lane in range(NL):
            if not live[lane]:
                continue
            w = ws[lane]
            p0, c0, c1 = w_pt[w], w_dsurf[w], w_dsurf[w + 1]
            t = _prepare(bundles.narrow, w, p0, dyn_surf, c0, c1, prof, t)
            if not list_ok[w]:
                build_pairs(topo, st, w)
            t = _lap(prof, w, _LIST, t)
            unst[lane], t = _contacts(bundles, w, prof, t)
        planed = _lanes.rk4(
            LS, LR, LG, lsp, dyn_pts, d0, dfixed, live, pos, coll, planed, in_lanes
        )
        t = _share(prof, ws, live, n_live, _RK4, t)
        if in_lanes:
            _lanes.project(LS, proj, dyn_pts, d0, dfixed, live, pos, st.u, st.pos_last)
        else:  # a group too big for the L1 cache: projection per world
            for lane in range(NL):
                if live[lane]:
                    view = _dynamics.views(topo, st, ws[lane])
                    _dynamics.project(view, topo.fixed, pos, st.delta)
        t = _share(prof, ws, live, n_live, _PROJECT, t)
        for lane in range(NL):
            if not live[lane]:
                continue
            w = ws[lane]
            dyn = dyn_pts[w_dyn[w] : w_dyn[w + 1]]
            renew, t = _track(dyn, pos, bundles.track, w, not in_lanes, prof, t)
            if renew:
                certificates.new_epoch(topo, st, w)
            t = _lap(prof, w, _VEL, t)
            if unst[lane]:  # instability ends this world's step at once (physics §3.1)
                unstable[w] = True
                live[lane] = False
                n_live -= 1
                _lanes.lanes_store(
                    LS, LR, rest, w_aspr[w], w_aspr[w + 1], vel, dyn_pts, d0[lane], n_dyn, lane
                )
        if n_live == 0:
            break
    st.g_plane[g] = planed
    for lane in range(NL):
        if live[lane]:
            w = ws[lane]
            _lanes.lanes_store(
                LS, LR, rest, w_aspr[w], w_aspr[w + 1], vel, dyn_pts, d0[lane], n_dyn, lane
            )
            _snapshot(topo, st, w)
    _share(prof, ws, live, n_live, _STEP, t)


@jit
def first_bad_action(topo, actions):
    """-1, or ``w * actions.shape[1] + i`` for the first non-finite action of an existing
    actuator (``i`` < world ``w``'s actuator count)."""
    for w in range(actions.shape[0]):
        for i in range(topo.w_act[w + 1] - topo.w_act[w]):
            if not math.isfinite(actions[w, i]):
                return w * actions.shape[1] + i
    return -1


@jit_inline
def _step_group(topo, st, g, actions, active, unstable, lanes_address, world_address):
    """Step group ``g``: a lane group together, any other world alone."""
    if topo.g_lanes[g]:
        call_group_stepper(lanes_address, topo, st, np.uint64(g), actions, active, unstable)
    else:
        w = topo.g_w[g, 0]
        if active[w]:
            unstable[w] = call_world_stepper(world_address, topo, st, w, actions[w])
        else:
            unstable[w] = False


@jit_parallel
def step_batch(topo, st, actions, active, unstable, lanes_address, world_address):
    """Step every world ``w`` with ``active[w]`` once, its step groups (``Topology.g_w``) in
    numba's threads; ``unstable[w]`` gets the verdict. Returns ``first_bad_action``, and
    steps nothing unless it is -1.

    ``lanes_address`` and ``world_address`` are the compiled :func:`_step_lanes` and
    :func:`_step_world` (``voxelsim._sim._step_entry``), called through those addresses:
    called by name, numba would link their whole code into this function and LLVM would
    generate it again here, twice (the parallel loop's own function and this one). An
    address is a plain integer argument, so the call costs nothing to set up and the kernel
    stays cacheable.
    """
    bad = first_bad_action(topo, actions)
    if bad >= 0:
        return bad
    for g in numba.prange(topo.g_n.shape[0]):
        _step_group(topo, st, g, actions, active, unstable, lanes_address, world_address)
    return -1


@jit
def step_serial(topo, st, actions, active, unstable, lanes_address, world_address):
    """``step_batch`` in one thread, for a process that runs numba on one thread (every
    training worker): the same steppers at the same addresses, so the same numbers, without
    the parallel loop, whose compile (a gufunc taking every array of the batch) is most of
    a cold compile."""
    bad = first_bad_action(topo, actions)
    if bad >= 0:
        return bad
    for g in range(topo.g_n.shape[0]):
        _step_group(topo, st, g, actions, active, unstable, lanes_address, world_address)
    return -1


@jit
def restore_world(topo, st, w, pos, vel, steps):
    """Put world ``w`` back into a state it had (physics §3.1, as a reset does for snapshot 0):
    positions ``pos`` and RK4 velocities ``vel`` of its points ``(n, 2)``, last positions and
    u equal to them, both snapshots equal to them, its step counter ``steps``."""
    st.steps[w] = steps
    st.list_ok[w] = False
    p0 = topo.w_pt[w]
    for i in range(topo.w_pt[w + 1] - p0):
        p = p0 + i
        for k in range(2):
            st.pos[p, k] = pos[i, k]
            st.vel[p, k] = vel[i, k]
            st.pos_last[p, k] = pos[i, k]
            st.u[p, k] = vel[i, k]
            st.snap_pos[p, k] = pos[i, k]
            st.snap_vel[p, k] = vel[i, k]
            st.prev_pos[p, k] = pos[i, k]
            st.prev_vel[p, k] = vel[i, k]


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
