"""Building the mass-spring model of a world from voxel grids (physics §2).

Points, springs, cells and surfaces are created exactly in EvoGym's load order and index
layout, with initial positions rounded as docs/physics.md §2.3 and §11 prescribe, so that the
engine's arithmetic can follow EvoGym's operation by operation.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from voxelsim import constants as K

# side order used everywhere: top, right, bottom, left; corner order: TL, TR, BL, BR
TOP, RIGHT, BOTTOM, LEFT = 0, 1, 2, 3
TL, TR, BL, BR = 0, 1, 2, 3


@dataclass(frozen=True)
class WorldObject:
    """A named voxel object placed on the world grid.

    Attributes:
        name: Unique name; load order is robots first, then others, each sorted by name.
        structure: ``(h, w)`` int grid of materials 0..5, row 0 is the TOP row.
        x, y: Grid position of the bottom-left cell of the bounding box.
        connections: ``(m, 2)`` pairs of glued cell indices (``row * w + col``), or ``None`` for
            full connectivity (every pair of 4-adjacent non-empty cells).
    """

    name: str
    structure: np.ndarray
    x: int
    y: int
    connections: np.ndarray | None = None

    def __init__(
        self,
        name: str,
        structure: ArrayLike,
        x: int,
        y: int,
        connections: ArrayLike | None = None,
    ) -> None:
        grid = validate_structure(structure, f"object {name!r}")
        if not isinstance(name, str) or not name:
            raise ValueError(f"object name must be a non-empty string, got {name!r}")
        for label, v in (("x", x), ("y", y)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise ValueError(f"object {name!r}: {label} must be an integer, got {v!r}")
        conn = None if connections is None else _validate_connections(grid, connections, name)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "structure", grid)
        object.__setattr__(self, "x", int(x))
        object.__setattr__(self, "y", int(y))
        object.__setattr__(self, "connections", conn)
        if not is_connected(grid, conn):
            raise ValueError(
                f"object {name!r} is not connected: every non-empty cell must be reachable "
                "from every other through 4-adjacent connections"
            )

    @property
    def is_robot(self) -> bool:
        """An object with at least one actuator cell is a robot."""
        return has_actuator(self.structure)


def validate_structure(structure: ArrayLike, what: str = "body") -> np.ndarray:
    """Return ``structure`` as a C-contiguous int64 2-D grid of known materials, or raise."""
    try:
        arr = np.asarray(structure)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a 2-D grid of material codes 0..5") from None
    if arr.ndim != 2 or arr.size == 0:
        raise ValueError(f"{what} must be a non-empty 2-D grid, got shape {arr.shape}")
    if arr.dtype == bool or not (
        np.issubdtype(arr.dtype, np.integer)
        or (np.issubdtype(arr.dtype, np.floating) and np.all(np.mod(arr, 1) == 0))
    ):
        raise ValueError(f"{what} must hold integer material codes 0..5, got dtype {arr.dtype}")
    grid = np.ascontiguousarray(arr, dtype=np.int64)
    bad = ~np.isin(grid, K.MATERIALS)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise ValueError(
            f"{what} has unknown material {grid[r, c]} at row {r}, column {c} "
            "(known: 0 empty, 1 rigid, 2 soft, 3 H-actuator, 4 V-actuator, 5 fixed)"
        )
    if not (grid != K.EMPTY).any():
        raise ValueError(f"{what} is empty: it needs at least one non-empty cell")
    return grid


def has_actuator(structure: ArrayLike) -> bool:
    """Whether any cell is an actuator (material 3 or 4): what makes an object a robot."""
    return bool(np.isin(np.asarray(structure), (K.H_ACT, K.V_ACT)).any())


def full_connectivity(structure: np.ndarray) -> np.ndarray:
    """All pairs of 4-adjacent non-empty cells as ``(m, 2)`` indices (EvoGym's default)."""
    h, w = structure.shape
    pairs = []
    for r in range(h):
        for c in range(w):
            if structure[r, c] == K.EMPTY:
                continue
            if c + 1 < w and structure[r, c + 1] != K.EMPTY:
                pairs.append((r * w + c, r * w + c + 1))
            if r + 1 < h and structure[r + 1, c] != K.EMPTY:
                pairs.append((r * w + c, (r + 1) * w + c))
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def _validate_connections(grid: np.ndarray, connections: ArrayLike, name: str) -> np.ndarray:
    h, w = grid.shape
    conn = np.asarray(connections)
    if conn.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if conn.ndim != 2 or 2 not in conn.shape:
        raise ValueError(f"object {name!r}: connections must have shape (m, 2), got {conn.shape}")
    if conn.shape[1] != 2:
        conn = conn.T
    conn = conn.astype(np.int64)
    for i, j in conn:
        for v in (i, j):
            if not 0 <= v < h * w:
                raise ValueError(
                    f"object {name!r}: connection index {v} is outside 0..{h * w - 1}"
                )
            if grid.flat[v] == K.EMPTY:
                raise ValueError(f"object {name!r}: connection ({i}, {j}) touches empty cell {v}")
        (ri, ci), (rj, cj) = divmod(int(i), w), divmod(int(j), w)
        if abs(ri - rj) + abs(ci - cj) != 1:
            raise ValueError(
                f"object {name!r}: connection ({i}, {j}) joins cells that are not 4-adjacent"
            )
    return conn


def _connection_set(grid: np.ndarray, conn: np.ndarray | None) -> set[tuple[int, int]]:
    pairs = full_connectivity(grid) if conn is None else conn
    out = set()
    for i, j in pairs:
        out.add((int(i), int(j)))
        out.add((int(j), int(i)))
    return out


def is_connected(structure: np.ndarray, connections: np.ndarray | None = None) -> bool:
    """True if all non-empty cells form one component under ``connections`` (default: full)."""
    h, w = structure.shape
    cells = [int(i) for i in np.flatnonzero(structure.ravel() != K.EMPTY)]
    if not cells:
        return False
    links = _connection_set(structure, connections)
    seen = {cells[0]}
    todo = deque([cells[0]])
    while todo:
        i = todo.popleft()
        r, c = divmod(i, w)
        for rr, cc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if 0 <= rr < h and 0 <= cc < w:
                j = rr * w + cc
                if j not in seen and (i, j) in links:
                    seen.add(j)
                    todo.append(j)
    return len(seen) == len(cells)


@dataclass(frozen=True)
class ObjectInfo:
    """Where one object's points and cells sit in the world arrays."""

    name: str
    is_robot: bool
    structure: np.ndarray
    x: int
    y: int
    points: slice
    cells: slice
    actuator_cells: np.ndarray  # world cell indices of actuators, row-major


@dataclass(frozen=True)
class WorldModel:
    """The mass-spring model of one world (all arrays in EvoGym's index layout).

    Points: ``pos0 (P, 2)`` initial positions, ``fixed (P,)``.
    Springs: ``spring_ab (S, 2)`` endpoints, ``rest0 (S,)`` original rest length,
    ``stiffness (S,)``.
    Cells (non-empty only, load order then row-major): ``cell_material``, ``cell_object``,
    ``cell_rc (N, 2)`` structure row/column, ``cell_corners (N, 4)`` TL, TR, BL, BR points,
    ``cell_sides (N, 4)`` top, right, bottom, left springs, ``cell_surface (N, 4)`` surface
    flags, ``cell_side_ends (N, 4, 2)`` side endpoints with surface sides oriented outward.
    Actuation: ``act_springs (n_act, 2)`` the two springs each actuator drives.
    """

    objects: tuple[ObjectInfo, ...]
    pos0: np.ndarray
    fixed: np.ndarray
    spring_ab: np.ndarray
    rest0: np.ndarray
    stiffness: np.ndarray
    cell_material: np.ndarray
    cell_object: np.ndarray
    cell_rc: np.ndarray
    cell_corners: np.ndarray
    cell_sides: np.ndarray
    cell_surface: np.ndarray
    cell_side_ends: np.ndarray
    act_springs: np.ndarray
    names: tuple[str, ...] = field(default=())

    @property
    def n_points(self) -> int:
        return self.pos0.shape[0]

    @property
    def n_springs(self) -> int:
        return self.rest0.shape[0]

    @property
    def n_actuators(self) -> int:
        return self.act_springs.shape[0]

    def object(self, name: str) -> ObjectInfo:
        """The :class:`ObjectInfo` named ``name``."""
        for info in self.objects:
            if info.name == name:
                return info
        raise KeyError(f"no object named {name!r}; objects: {list(self.names)}")


def load_order(objects: Sequence[WorldObject]) -> list[WorldObject]:
    """Robots first, then non-robots, each group sorted by name (physics §2.2)."""
    return sorted(objects, key=lambda o: (not o.is_robot, o.name))


def _check_overlaps(objects: Sequence[WorldObject]) -> None:
    owner: dict[tuple[int, int], str] = {}
    for obj in objects:
        h, _ = obj.structure.shape
        for r, c in np.argwhere(obj.structure != K.EMPTY):
            key = (obj.x + int(c), obj.y + h - 1 - int(r))
            if key in owner:
                raise ValueError(
                    f"objects {owner[key]!r} and {obj.name!r} overlap at grid cell {key}"
                )
            owner[key] = obj.name


class _Linked:
    """Whether cell (r0, c0) is glued to (r1, c1) in an object (False outside the grid)."""

    def __init__(self, grid: np.ndarray, connections: np.ndarray | None) -> None:
        self.grid, self.links = grid, _connection_set(grid, connections)

    def __call__(self, r0: int, c0: int, r1: int, c1: int) -> bool:
        h, w = self.grid.shape
        if not (0 <= r1 < h and 0 <= c1 < w) or self.grid[r1, c1] == K.EMPTY:
            return False
        return (r0 * w + c0, r1 * w + c1) in self.links


@dataclass
class _Parts:
    """A world's points, springs and cells as they are created, in EvoGym's load order."""

    pos: list[tuple[float, float]] = field(default_factory=list)
    fixed: list[bool] = field(default_factory=list)
    springs: list[list] = field(default_factory=list)  # [a, b, rest0, k]
    cells: dict[str, list] = field(
        default_factory=lambda: {k: [] for k in ("mat", "obj", "rc", "corners", "sides", "surf")}
    )
    act_springs: list[tuple[int, int]] = field(default_factory=list)

    def point(self, xy: tuple[float, float]) -> int:
        self.pos.append(xy)
        self.fixed.append(False)
        return len(self.pos) - 1

    def side(self, a: int, b: int) -> int:
        self.springs.append([a, b, K.SIDE_REST, K.K_RIGID_SIDE])
        return len(self.springs) - 1


def _check_world(objects: list) -> None:
    if not objects:
        raise ValueError("a world needs at least one object")
    names = [o.name for o in objects]
    if len(set(names)) != len(names):
        raise ValueError(f"object names must be unique, got {names}")
    for o in objects:
        if not isinstance(o, WorldObject):
            raise ValueError(f"world objects must be WorldObject, got {type(o).__name__}")
    _check_overlaps(objects)


def _occupied(grid: np.ndarray):
    """The non-empty cells of a grid as (row, column, material), row by row from the top."""
    h, w = grid.shape
    for r in range(h):
        for c in range(w):
            if grid[r, c] != K.EMPTY:
                yield r, c, grid[r, c]


def _points_and_sides(obj: WorldObject, linked: _Linked, parts: _Parts) -> tuple[dict, dict]:
    """First pass over an object's cells (physics §2.3): corner points, shared with glued
    neighbours, and side springs (top shared with the cell above, left with the cell to the
    left). Returns each cell's corners (TL, TR, BL, BR) and sides (top, right, bottom, left)."""
    grid = obj.structure
    h = grid.shape[0]
    sx = obj.x * K.CELL
    top = obj.y * K.CELL + h * K.CELL
    corner: dict[tuple[int, int], list[int]] = {}
    side: dict[tuple[int, int], list[int]] = {}
    for r, c, m in _occupied(grid):
        left, right = sx + c * K.CELL, sx + (c + 1) * K.CELL
        ytop, ybot = top - r * K.CELL, top - (r + 1) * K.CELL
        up, lf = linked(r, c, r - 1, c), linked(r, c, r, c - 1)
        # TL: up.BL, then left.TR, then the upper-left cell's BR via a diagonal link
        tl = None
        if up:
            tl = corner[(r - 1, c)][BL]
        if lf:
            tl = corner[(r, c - 1)][TR]
        if (up and linked(r - 1, c, r - 1, c - 1)) or (lf and linked(r, c - 1, r - 1, c - 1)):
            tl = corner[(r - 1, c - 1)][BR]
        # TR: up.BR, then the upper-right cell's BL via "up then right" / "right then up"
        tr = None
        if up:
            tr = corner[(r - 1, c)][BR]
        rt = linked(r, c, r, c + 1)
        if (up and linked(r - 1, c, r - 1, c + 1)) or (rt and linked(r, c + 1, r - 1, c + 1)):
            tr = corner[(r - 1, c + 1)][BL]
        bl = corner[(r, c - 1)][BR] if lf else None
        ids = []
        for ref, xy in (
            (tl, (left, ytop)),
            (tr, (right, ytop)),
            (bl, (left, ybot)),
            (None, (right, ybot)),
        ):
            ids.append(parts.point(xy) if ref is None else ref)
        corner[(r, c)] = ids
        if m == K.FIXED:
            for i in ids:
                parts.fixed[i] = True
        s_top = side[(r - 1, c)][BOTTOM] if up else parts.side(ids[TL], ids[TR])
        s_bot = parts.side(ids[BL], ids[BR])
        s_left = side[(r, c - 1)][RIGHT] if lf else parts.side(ids[TL], ids[BL])
        s_right = parts.side(ids[TR], ids[BR])
        side[(r, c)] = [s_top, s_right, s_bot, s_left]
    return corner, side


def _diagonals(grid: np.ndarray, corner: dict, side: dict, parts: _Parts) -> None:
    """Second pass: each cell's two diagonal springs, and its sides' stiffness by material
    (physics §2.4; rigid and fixed cells keep the rigid side stiffness)."""
    for r, c, m in _occupied(grid):
        tl, tr, bl, br = corner[(r, c)]
        if m in (K.RIGID, K.FIXED):
            kd, ks = K.K_RIGID_DIAG, None
        elif m == K.SOFT:
            kd, ks = K.K_SOFT_DIAG, K.K_SOFT_SIDE
        else:
            kd, ks = K.K_ACT_DIAG, K.K_ACT_SIDE
        parts.springs.append([tr, bl, K.DIAG_REST, kd])
        parts.springs.append([tl, br, K.DIAG_REST, kd])
        if ks is not None:
            for s in side[(r, c)]:
                parts.springs[s][3] = ks


def _cells(
    grid: np.ndarray, oi: int, linked: _Linked, corner: dict, side: dict, parts: _Parts
) -> None:
    """Third pass: the cells in row-major order with their surface flags (a side without a
    glued neighbour) and the two springs each actuator drives (physics §4)."""
    for r, c, m in _occupied(grid):
        surf = [
            not linked(r, c, r - 1, c),
            not linked(r, c, r, c + 1),
            not linked(r, c, r + 1, c),
            not linked(r, c, r, c - 1),
        ]
        cells = parts.cells
        cells["mat"].append(int(m))
        cells["obj"].append(oi)
        cells["rc"].append((r, c))
        cells["corners"].append(tuple(corner[(r, c)]))
        cells["sides"].append(side[(r, c)])
        cells["surf"].append(surf)
        if m == K.H_ACT:
            parts.act_springs.append((side[(r, c)][TOP], side[(r, c)][BOTTOM]))
        elif m == K.V_ACT:
            parts.act_springs.append((side[(r, c)][LEFT], side[(r, c)][RIGHT]))


def _side_ends(corners: np.ndarray, surface: np.ndarray) -> np.ndarray:
    """Side endpoints in creation order: top TL->TR, right TR->BR, bottom BL->BR, left TL->BL;
    surface bottom and left sides are swapped so that every surface side points outward."""
    ends = np.stack(
        [corners[:, [TL, TR]], corners[:, [TR, BR]], corners[:, [BL, BR]], corners[:, [TL, BL]]],
        axis=1,
    )
    ends[:, BOTTOM][surface[:, BOTTOM]] = ends[:, BOTTOM][surface[:, BOTTOM]][:, ::-1]
    ends[:, LEFT][surface[:, LEFT]] = ends[:, LEFT][surface[:, LEFT]][:, ::-1]
    return np.ascontiguousarray(ends)


def build_world(objects: Sequence[WorldObject]) -> WorldModel:
    """Build the model of a world from its objects (physics §2.2-2.5, 4).

    Raises:
        ValueError: duplicate names, overlapping objects, or no objects.
    """
    objects = list(objects)
    _check_world(objects)
    parts = _Parts()
    infos = []
    for oi, obj in enumerate(load_order(objects)):
        p_start, c_start = len(parts.pos), len(parts.cells["mat"])
        linked = _Linked(obj.structure, obj.connections)
        corner, side = _points_and_sides(obj, linked, parts)
        _diagonals(obj.structure, corner, side, parts)
        _cells(obj.structure, oi, linked, corner, side, parts)
        mats = np.array(parts.cells["mat"][c_start:], dtype=np.int64)
        infos.append(
            ObjectInfo(
                name=obj.name,
                is_robot=obj.is_robot,
                structure=obj.structure,
                x=obj.x,
                y=obj.y,
                points=slice(p_start, len(parts.pos)),
                cells=slice(c_start, len(parts.cells["mat"])),
                actuator_cells=c_start + np.flatnonzero(np.isin(mats, (K.H_ACT, K.V_ACT))),
            )
        )
    cells = parts.cells
    spring_arr = np.array(parts.springs, dtype=np.float64).reshape(-1, 4)
    corners = np.array(cells["corners"], dtype=np.int64).reshape(-1, 4)
    surface = np.array(cells["surf"], dtype=bool).reshape(-1, 4)
    return WorldModel(
        objects=tuple(infos),
        pos0=np.array(parts.pos, dtype=np.float64).reshape(-1, 2),
        fixed=np.array(parts.fixed, dtype=bool),
        spring_ab=spring_arr[:, :2].astype(np.int64),
        rest0=spring_arr[:, 2].copy(),
        stiffness=spring_arr[:, 3].copy(),
        cell_material=np.array(cells["mat"], dtype=np.int64),
        cell_object=np.array(cells["obj"], dtype=np.int64),
        cell_rc=np.array(cells["rc"], dtype=np.int64).reshape(-1, 2),
        cell_corners=corners,
        cell_sides=np.array(cells["sides"], dtype=np.int64).reshape(-1, 4),
        cell_surface=surface,
        cell_side_ends=_side_ends(corners, surface),
        act_springs=np.array(parts.act_springs, dtype=np.int64).reshape(-1, 2),
        names=tuple(i.name for i in infos),
    )
