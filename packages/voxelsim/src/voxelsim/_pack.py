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
# (48 kB here; Walker, Carrier and Pusher groups take 19-37 kB); larger ones (BridgeWalker,
# 130 kB, whose lane buffer's rows come from L2) project world by world. That split does not
# pay on BridgeWalker's own benchmark; why it stays is in the voxelsim README ("Exact
# shortcuts") and docs/benchmarks.md.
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


class _Dynamic(NamedTuple):
    """A world's points and springs that RK4 must integrate (physics §3.2)."""

    points: np.ndarray  # (P,) bool: free, or fixed but sharing a spring with a free point or
    # belonging to a rigid cell (their in-stage motion is kept)
    springs: np.ndarray  # (S,) bool: touching a dynamic point
    rigid: np.ndarray  # rigid cells
    cell_static: np.ndarray  # (N,) bool: no corner of the cell is dynamic


def _dynamic(m: WorldModel) -> _Dynamic:
    a, b = m.spring_ab[:, 0], m.spring_ab[:, 1]
    dyn = ~m.fixed.copy()
    free_spring = dyn[a] | dyn[b]
    dyn[a[free_spring]] = True
    dyn[b[free_spring]] = True
    rigid = np.flatnonzero(m.cell_material == K.RIGID)
    dyn[m.cell_corners[rigid].ravel()] = True
    return _Dynamic(dyn, dyn[a] | dyn[b], rigid, ~dyn[m.cell_corners].any(axis=1))


def _lane_layout(
    m: WorldModel, d: _Dynamic, at: dict[str, int]
) -> tuple[dict[str, np.ndarray], tuple[bytes, ...]]:
    """The lane rows (voxelsim._lanes) of a world's dynamic points, then of the fixed ends of
    its active springs; the springs and rigid sides by lane row; and the key that the worlds
    of one lane group must share (their RK4 topology)."""
    a, b = m.spring_ab[:, 0], m.spring_ab[:, 1]
    dyn_idx, act_idx = np.flatnonzero(d.points), np.flatnonzero(d.springs)
    row = -np.ones(m.n_points, dtype=np.int64)
    row[dyn_idx] = np.arange(dyn_idx.size)
    tips = np.concatenate([a[act_idx], b[act_idx]])
    extra = np.unique(tips[row[tips] < 0])
    row[extra] = dyn_idx.size + np.arange(extra.size)
    rig_s = m.cell_sides[d.rigid].ravel()  # pass B's springs, cell by cell, side by side
    layout = {
        "aspr_la": row[a[act_idx]],
        "aspr_lb": row[b[act_idx]],
        "rig_la": row[a[rig_s]],
        "rig_lb": row[b[rig_s]],
        "rig_s": rig_s + at["spring"],
        "xtra": extra + at["point"],
        "dyn_fixed": m.fixed[dyn_idx],
    }
    key = (dyn_idx, a[act_idx], b[act_idx], m.stiffness[act_idx], m.rest0[act_idx], extra)
    key += (rig_s, m.rest0[rig_s], m.fixed[dyn_idx])
    return layout, tuple(np.ascontiguousarray(x).tobytes() for x in key)


def _objects(m: WorldModel, d: _Dynamic, at: dict[str, int]) -> dict[str, list]:
    """Per object: robot and static flags, surface cells, grid placement and, for a static
    object, its cell look-up grid and the union of its surface cells' boxes."""
    out: dict[str, list] = {k: [] for k in ("robot", "static", "surf", "gx", "gy", "h", "w")}
    out.update(lut=[], lut_count=[], box=[], surf_count=[])
    for info in m.objects:
        cells = np.arange(info.cells.start, info.cells.stop)
        surf = cells[m.cell_surface[cells].any(axis=1)]
        static = bool(d.cell_static[cells].all())
        h, w = info.structure.shape
        row = {"robot": info.is_robot, "static": static, "surf": surf + at["cell"]}
        row.update(gx=info.x, gy=info.y, h=h, w=w, surf_count=surf.size)
        for key, value in row.items():
            out[key].append(value)
        if static:
            lut = -np.ones(h * w, dtype=np.int64)
            lut[m.cell_rc[surf, 0] * w + m.cell_rc[surf, 1]] = surf + at["cell"]
            out["lut"].append(lut)
            out["lut_count"].append(lut.size)
            xy = m.pos0[m.cell_corners[surf]].reshape(-1, 2)
            out["box"].append([xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max()])
        else:
            out["lut_count"].append(0)
            out["box"].append([np.inf, -np.inf, np.inf, -np.inf])
    return out


def _pair_capacity(surf_count: Sequence[int], static: Sequence[bool]) -> int:
    """Candidate-list entries a world reserves: per pair of dynamic objects, the product of
    their surface cells, at most 32 per surface cell."""
    cap = 0
    for i in range(len(surf_count)):
        for j in range(i, len(surf_count)):
            if not static[i] and not static[j]:
                cap += min(surf_count[i] * surf_count[j], 32 * (surf_count[i] + surf_count[j]))
    return cap


def _world_parts(
    m: WorldModel, at: dict[str, int]
) -> tuple[dict[str, list], dict[str, list], tuple[bytes, ...]]:
    """One world's share of the batch arrays (indices already global: ``at`` holds where its
    points, springs and cells start), of the offset counts, and its lane-group key."""
    d = _dynamic(m)
    layout, key = _lane_layout(m, d, at)
    n_drive = np.bincount(m.act_springs.ravel(), minlength=m.n_springs).astype(np.float64)
    objects = _objects(m, d, at)
    moving = np.flatnonzero(m.cell_surface.any(axis=1) & ~d.cell_static)
    parts = {
        "fixed": m.fixed,
        "spr_a": m.spring_ab[:, 0] + at["point"],
        "spr_b": m.spring_ab[:, 1] + at["point"],
        "rest0": m.rest0,
        "stiffness": m.stiffness,
        "dyn_pts": np.flatnonzero(d.points) + at["point"],
        "aspr": np.flatnonzero(d.springs) + at["spring"],
        "rig_cells": d.rigid + at["cell"],
        "act_springs": m.act_springs + at["spring"],
        "act_count": n_drive,
        "touched": np.flatnonzero(n_drive) + at["spring"],
        "obj_robot": objects["robot"],
        "obj_static": objects["static"],
        "surf_cells": objects["surf"],
        "obj_gx": objects["gx"],
        "obj_gy": objects["gy"],
        "obj_h": objects["h"],
        "obj_w": objects["w"],
        "lut": objects["lut"],
        "obj_box": objects["box"],
        "cell_corners": m.cell_corners + at["point"],
        "cell_sides": m.cell_sides + at["spring"],
        "cell_surface": m.cell_surface,
        "cell_ends": m.cell_side_ends + at["point"],
        "cell_rc": m.cell_rc,
        "cell_static": d.cell_static,
        "dyn_surf": moving + at["cell"],
        **layout,
    }
    parts = {k: v if isinstance(v, list) else [v] for k, v in parts.items()}
    counts = {
        "pt": [m.n_points],
        "dyn": [int(d.points.sum())],
        "aspr": [int(d.springs.sum())],
        "rig": [d.rigid.size],
        "act": [m.n_actuators],
        "obj": [len(m.objects)],
        "touch": [int(np.count_nonzero(n_drive))],
        "xtra": [parts["xtra"][0].size],
        "surf": objects["surf_count"],
        "lut": objects["lut_count"],
        "pcap": [_pair_capacity(objects["surf_count"], objects["static"])],
        "dsurf": [moving.size],
    }
    return parts, counts, key


def _cat(parts: Sequence, dtype, shape_tail: tuple[int, ...] = ()) -> np.ndarray:
    arrays = [np.asarray(p, dtype=dtype).reshape(-1, *shape_tail) for p in parts]
    return np.ascontiguousarray(
        np.concatenate(arrays) if arrays else np.zeros((0, *shape_tail), dtype)
    )


def pack(models: Sequence[WorldModel], lanes: bool = True) -> Topology:
    """Concatenate ``models`` into one :class:`Topology` (``lanes``: form lane groups)."""
    parts: dict[str, list] = {}
    counts: dict[str, list] = {}
    keys = []
    at = {"point": 0, "spring": 0, "cell": 0}
    for m in models:
        world, world_counts, key = _world_parts(m, at)
        for name, value in world.items():
            parts.setdefault(name, []).extend(value)
        for name, value in world_counts.items():
            counts.setdefault(name, []).extend(value)
        keys.append(key)
        at["point"] += m.n_points
        at["spring"] += m.n_springs
        at["cell"] += len(m.cell_material)

    def cat(name, dtype=np.int64, shape_tail=()):
        return _cat(parts.get(name, []), dtype, shape_tail)

    def offsets(name):
        return _offsets(counts.get(name, []))

    def small(name, dtype=np.int64):
        return np.array(parts.get(name, []), dtype=dtype)

    spr_a, spr_b, rest0 = cat("spr_a"), cat("spr_b"), cat("rest0", np.float64)
    aspr, rig_s = cat("aspr"), cat("rig_s")
    aspr_L0 = np.ascontiguousarray(rest0[aspr])
    spr_rq = _sure_inside(rest0, K.RIGID_LO, K.RIGID_HI)
    groups = _step_groups(keys) if lanes else [[w] for w in range(len(models))]
    g_w = -np.ones((len(groups), NL), dtype=np.int64)
    for g, ws in enumerate(groups):
        g_w[g, : len(ws)] = ws
    g_n = np.array([len(ws) for ws in groups], dtype=np.int64)
    g_lanes = g_n >= LANES_MIN
    first = [ws[0] for ws in groups]
    rows = np.array([counts["dyn"][w] + counts["xtra"][w] for w in first], dtype=np.int64)
    n_act = np.array([counts["aspr"][w] for w in first], dtype=np.int64)
    return Topology(
        fixed=cat("fixed", bool),
        spr_a=spr_a,
        spr_b=spr_b,
        rest0=rest0,
        w_pt=offsets("pt"),
        w_dyn=offsets("dyn"),
        dyn_pts=cat("dyn_pts"),
        w_aspr=offsets("aspr"),
        aspr=aspr,
        w_rig=offsets("rig"),
        rig_cells=cat("rig_cells"),
        w_act=offsets("act"),
        act_springs=cat("act_springs", np.int64, (2,)),
        act_count=cat("act_count", np.float64),
        w_touch=offsets("touch"),
        touched=cat("touched"),
        w_obj=offsets("obj"),
        obj_robot=small("obj_robot", bool),
        obj_static=small("obj_static", bool),
        obj_surf=offsets("surf"),
        surf_cells=cat("surf_cells"),
        obj_gx=small("obj_gx"),
        obj_gy=small("obj_gy"),
        obj_h=small("obj_h"),
        obj_w=small("obj_w"),
        obj_lut=offsets("lut"),
        lut=cat("lut"),
        obj_box=cat("obj_box", np.float64, (4,)),
        cell_corners=cat("cell_corners", np.int64, (4,)),
        cell_sides=cat("cell_sides", np.int64, (4,)),
        cell_surface=cat("cell_surface", bool, (4,)),
        cell_ends=cat("cell_ends", np.int64, (4, 2)),
        cell_rc=cat("cell_rc", np.int64, (2,)),
        cell_static=cat("cell_static", bool),
        w_pcap=offsets("pcap"),
        w_dsurf=offsets("dsurf"),
        dyn_surf=cat("dyn_surf"),
        aspr_a=np.ascontiguousarray(spr_a[aspr]),
        aspr_b=np.ascontiguousarray(spr_b[aspr]),
        aspr_k=np.ascontiguousarray(cat("stiffness", np.float64)[aspr]),
        aspr_L0=aspr_L0,
        aspr_q=_sure_inside(aspr_L0, K.STRETCH_LO, K.STRETCH_HI),
        spr_rq=spr_rq,
        aspr_la=cat("aspr_la"),
        aspr_lb=cat("aspr_lb"),
        dyn_fixed=cat("dyn_fixed", bool),
        rig_la=cat("rig_la"),
        rig_lb=cat("rig_lb"),
        rig_L0=np.ascontiguousarray(rest0[rig_s]),
        rig_q=np.ascontiguousarray(spr_rq[rig_s]),
        w_xtra=offsets("xtra"),
        xtra=cat("xtra"),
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
