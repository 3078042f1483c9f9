"""EvoGym world files: reading, writing, round trips and clear errors (issue 29)."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import voxelsim as vs
from voxelsim import worldfile as wf

# A 4 x 3 world in EvoGym's layout: index = y * 4 + x with y = 0 the bottom row. "ground" is
# the bottom row (fixed), "box" a 2 x 2 block above it whose two bottom cells are not glued
# to each other (so not full connectivity).
SMALL = {
    "grid_width": 4,
    "grid_height": 3,
    "objects": {
        "ground": {
            "indices": [0, 1, 2, 3],
            "types": [5, 5, 5, 5],
            "neighbors": {"0": [1], "1": [0, 2], "2": [1, 3], "3": [2]},
        },
        "box": {
            "indices": [5, 6, 9, 10],
            "types": [1, 1, 1, 2],
            "neighbors": {"5": [9], "6": [10], "9": [5, 10], "10": [9, 6]},
        },
    },
}


def test_reading_places_objects_with_row_zero_on_top(tmp_path):
    path = tmp_path / "small.json"
    path.write_text(json.dumps(SMALL))
    ground, box = wf.read_world(path)
    assert (ground.name, ground.x, ground.y, ground.connections) == ("ground", 0, 0, None)
    np.testing.assert_array_equal(ground.structure, [[5, 5, 5, 5]])
    assert (box.name, box.x, box.y) == ("box", 1, 1)
    np.testing.assert_array_equal(box.structure, [[1, 2], [1, 1]])  # top row first
    # structure cells: 0 top left, 1 top right, 2 bottom left, 3 bottom right; 2-3 unglued
    assert sorted(map(tuple, box.connections.tolist())) == [(0, 1), (0, 2), (1, 3)]
    vs.build_world([ground, box])


def test_read_object_renames_and_moves(tmp_path):
    path = tmp_path / "one.json"
    path.write_text(json.dumps({"grid_width": 2, "grid_height": 1, "objects": {"peg": {
        "indices": [0, 1], "types": [5, 5], "neighbors": {"0": [1], "1": [0]}}}}))  # fmt: skip
    obj = wf.read_object(path, "peg2", 7, 3)
    assert (obj.name, obj.x, obj.y) == ("peg2", 7, 3)
    small = tmp_path / "small.json"
    small.write_text(json.dumps(SMALL))
    with pytest.raises(wf.WorldFileError, match="expected exactly one object, found 2"):
        wf.read_object(small)


def test_a_cell_without_neighbours_reads_as_an_object_without_connections(tmp_path):
    path = tmp_path / "block.json"
    path.write_text(json.dumps({"grid_width": 1, "grid_height": 1, "objects": {"b": {
        "indices": [0], "types": [1], "neighbors": {"0": []}}}}))  # fmt: skip
    (block,) = wf.read_world(path)
    assert block.connections is None  # a single cell: nothing to glue, full connectivity
    vs.build_world([block])


structures = st.tuples(st.integers(1, 4), st.integers(1, 4)).flatmap(
    lambda shape: st.lists(st.integers(0, 5), min_size=shape[0] * shape[1],
                           max_size=shape[0] * shape[1]).map(
        lambda cells: np.array(cells).reshape(shape))
)  # fmt: skip


@settings(max_examples=150)
@given(structures, st.integers(0, 5), st.integers(0, 5), st.data())
def test_write_then_read_is_the_identity(structure, x, y, data):
    """A file stores cells only: an object is the bounding box of its cells (EvoGym's rule),
    so structures are trimmed to theirs before the comparison."""
    if not vs.is_connected(structure):
        return
    rows = np.flatnonzero(structure.any(axis=1))
    cols = np.flatnonzero(structure.any(axis=0))
    structure = structure[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    full = vs.full_connectivity(structure)
    if len(full) and data.draw(st.booleans()):  # a random connected subset of the glue
        keep = data.draw(st.lists(st.booleans(), min_size=len(full), max_size=len(full)))
        conn = full[np.array(keep, dtype=bool)]
        if not vs.is_connected(structure, conn):
            conn = None
    else:
        conn = None
    objects = [vs.WorldObject("thing", structure, x, y, conn),
               vs.WorldObject("floor", np.full((1, 12), 5), 0, 12)]  # fmt: skip
    once = wf.parse_world(json.loads(json.dumps(wf.world_to_json(objects))))
    again = wf.parse_world(wf.world_to_json(once))
    for a, b, c in zip(objects, once, again, strict=True):
        for obj in (b, c):
            assert (obj.name, obj.x, obj.y) == (a.name, a.x, a.y)
            np.testing.assert_array_equal(obj.structure, a.structure)
            links = {tuple(sorted(p)) for p in (vs.full_connectivity(obj.structure)
                     if obj.connections is None else obj.connections).tolist()}  # fmt: skip
            want = {tuple(sorted(p)) for p in (vs.full_connectivity(a.structure)
                    if a.connections is None else a.connections).tolist()}  # fmt: skip
            assert links == want
    assert wf.world_to_json(once) == wf.world_to_json(again)


def test_write_world_saves_a_file_read_world_loads(tmp_path):
    objects = vs.worlds.carrier(np.full((5, 5), 3))
    path = wf.write_world(objects, tmp_path / "carrier.json")
    back = wf.read_world(path)
    assert [o.name for o in back] == [o.name for o in objects]
    np.testing.assert_array_equal(vs.build_world(back).pos0, vs.build_world(objects).pos0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{", r"is not valid JSON \(line 1"),
        ("[]", "expected a JSON object at the top level"),
        ('{"grid_height": 1, "objects": {}}', "field 'grid_width' must be an integer >= 1"),
        ('{"grid_width": 1, "grid_height": 1}', "field 'objects' must be a mapping"),
        ('{"grid_width": 2, "grid_height": 1, "objects": {"a": {"indices": [0, 1], '
         '"types": [5], "neighbors": {}}}}', "objects.a: 'types' has 1 entries for 2 indices"),
        ('{"grid_width": 2, "grid_height": 1, "objects": {"a": {"indices": [0], '
         '"types": [7], "neighbors": {}}}}', "objects.a: 'types' holds 7"),
        ('{"grid_width": 2, "grid_height": 1, "objects": {"a": {"indices": [0], '
         '"types": [5], "neighbors": {"0": [1]}}}}', r"neighbors\['0'\]|neighbors\[0\]"),
        ('{"grid_width": 3, "grid_height": 1, "objects": {"a": {"indices": [0, 2], '
         '"types": [5, 5], "neighbors": {}}}}', "objects.a: object 'a' is not connected"),
        ('{"grid_width": 2, "grid_height": 1, "objects": {"a": {"indices": [], '
         '"types": [], "neighbors": {}}}}', "field 'indices' is empty"),
        ('{"grid_width": 2, "grid_height": 1, "objects": {"a": {"indices": [0, 2], '
         '"types": [5, 5], "neighbors": {}}}}',
         r"objects.a: index 2 is cell \(0, 1\), above the declared grid_height 1"),
    ],
)  # fmt: skip
def test_a_malformed_file_names_the_file_and_the_field(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(wf.WorldFileError, match=message) as info:
        wf.read_world(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_grid_size_is_the_declared_size(tmp_path):
    path = tmp_path / "w.json"
    path.write_text('{"grid_width": 4, "grid_height": 3, "objects": {}}')
    assert wf.grid_size(path) == (4, 3)


def test_a_missing_file_is_one_line(tmp_path):
    with pytest.raises(wf.WorldFileError, match=r"world file .*nope\.json does not exist"):
        wf.read_world(tmp_path / "nope.json")
