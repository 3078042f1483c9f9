"""Packing many :class:`WorldModel` into one flat batch of arrays for the kernels.

Every world's points, springs, cells and objects are concatenated; ``w_*`` offset arrays give
each world's range and all indices are global. Precomputed subsets keep the per-substep work
to what can change a result: *dynamic* points (free points, plus fixed points that share a
spring with a free point or belong to a rigid cell, whose in-stage motion physics §3.2 keeps) and
the springs that touch them. Fixed terrain that touches no free point is never integrated.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from voxelsim import constants as K
from voxelsim._build import WorldModel
from voxelsim._certificates import CERT_C, CERT_MARGIN
from voxelsim._lanes import NC, NCOL, NL, PL

NARROW_BUFFER = 512  # pairs collected before the narrow phase runs (it flushes when full)
# Identical worlds are stepped in lane groups of up to NL (voxelsim._lanes) when at least this
# many share a topology: a group costs about what NL single worlds' RK4 would at half the rate,
# so two worlds are cheaper stepped alone.
LANES_MIN = 3
# A lane group's projection runs in its lanes when the group's buffer fits the L1 data cache
# (48 kB here; Walker, Carrier and Pusher groups take 19-37 kB: 1.02-1.08x); larger ones
# (BridgeWalker, 130 kB) project world by world, which measured 3 % faster there (the lane
# buffer's rows come from L2).
LANE_PROJECT_BYTES = 40 * 1024
# Phases of an env step timed by profiling builds (voxelsim._jit.PROFILE), in State.prof order.
PHASES = (
    "clear forces",
    "cell boxes",
    "pair list rebuild",
    "broad phase",
    "narrow phase",
    "relaxation and RK4",
    "edge-length projection",
    "true velocities",
    "per-step (actions, snapshots)",
)


class Topology(NamedTuple):
    """Constant arrays of a batch (global indices)."""

    fixed: np.ndarray  # (P,) bool
    spr_a: np.ndarray  # (S,)
    spr_b: np.ndarray
    rest0: np.ndarray
    w_pt: np.ndarray  # (B+1,) offsets into points
    w_dyn: np.ndarray  # (B+1,) offsets into dyn_pts
    dyn_pts: np.ndarray
    w_aspr: np.ndarray  # (B+1,) offsets into aspr (springs touching a dynamic point)
    aspr: np.ndarray
    w_rig: np.ndarray  # (B+1,) offsets into rig_cells
    rig_cells: np.ndarray
    w_act: np.ndarray  # (B+1,) offsets into act_springs
    act_springs: np.ndarray  # (n_act, 2) spring indices
    act_count: np.ndarray  # (S,) float: number of actuators driving each spring
    w_touch: np.ndarray  # (B+1,) offsets into touched
    touched: np.ndarray  # springs driven by at least one actuator, ascending
    w_obj: np.ndarray  # (B+1,) offsets into objects
    obj_robot: np.ndarray  # (O,) bool
    obj_static: np.ndarray  # (O,) bool: every point fixed and not dynamic
    obj_surf: np.ndarray  # (O+1,) offsets into surf_cells
    surf_cells: np.ndarray
    obj_gx: np.ndarray  # (O,) grid position and shape
    obj_gy: np.ndarray
    obj_h: np.ndarray
    obj_w: np.ndarray
    obj_lut: np.ndarray  # (O+1,) offsets into lut (static objects only)
    lut: np.ndarray  # row-major cell index per grid cell of a static object, -1 if none
    obj_box: np.ndarray  # (O, 4) union of a static object's surface-cell boxes (x0 x1 y0 y1)
    cell_corners: np.ndarray  # (N, 4)
    cell_sides: np.ndarray  # (N, 4)
    cell_surface: np.ndarray  # (N, 4) bool
    cell_ends: np.ndarray  # (N, 4, 2)
    cell_rc: np.ndarray  # (N, 2)
    cell_static: np.ndarray  # (N,) bool
    w_pcap: np.ndarray  # (B+1,) offsets into the candidate-pair buffers
    w_dsurf: np.ndarray  # (B+1,) offsets into dyn_surf
    dyn_surf: np.ndarray  # surface cells with a dynamic corner (their boxes change)
    aspr_a: np.ndarray  # endpoints and stiffness of the springs in ``aspr`` (same order)
    aspr_b: np.ndarray
    aspr_k: np.ndarray
    aspr_L0: np.ndarray
    aspr_q: np.ndarray  # (len(aspr), 2) squared lengths surely inside projection pass A's bounds
    spr_rq: np.ndarray  # (S, 2) the same for pass B's rigid bounds
    aspr_la: np.ndarray  # lane rows (voxelsim._lanes) of the ends of the springs in ``aspr``
    aspr_lb: np.ndarray
    dyn_fixed: np.ndarray  # fixed flag of each entry of ``dyn_pts``
    rig_la: np.ndarray  # projection pass B's sides (4 per entry of rig_cells): lane rows of
    rig_lb: np.ndarray  # the ends, rest length and sure-inside bounds (offsets 4 * w_rig)
    rig_L0: np.ndarray
    rig_q: np.ndarray
    w_xtra: np.ndarray  # (B+1,) offsets into xtra
    xtra: np.ndarray  # non-dynamic ends of active springs (lane rows after the dynamic points)
    g_w: np.ndarray  # (G, NL) worlds of each step group, -1 past g_n
    g_n: np.ndarray  # (G,) worlds in the group
    g_lanes: np.ndarray  # (G,) bool: stepped as lanes (else g_n = 1, stepped alone)
    g_ls: np.ndarray  # (G+1,) offsets into State.lanes
    g_lr: np.ndarray  # (G+1,) offsets into State.lane_rest and lane_goal
    g_lproj: np.ndarray  # (G,) bool: the projection runs in the lanes (else per world)


class State(NamedTuple):
    """Mutable arrays of a batch."""

    pos: np.ndarray  # (P, 2)
    vel: np.ndarray
    pos_last: np.ndarray  # positions at the end of the last substep: equal to pos between steps
    u: np.ndarray  # true (finite-difference) velocity
    goal: np.ndarray  # (S,)
    rest: np.ndarray  # current rest lengths, one per entry of ``aspr`` (same order)
    coll: np.ndarray  # (P, 2) collision forces of the substep; zero but at the listed points
    coll_on: np.ndarray  # (P,) bool: the point is in coll_list
    coll_list: np.ndarray  # (P,) world w's points with a collision force, from w_pt[w]
    coll_n: np.ndarray  # (B,) how many
    stage: np.ndarray  # (P, 10) RK4 scratch: stage x, stage v, force, increments of x and v
    delta: np.ndarray
    boxes: np.ndarray  # (N, 4) x0, x1, y0, y1 of each cell
    init_pos: np.ndarray  # snapshot 0
    snap_pos: np.ndarray  # snapshot of the current step
    snap_vel: np.ndarray
    prev_pos: np.ndarray  # snapshot of the previous step
    prev_vel: np.ndarray
    steps: np.ndarray  # (B,) step counter
    ref_pos: np.ndarray  # (P, 2) positions when the pair list was built
    pairs: np.ndarray  # (cap, 2) candidate dynamic cell pairs, canonical order
    pair_count: np.ndarray  # (cap,) 1 if the pair counts for the instability check
    pair_seg: np.ndarray  # (B, n_object_pairs + 1) list segment of each object pair
    list_ok: np.ndarray  # (B,) the pair list is valid
    overflow: np.ndarray  # (B,) the list overflowed: brute force until the next rebuild
    narrow: np.ndarray  # (B, NARROW, 3) overlapping pairs (a, b, list index or -1) collected
    pair_mirror: np.ndarray  # (cap,) list index of a self-contact pair's mirror (b, a), or -1
    pair_free: np.ndarray  # (cap,) stamp of the substep in which the pair made no contact
    stamp: np.ndarray  # (B,) substep counter for pair_free
    cert: np.ndarray  # (cap,) the world's motion bound up to which the pair is contact-free
    cert_c: np.ndarray  # (cap, CERT_C, 3) corners left to a c == 0 check: point, TL, BR
    cert_nc: np.ndarray  # (cap,) how many
    cert_q: np.ndarray  # (cap,) cert of a pair with no open corner and not counted, else -1
    sweep_order: np.ndarray  # (surface cells,) each object's cells by box x (_build_pairs)
    sweep_keys: np.ndarray  # (surface cells,) their boxes' left edges, sorted
    sweep_cand: np.ndarray  # (surface cells,) scratch: one cell's partners, by offset
    cert_bound: np.ndarray  # (B,) motion bound at the start of the epoch (_certificates)
    cert_pos: np.ndarray  # (P, 2) positions at the start of the epoch
    cert_moved: np.ndarray  # (B,) largest coordinate change of a point since cert_pos
    cert_margin: np.ndarray  # (B,) the epoch ends when a point has moved more than this
    prof: np.ndarray  # (B, len(PHASES)) CPU cycles per phase (profiling builds only)
    lanes: np.ndarray  # stage state of the lane groups (voxelsim._lanes layout)
    lane_rest: np.ndarray  # (rest, goal) lengths of the lane groups' active springs
    lane_goal: np.ndarray
    g_live: np.ndarray  # (G, NL) bool: lane still stepping in this call
    g_unst: np.ndarray  # (G, NL) bool: lane's contact phase found the substep unstable
    g_src: np.ndarray  # (G, NL) world a lane reads (a dead lane repeats a live world)
    g_d0: np.ndarray  # (G, NL) where its dynamic points start in dyn_pts
    g_plane: np.ndarray  # (G,) bool: the group's plane columns hold a contact term


def _offsets(counts: Sequence[int]) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def pack(models: Sequence[WorldModel], lanes: bool = True) -> Topology:
    """Concatenate ``models`` into one :class:`Topology` (``lanes``: form lane groups)."""
    fixed, spr_a, spr_b, rest0, stiff = [], [], [], [], []
    dyn_pts, aspr, rig_cells, act_springs, act_count, touched = [], [], [], [], [], []
    obj_robot, obj_static, surf_cells, gx, gy, oh, ow, luts = [], [], [], [], [], [], [], []
    obj_box = []
    lane_a, lane_b, xtra, dyn_fixed, keys, lane_rows = [], [], [], [], [], []
    rig_a, rig_b, rig_s_all = [], [], []
    corners, sides, surface, ends, rc, cstatic = [], [], [], [], [], []
    n_pt = n_sp = n_cell = 0
    counts = {k: [] for k in ("pt", "dyn", "aspr", "rig", "act", "obj", "touch", "xtra")}
    surf_counts, lut_counts, pair_caps, dyn_surf, dsurf_counts = [], [], [], [], []
    for m in models:
        P, S = m.n_points, m.n_springs
        a, b = m.spring_ab[:, 0], m.spring_ab[:, 1]
        dyn = ~m.fixed.copy()
        free_spring = dyn[a] | dyn[b]
        dyn[a[free_spring]] = True
        dyn[b[free_spring]] = True
        rigid = np.flatnonzero(m.cell_material == K.RIGID)
        dyn[m.cell_corners[rigid].ravel()] = True
        spring_dyn = dyn[a] | dyn[b]
        dyn_idx, act_idx = np.flatnonzero(dyn), np.flatnonzero(spring_dyn)
        row = -np.ones(P, dtype=np.int64)
        row[dyn_idx] = np.arange(dyn_idx.size)
        tips = np.concatenate([a[act_idx], b[act_idx]])
        extra = np.unique(tips[row[tips] < 0])
        row[extra] = dyn_idx.size + np.arange(extra.size)
        lane_a.append(row[a[act_idx]])
        lane_b.append(row[b[act_idx]])
        rig_s = m.cell_sides[rigid].ravel()  # pass B's springs, cell by cell, side by side
        rig_a.append(row[a[rig_s]])
        rig_b.append(row[b[rig_s]])
        rig_s_all.append(rig_s + n_sp)
        xtra.append(extra + n_pt)
        dyn_fixed.append(m.fixed[dyn_idx])
        keys.append(
            tuple(
                np.ascontiguousarray(x).tobytes()
                for x in (
                    dyn_idx,
                    a[act_idx],
                    b[act_idx],
                    m.stiffness[act_idx],
                    m.rest0[act_idx],
                    extra,
                    rig_s,
                    m.rest0[rig_s],
                    m.fixed[dyn_idx],
                )
            )
        )
        lane_rows.append(dyn_idx.size + extra.size)
        fixed.append(m.fixed)
        spr_a.append(a + n_pt)
        spr_b.append(b + n_pt)
        rest0.append(m.rest0)
        stiff.append(m.stiffness)
        dyn_pts.append(np.flatnonzero(dyn) + n_pt)
        aspr.append(np.flatnonzero(spring_dyn) + n_sp)
        rig_cells.append(rigid + n_cell)
        act_springs.append(m.act_springs + n_sp)
        n_drive = np.bincount(m.act_springs.ravel(), minlength=S).astype(np.float64)
        act_count.append(n_drive)
        touched.append(np.flatnonzero(n_drive) + n_sp)
        c_static = ~dyn[m.cell_corners].any(axis=1)
        for oi, info in enumerate(m.objects):
            cells = np.arange(info.cells.start, info.cells.stop)
            surf = cells[m.cell_surface[cells].any(axis=1)]
            static = bool(c_static[cells].all())
            obj_robot.append(info.is_robot)
            obj_static.append(static)
            surf_cells.append(surf + n_cell)
            surf_counts.append(surf.size)
            h, w = info.structure.shape
            gx.append(info.x)
            gy.append(info.y)
            oh.append(h)
            ow.append(w)
            if static:
                lut = -np.ones(h * w, dtype=np.int64)
                r, c = m.cell_rc[surf, 0], m.cell_rc[surf, 1]
                lut[r * w + c] = surf + n_cell
                luts.append(lut)
                lut_counts.append(lut.size)
                xy = m.pos0[m.cell_corners[surf]].reshape(-1, 2)
                obj_box.append([xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max()])
            else:
                lut_counts.append(0)
                obj_box.append([np.inf, -np.inf, np.inf, -np.inf])
            del oi
        n_surf = [int(m.cell_surface[i.cells].any(axis=1).sum()) for i in m.objects]
        dyn_obj = [not obj_static[-len(m.objects) + k] for k in range(len(m.objects))]
        cap = 0
        for i in range(len(n_surf)):
            for j in range(i, len(n_surf)):
                if dyn_obj[i] and dyn_obj[j]:
                    cap += min(n_surf[i] * n_surf[j], 32 * (n_surf[i] + n_surf[j]))
        pair_caps.append(cap)
        moving = np.flatnonzero(m.cell_surface.any(axis=1) & ~c_static)
        dyn_surf.append(moving + n_cell)
        dsurf_counts.append(moving.size)
        corners.append(m.cell_corners + n_pt)
        sides.append(m.cell_sides + n_sp)
        surface.append(m.cell_surface)
        ends.append(m.cell_side_ends + n_pt)
        rc.append(m.cell_rc)
        cstatic.append(c_static)
        for k, v in (
            ("pt", P),
            ("dyn", int(dyn.sum())),
            ("aspr", int(spring_dyn.sum())),
            ("rig", rigid.size),
            ("act", m.n_actuators),
            ("obj", len(m.objects)),
            ("touch", int(np.count_nonzero(n_drive))),
            ("xtra", extra.size),
        ):
            counts[k].append(v)
        n_pt += P
        n_sp += S
        n_cell += len(m.cell_material)

    def cat(parts, dtype, shape_tail=()):
        parts = [np.asarray(p, dtype=dtype).reshape(-1, *shape_tail) for p in parts]
        return np.ascontiguousarray(
            np.concatenate(parts) if parts else np.zeros((0, *shape_tail), dtype)
        )

    all_a, all_b, all_rest0 = cat(spr_a, np.int64), cat(spr_b, np.int64), cat(rest0, np.float64)
    all_aspr, all_rig = cat(aspr, np.int64), cat(rig_s_all, np.int64)
    aspr_L0 = np.ascontiguousarray(all_rest0[all_aspr])
    spr_rq = _sure_inside(all_rest0, K.RIGID_LO, K.RIGID_HI)
    groups = _step_groups(keys) if lanes else [[w] for w in range(len(models))]
    g_w = -np.ones((len(groups), NL), dtype=np.int64)
    for g, ws in enumerate(groups):
        g_w[g, : len(ws)] = ws
    g_n = np.array([len(ws) for ws in groups], dtype=np.int64)
    g_lanes = g_n >= LANES_MIN
    rows = np.array([lane_rows[ws[0]] for ws in groups], dtype=np.int64)
    n_act = np.array([counts["aspr"][ws[0]] for ws in groups], dtype=np.int64)
    return Topology(
        fixed=cat(fixed, bool),
        spr_a=all_a,
        spr_b=all_b,
        rest0=all_rest0,
        w_pt=_offsets(counts["pt"]),
        w_dyn=_offsets(counts["dyn"]),
        dyn_pts=cat(dyn_pts, np.int64),
        w_aspr=_offsets(counts["aspr"]),
        aspr=all_aspr,
        w_rig=_offsets(counts["rig"]),
        rig_cells=cat(rig_cells, np.int64),
        w_act=_offsets(counts["act"]),
        act_springs=cat(act_springs, np.int64, (2,)),
        act_count=cat(act_count, np.float64),
        w_touch=_offsets(counts["touch"]),
        touched=cat(touched, np.int64),
        w_obj=_offsets(counts["obj"]),
        obj_robot=np.array(obj_robot, dtype=bool),
        obj_static=np.array(obj_static, dtype=bool),
        obj_surf=_offsets(surf_counts),
        surf_cells=cat(surf_cells, np.int64),
        obj_gx=np.array(gx, dtype=np.int64),
        obj_gy=np.array(gy, dtype=np.int64),
        obj_h=np.array(oh, dtype=np.int64),
        obj_w=np.array(ow, dtype=np.int64),
        obj_lut=_offsets(lut_counts),
        lut=cat(luts, np.int64),
        obj_box=cat(obj_box, np.float64, (4,)),
        cell_corners=cat(corners, np.int64, (4,)),
        cell_sides=cat(sides, np.int64, (4,)),
        cell_surface=cat(surface, bool, (4,)),
        cell_ends=cat(ends, np.int64, (4, 2)),
        cell_rc=cat(rc, np.int64, (2,)),
        cell_static=cat(cstatic, bool),
        w_pcap=_offsets(pair_caps),
        w_dsurf=_offsets(dsurf_counts),
        dyn_surf=cat(dyn_surf, np.int64),
        aspr_a=np.ascontiguousarray(all_a[all_aspr]),
        aspr_b=np.ascontiguousarray(all_b[all_aspr]),
        aspr_k=np.ascontiguousarray(cat(stiff, np.float64)[all_aspr]),
        aspr_L0=aspr_L0,
        aspr_q=_sure_inside(aspr_L0, K.STRETCH_LO, K.STRETCH_HI),
        spr_rq=spr_rq,
        aspr_la=cat(lane_a, np.int64),
        aspr_lb=cat(lane_b, np.int64),
        dyn_fixed=cat(dyn_fixed, bool),
        rig_la=cat(rig_a, np.int64),
        rig_lb=cat(rig_b, np.int64),
        rig_L0=np.ascontiguousarray(all_rest0[all_rig]),
        rig_q=np.ascontiguousarray(spr_rq[all_rig]),
        w_xtra=_offsets(counts["xtra"]),
        xtra=cat(xtra, np.int64),
        g_w=g_w,
        g_n=g_n,
        g_lanes=g_lanes,
        g_ls=_offsets(np.where(g_lanes, rows * NC, 0)),
        g_lr=_offsets(np.where(g_lanes, n_act * NL, 0)),
        g_lproj=g_lanes & (rows * NC * 8 <= LANE_PROJECT_BYTES),
    )


def _step_groups(keys: Sequence[tuple[bytes, ...]]) -> list[list[int]]:
    """Worlds with the same RK4 topology in groups of up to ``NL`` (at least ``LANES_MIN``),
    every other world alone; ordered by first world."""
    same: dict[tuple[bytes, ...], list[int]] = {}
    for w, key in enumerate(keys):
        same.setdefault(key, []).append(w)
    groups = []
    for ws in same.values():
        for i in range(0, len(ws), NL):
            chunk = ws[i : i + NL]
            groups.extend([chunk] if len(chunk) >= LANES_MIN else [[w] for w in chunk])
    return sorted(groups)


def _sure_inside(L0: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Squared lengths q with ``lo <= fl(sqrt(q)) / L0 <= hi`` for sure, as ``[q_lo, q_hi]``.

    A relative margin of 1e-9 dwarfs the rounding of the square root, the division and these
    products (~1e-16 each), so a spring whose squared length is in range needs neither the
    square root nor the division of the projection test (physics §3.4) to know it passes.
    """
    return np.ascontiguousarray(
        np.stack([(lo * L0) ** 2 * (1 + 1e-9), (hi * L0) ** 2 * (1 - 1e-9)], axis=1)
    )


def _initial_boxes(pos: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """x0, x1, y0, y1 of every cell; cells whose points never move keep these forever."""
    pts = pos[corners]
    return np.ascontiguousarray(
        np.stack(
            [pts[..., 0].min(1), pts[..., 0].max(1), pts[..., 1].min(1), pts[..., 1].max(1)], 1
        )
    ).reshape(-1, 4)


def new_state(models: Sequence[WorldModel], topo: Topology) -> State:
    """Initial state of a packed batch: every world at its snapshot 0."""
    pos = np.ascontiguousarray(np.concatenate([m.pos0 for m in models]))
    P = pos.shape[0]
    n_obj = np.diff(topo.w_obj)
    n_seg = int((n_obj * (n_obj + 1) // 2).max())

    def z(*shape):
        return np.zeros(shape, dtype=np.float64)

    G = topo.g_n.shape[0]
    lanes = z(int(topo.g_ls[-1]))
    lanes.reshape(-1, NCOL, NL)[:, PL : PL + 2] = -0.0  # no plane contact (voxelsim._lanes)

    return State(
        pos=pos.copy(),
        vel=z(P, 2),
        pos_last=pos.copy(),
        u=z(P, 2),
        goal=topo.rest0.copy(),
        rest=topo.aspr_L0.copy(),
        coll=z(P, 2),
        coll_on=np.zeros(P, dtype=bool),
        coll_list=np.zeros(P, dtype=np.int64),
        coll_n=np.zeros(len(models), dtype=np.int64),
        stage=np.concatenate([pos, z(P, 8)], axis=1),  # points that never move: stage x = x
        delta=z(P, 2),
        boxes=_initial_boxes(pos, topo.cell_corners),
        init_pos=pos.copy(),
        snap_pos=pos.copy(),
        snap_vel=z(P, 2),
        prev_pos=pos.copy(),
        prev_vel=z(P, 2),
        steps=np.zeros(len(models), dtype=np.int64),
        ref_pos=pos.copy(),
        pairs=np.zeros((int(topo.w_pcap[-1]), 2), dtype=np.int64),
        pair_count=np.zeros(int(topo.w_pcap[-1]), dtype=np.int64),
        pair_seg=np.zeros((len(models), n_seg + 1), dtype=np.int64),
        list_ok=np.zeros(len(models), dtype=bool),
        overflow=np.zeros(len(models), dtype=bool),
        narrow=np.zeros((len(models), NARROW_BUFFER, 3), dtype=np.int64),
        pair_mirror=np.full(int(topo.w_pcap[-1]), -1, dtype=np.int64),
        pair_free=np.full(int(topo.w_pcap[-1]), -1, dtype=np.int64),
        stamp=np.zeros(len(models), dtype=np.int64),
        cert=np.full(int(topo.w_pcap[-1]), -1.0),
        cert_c=np.zeros((int(topo.w_pcap[-1]), CERT_C, 3), dtype=np.int64),
        cert_nc=np.zeros(int(topo.w_pcap[-1]), dtype=np.int64),
        cert_q=np.full(int(topo.w_pcap[-1]), -1.0),
        sweep_order=np.arange(topo.surf_cells.shape[0])
        - np.repeat(topo.obj_surf[:-1], np.diff(topo.obj_surf)),
        sweep_keys=z(topo.surf_cells.shape[0]),
        sweep_cand=np.zeros(topo.surf_cells.shape[0], dtype=np.int64),
        cert_bound=np.zeros(len(models)),
        cert_pos=pos.copy(),
        cert_moved=np.zeros(len(models)),
        cert_margin=np.full(len(models), CERT_MARGIN),
        prof=np.zeros((len(models), len(PHASES)), dtype=np.uint64),
        lanes=lanes,
        lane_rest=z(int(topo.g_lr[-1])),
        lane_goal=z(int(topo.g_lr[-1])),
        g_live=np.zeros((G, NL), dtype=bool),
        g_unst=np.zeros((G, NL), dtype=bool),
        g_src=np.zeros((G, NL), dtype=np.int64),
        g_d0=np.zeros((G, NL), dtype=np.int64),
        g_plane=np.zeros(G, dtype=bool),
    )
