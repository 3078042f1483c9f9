"""EvoGym 2.0.0's ``evogym.world`` on this toolkit: ``EvoWorld`` and ``WorldObject``.

The same layout rules as EvoGym's: an object's ``pos`` is the bottom-left cell of its
bounding box, ``grid`` holds its cells with row 0 at the BOTTOM (``get_structure()`` gives
the usual top-row-first array), a world's ``grid`` marks occupied cells and refuses overlaps.
Files are read and written by :mod:`voxelsim.worldfile` (one implementation of the format).
"""

from __future__ import annotations

import copy as _copy
from pathlib import Path

import numpy as np

import voxelsim as vs
from voxelgym.evogym.utils import VOXEL_TYPES, get_full_connectivity


class Pair:
    """Two ints with element-wise arithmetic (EvoGym's ``Pair``: ``pos``, ``grid_size``)."""

    def __init__(self, x: int, y: int) -> None:
        for v in (x, y):
            if isinstance(v, bool) or not isinstance(v, int | np.integer):
                raise TypeError(f"{v} is not instance of int")
        self.x, self.y = int(x), int(y)

    def __getitem__(self, key: int) -> int:
        if key not in (0, 1):
            raise IndexError("Pair can only be indexed with values 0 or 1")
        return self.x if key == 0 else self.y

    def _other(self, b) -> tuple[int, int]:
        if isinstance(b, Pair):
            return b.x, b.y
        if isinstance(b, int):
            return b, b
        raise TypeError(f"cannot combine Pair and {type(b)}")

    def __add__(self, b):
        bx, by = self._other(b)
        return Pair(self.x + bx, self.y + by)

    def __sub__(self, b):
        bx, by = self._other(b)
        return Pair(self.x - bx, self.y - by)

    def __mul__(self, b):
        bx, by = self._other(b)
        return Pair(self.x * bx, self.y * by)

    def __floordiv__(self, b):
        bx, by = self._other(b)
        return Pair(self.x // bx, self.y // by)

    __truediv__ = __floordiv__

    def __mod__(self, b):
        bx, by = self._other(b)
        return Pair(self.x % bx, self.y % by)

    def __eq__(self, b) -> bool:
        return isinstance(b, Pair) and (self.x, self.y) == (b.x, b.y)

    def __hash__(self) -> int:
        return hash((self.x, self.y))

    def __repr__(self) -> str:
        return f"({self.x}, {self.y})"

    def abs(self) -> Pair:
        return Pair(abs(self.x), abs(self.y))

    def each_max(self, b: Pair) -> Pair:
        return Pair(max(self.x, b.x), max(self.y, b.y))

    def each_min(self, b: Pair) -> Pair:
        return Pair(min(self.x, b.x), min(self.y, b.y))

    def copy(self) -> Pair:
        return Pair(self.x, self.y)


class WorldObject:
    """One named voxel object of a world (EvoGym's ``WorldObject``)."""

    def __init__(self) -> None:
        self.name = ""
        self.pos = Pair(0, 0)
        self.grid_size = Pair(0, 0)
        self.grid: np.ndarray = np.zeros((0, 0))
        self._connections: np.ndarray | None = None  # (m, 2) structure indices, None = full

    # -- constructors
    @classmethod
    def from_json(cls, file_path: str) -> WorldObject:
        """The single object of a world file (ValueError if it holds more than one)."""
        objects = vs.worldfile.read_world(file_path)
        if len(objects) != 1:
            raise ValueError(f"loaded file, {file_path}, contains more than one object")
        return cls._from_voxelsim(objects[0])

    def load_from_json(self, file_path: str) -> None:
        other = WorldObject.from_json(file_path)
        self.__dict__.update(other.__dict__)

    @classmethod
    def from_array(
        cls, name: str, structure: np.ndarray, connections: np.ndarray | None = None
    ) -> WorldObject:
        """An object from a structure (row 0 on top) and an optional ``(2, k)`` connections
        array (default: every pair of adjacent cells)."""
        out = cls()
        out.load_from_array(name, structure, connections)
        return out

    def load_from_array(
        self, name: str, structure: np.ndarray, connections: np.ndarray | None = None
    ) -> None:
        structure = np.asarray(structure)
        conn = None
        if connections is not None:
            conn = np.asarray(connections)
            conn = conn.T if conn.ndim == 2 and conn.shape[0] == 2 else conn
            cells = structure.size
            if conn.size and (
                conn.min() < 0
                or conn.max() >= cells
                or (structure.ravel()[conn.ravel().astype(int)] == 0).any()
            ):
                raise ValueError(f"could not load object {name} from array -- connections "
                                 "matrix contains invalid elements")  # fmt: skip
            conn = conn.astype(np.int64).reshape(-1, 2)
        self.name = name
        self.grid = np.flipud(structure)
        self.grid_size = Pair(int(self.grid.shape[1]), int(self.grid.shape[0]))
        self.pos = Pair(0, 0)
        self._connections = conn

    @classmethod
    def _from_voxelsim(cls, obj: vs.WorldObject) -> WorldObject:
        out = cls()
        out.name = obj.name
        out.grid = np.flipud(obj.structure)
        out.grid_size = Pair(int(obj.structure.shape[1]), int(obj.structure.shape[0]))
        out.pos = Pair(obj.x, obj.y)
        out._connections = None if obj.connections is None else obj.connections.copy()
        return out

    def to_voxelsim(self) -> vs.WorldObject:
        """This object as a :class:`voxelsim.WorldObject` (what the engine builds)."""
        return vs.WorldObject(self.name, self.get_structure().astype(np.int64), self.pos.x,
                              self.pos.y, self._connections)  # fmt: skip

    # -- placement
    def translate(self, dx: int, dy: int) -> None:
        """Move by ``(dx, dy)`` cells (ValueError for a negative position)."""
        self.set_pos(self.pos.x + dx, self.pos.y + dy)

    def set_pos(self, x: int, y: int) -> None:
        """Put the bottom-left cell at ``(x, y)`` (ValueError for a negative position)."""
        if x < 0 or y < 0:
            raise ValueError(f"new pos for object {self.name}, ({x}, {y}), is invalid. Pos "
                             "must be strictly non-negative")  # fmt: skip
        self.pos = Pair(int(x), int(y))

    def rename(self, name: str) -> None:
        self.name = name

    # -- queries
    def get_structure(self) -> np.ndarray:
        """The structure with row 0 on top, ``(h, w)``."""
        return np.flipud(self.grid)

    def get_connections(self) -> np.ndarray:
        """The glued cell pairs, ``(2, k)``, as indices into ``get_structure().ravel()``;
        as EvoGym's, each pair appears twice, once in each direction (its neighbour lists)."""
        one_way = (
            get_full_connectivity(self.get_structure()).T
            if self._connections is None
            else self._connections
        ).astype(np.int64)
        if one_way.size == 0:
            return np.zeros((2, 0), dtype=np.int64)
        return np.concatenate([one_way, one_way[:, ::-1]]).T

    def get_pos(self) -> tuple[int, int]:
        return (self.pos.x, self.pos.y)

    def get_name(self) -> str:
        return self.name

    @property
    def voxels(self) -> list[Pair]:
        """The non-empty cells, ``Pair(x, y)`` with y = 0 the bottom row of the object."""
        return [Pair(int(x), int(y)) for y, x in np.argwhere(self.grid != 0)]

    def copy(self) -> WorldObject:
        return _copy.deepcopy(self)

    def __repr__(self) -> str:
        return f"WorldObject({self.name!r}, pos={self.pos}, size={self.grid_size})"


class EvoWorld:
    """The layout of a world: named objects on a grid that grows to hold them."""

    def __init__(self) -> None:
        self.grid = np.array([[0]])
        self.grid_size = Pair(1, 1)
        self.objects: dict[str, WorldObject] = {}

    @classmethod
    def from_json(cls, file_path: str) -> EvoWorld:
        """A world from an EvoGym world file (ValueError naming the file on a bad one)."""
        out = cls()
        out.add_from_json(file_path)
        return out

    def add_from_json(self, file_path: str) -> None:
        for obj in vs.worldfile.read_world(file_path):
            if obj.name in self.objects:
                raise ValueError(f"cannot read in file {file_path} with duplicate object name:"
                                 f" {obj.name}")  # fmt: skip
            self.add_object(WorldObject._from_voxelsim(obj))

    def add_from_array(
        self,
        name: str,
        structure: np.ndarray,
        x: int,
        y: int,
        connections: np.ndarray | None = None,
    ) -> None:
        """Add an object from a structure with its bottom-left cell at ``(x, y)``."""
        obj = WorldObject.from_array(name, structure, connections)
        obj.set_pos(x, y)
        self.add_object(obj)

    def add_object(self, obj: WorldObject) -> None:
        """Add ``obj`` where its ``pos`` says; the grid grows as needed; an overlap (EvoGym's
        rule: any occupied cell inside the object's whole rectangle) is a ValueError."""
        if obj.name in self.objects:
            raise ValueError(f"cannot add object with duplicate name: {obj.name}")
        x0, y0 = obj.pos.x, obj.pos.y
        x1, y1 = x0 + obj.grid_size.x, y0 + obj.grid_size.y
        if x1 > self.grid_size.x or y1 > self.grid_size.y:
            grown = np.zeros((max(y1, self.grid_size.y), max(x1, self.grid_size.x)), dtype=int)
            grown[: self.grid.shape[0], : self.grid.shape[1]] = self.grid
            self.grid = grown
            self.grid_size = Pair(int(grown.shape[1]), int(grown.shape[0]))
        if np.sum(self.grid[y0:y1, x0:x1]) != 0:
            raise ValueError(f"cannot add object {obj.name} to world since it overlaps with an"
                             " existing object")  # fmt: skip
        self.grid[y0:y1, x0:x1] = obj.grid
        self.objects[obj.name] = obj

    def remove_object(self, obj_name: str) -> WorldObject:
        """Take an object out of the world and return it."""
        if obj_name not in self.objects:
            raise ValueError(f"world does not contain object named {obj_name}")
        obj = self.objects[obj_name].copy()
        x0, y0 = obj.pos.x, obj.pos.y
        self.grid[y0 : y0 + obj.grid_size.y, x0 : x0 + obj.grid_size.x] = 0
        del self.objects[obj_name]
        return obj

    def translate_object(self, obj_name: str, dx: int, dy: int) -> None:
        obj = self.remove_object(obj_name)
        obj.translate(dx, dy)
        try:
            self.add_object(obj)
        except ValueError:
            raise ValueError(
                f"cannot translate object {obj.name} in world since the "
                "translated object overlaps with an existing object"
            ) from None

    def move_object(self, obj_name: str, x: int, y: int) -> None:
        obj = self.remove_object(obj_name)
        obj.set_pos(x, y)
        try:
            self.add_object(obj)
        except ValueError:
            raise ValueError(
                f"cannot move object {obj.name} to desired location since it "
                "will overlap with an existing object"
            ) from None

    def pretty_print(self, voxels_per_line: int = 50) -> None:
        """Print the world, one character per cell: (R)igid, (S)oft, (H)orizontal and
        (V)ertical actuator, (F)ixed."""
        chars = {0: ". ", 1: "R ", 2: "S ", 3: "H ", 4: "V ", 5: "F "}
        for start in range(0, self.grid_size.x, voxels_per_line):
            stop = min(self.grid_size.x, start + voxels_per_line)
            for y in reversed(range(self.grid_size.y)):
                print(f"\n{y % 10} | ", end="")
                for x in range(start, stop):
                    print(chars[int(self.grid[y][x])], end="")
            print("\n   -" + "--" * (stop - start) + "\n    ", end="")
            print("".join(f"{x % 10} " for x in range(start, stop)))

    # -- this toolkit's additions
    def to_voxelsim(self) -> list[vs.WorldObject]:
        """The objects as :class:`voxelsim.WorldObject` (insertion order)."""
        return [obj.to_voxelsim() for obj in self.objects.values()]

    def save_json(self, file_path: str | Path) -> Path:
        """Write the world as an EvoGym world file (EvoGym reads it back)."""
        return vs.worldfile.write_world(self.to_voxelsim(), file_path)

    def __repr__(self) -> str:
        return f"EvoWorld({self.grid_size.x}x{self.grid_size.y}, objects={list(self.objects)})"


__all__ = ["VOXEL_TYPES", "EvoWorld", "Pair", "WorldObject"]
