"""EvoGym's world files (``.json``) read into and written from :class:`WorldObject` lists.

The format (EvoGym's Design Tool and ``EvoWorld.from_json``): ``grid_width``,
``grid_height`` and ``objects``, a mapping from object name to ``indices`` (cells as
``y * grid_width + x``, with ``y = 0`` the BOTTOM row of the world), ``types`` (the material
of each cell, 0..5) and ``neighbors`` (for each index, as a string key, the indices it is
glued to). An object sits at the bottom-left corner of its cells' bounding box; its structure
is that box with row 0 on TOP, as every structure in this package. An object whose glue is
full connectivity (every pair of 4-adjacent cells) reads with ``connections=None``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from voxelsim import constants as K
from voxelsim._build import WorldObject, full_connectivity


class WorldFileError(ValueError):
    """A world file is missing, unreadable or malformed; the message names the file and field."""


def read_world(path: str | Path) -> list[WorldObject]:
    """Every object of an EvoGym world file, in the file's order.

    Raises:
        WorldFileError: the file does not exist, is not JSON, or a field is missing or wrong.
    """
    return parse_world(_load(path), str(path))


def read_object(
    path: str | Path, name: str | None = None, x: int | None = None, y: int | None = None
) -> WorldObject:
    """The single object of a world file (EvoGym's ``WorldObject.from_json``), optionally
    renamed and moved so its bottom-left cell is at ``(x, y)`` (``set_pos``)."""
    objects = read_world(path)
    if len(objects) != 1:
        raise WorldFileError(f"{path}: expected exactly one object, found {len(objects)}")
    obj = objects[0]
    return place(obj, name or obj.name, obj.x if x is None else x, obj.y if y is None else y)


def place(obj: WorldObject, name: str, x: int, y: int) -> WorldObject:
    """A copy of ``obj`` named ``name`` with its bottom-left cell at ``(x, y)``."""
    return WorldObject(name, obj.structure, x, y, obj.connections)


def parse_world(data: Any, source: str = "world") -> list[WorldObject]:
    """Objects from parsed world-file data (``source`` names it in errors)."""
    width, height = _header(data, source)
    objects = data.get("objects")
    if not isinstance(objects, Mapping):
        raise WorldFileError(f"{source}: field 'objects' must be a mapping of name to object")
    return [_parse_object(name, raw, width, height, f"{source}: objects.{name}")
            for name, raw in objects.items()]  # fmt: skip


def grid_size(path: str | Path) -> tuple[int, int]:
    """A world file's declared ``(grid_width, grid_height)``: every object's cells lie in it
    (:func:`read_world` refuses a cell outside)."""
    return _header(_load(path), str(path))


def world_to_json(objects: Iterable[WorldObject]) -> dict[str, Any]:
    """EvoGym world-file data for ``objects`` (the inverse of :func:`parse_world`)."""
    objects = list(objects)
    names = [o.name for o in objects]
    if len(set(names)) != len(names):
        raise ValueError(f"object names must be unique, got {names}")
    width = max((o.x + o.structure.shape[1] for o in objects), default=1)
    height = max((o.y + o.structure.shape[0] for o in objects), default=1)
    out: dict[str, Any] = {"grid_width": width, "grid_height": height, "objects": {}}
    for obj in objects:
        h, w = obj.structure.shape

        def index(cell: int, obj=obj, h=h, w=w) -> int:
            row, col = divmod(cell, w)
            return (obj.y + h - 1 - row) * width + obj.x + col

        cells = [int(c) for c in np.flatnonzero(obj.structure.ravel() != K.EMPTY)]
        cells.sort(key=index)
        pairs = full_connectivity(obj.structure) if obj.connections is None else obj.connections
        neighbors: dict[int, list[int]] = {c: [] for c in cells}
        for a, b in {(min(int(a), int(b)), max(int(a), int(b))) for a, b in pairs}:
            neighbors[a].append(index(b))
            neighbors[b].append(index(a))
        out["objects"][obj.name] = {
            "indices": [index(c) for c in cells],
            "types": [int(obj.structure.flat[c]) for c in cells],
            "neighbors": {str(index(c)): sorted(neighbors[c]) for c in cells},
        }
    return out


def write_world(objects: Iterable[WorldObject], path: str | Path) -> Path:
    """Save ``objects`` as an EvoGym world file that EvoGym and :func:`read_world` load."""
    path = Path(path)
    path.write_text(json.dumps(world_to_json(objects), indent=1) + "\n")
    return path


# ------------------------------------------------------------------------------ parsing
def _load(path: str | Path) -> Any:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise WorldFileError(
            f"world file {path} is not UTF-8 text (byte {exc.start}: {exc.reason})"
        ) from None
    except FileNotFoundError:
        raise WorldFileError(f"world file {path} does not exist") from None
    except OSError as exc:
        raise WorldFileError(f"world file {path} cannot be read: {exc.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise WorldFileError(
            f"world file {path} is not valid JSON (line {exc.lineno}: {exc.msg})"
        ) from None


def _header(data: Any, source: str) -> tuple[int, int]:
    """The declared ``(grid_width, grid_height)`` of parsed world-file data."""
    if not isinstance(data, Mapping):
        raise WorldFileError(f"{source}: expected a JSON object at the top level")
    return _positive_int(data, "grid_width", source), _positive_int(data, "grid_height", source)


def _positive_int(data: Mapping, field: str, source: str) -> int:
    value = data.get(field)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise WorldFileError(f"{source}: field {field!r} must be an integer >= 1, got {value!r}")
    return value


def _int_list(raw: Mapping, field: str, where: str) -> list[int]:
    values = raw.get(field)
    if not isinstance(values, list) or not all(
        isinstance(v, int) and not isinstance(v, bool) for v in values
    ):
        raise WorldFileError(f"{where}: field {field!r} must be a list of integers")
    return values


def _parse_object(name: str, raw: Any, width: int, height: int, where: str) -> WorldObject:
    if not isinstance(raw, Mapping):
        raise WorldFileError(f"{where}: expected an object with indices, types and neighbors")
    indices = _int_list(raw, "indices", where)
    types = _int_list(raw, "types", where)
    neighbors = raw.get("neighbors")
    if not indices:
        raise WorldFileError(f"{where}: field 'indices' is empty (an object needs a cell)")
    if len(types) != len(indices):
        raise WorldFileError(
            f"{where}: 'types' has {len(types)} entries for {len(indices)} indices"
        )
    if not isinstance(neighbors, Mapping):
        raise WorldFileError(f"{where}: field 'neighbors' must map each index to a list")
    if len(set(indices)) != len(indices) or min(indices) < 0:
        raise WorldFileError(f"{where}: 'indices' must be distinct integers >= 0")
    if max(indices) >= width * height:
        top = max(indices)
        raise WorldFileError(
            f"{where}: index {top} is cell ({top % width}, {top // width}), above the declared "
            f"grid_height {height} (rows 0..{height - 1}); raise grid_height or move the object"
        )
    bad = [t for t in types if t not in K.MATERIALS or t == K.EMPTY]
    if bad:
        raise WorldFileError(f"{where}: 'types' holds {bad[0]}, not a material 1..5")
    xs = [i % width for i in indices]
    ys = [i // width for i in indices]
    x0, y0 = min(xs), min(ys)
    w, h = max(xs) - x0 + 1, max(ys) - y0 + 1
    grid = np.zeros((h, w), dtype=np.int64)
    cell_of = {}
    for i, x, y, t in zip(indices, xs, ys, types, strict=True):
        cell = (h - 1 - (y - y0)) * w + (x - x0)
        grid.flat[cell] = t
        cell_of[i] = cell
    pairs = set()
    for i in indices:
        linked = neighbors.get(str(i), [])
        if not isinstance(linked, list):
            raise WorldFileError(f"{where}: neighbors[{i!r}] must be a list of indices")
        for j in linked:
            if j not in cell_of:
                raise WorldFileError(f"{where}: neighbors[{i!r}] names {j!r}, not a cell of it")
            a, b = sorted((cell_of[i], cell_of[j]))
            pairs.add((a, b))
    connections = np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)
    full = {tuple(p) for p in full_connectivity(grid).tolist()}
    try:
        if pairs == full:
            return WorldObject(name, grid, x0, y0)
        return WorldObject(name, grid, x0, y0, connections)
    except ValueError as exc:
        raise WorldFileError(f"{where}: {exc}") from None
