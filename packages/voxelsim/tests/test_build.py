"""The model builder (physics §2): counts, sharing, stiffness, surfaces, validation."""

import numpy as np
import pytest

import voxelsim as vs
from voxelsim import constants as K

BENCH = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)


def robot(grid, x=0, y=0, connections=None):
    return vs.build_world([vs.WorldObject("robot", grid, x, y, connections)])


@pytest.mark.parametrize(
    ("task", "total"),
    # point counts EvoGym 2.0.0 reports for the benchmark body (shared/evogym-ref bench.json)
    [("Walker-v0", 235), ("Carrier-v0", 247), ("Pusher-v0", 247), ("BridgeWalker-v0", 353)],
)
def test_point_counts_match_evogym(task, total):
    model = vs.build_world(vs.worlds.TASK_WORLDS[task](BENCH))
    assert model.n_points == total
    robot_info = model.object("robot")
    assert robot_info.points == slice(0, 33)
    assert model.n_actuators == 11
    assert model.objects[0].name == "robot"  # robots load first


def test_full_block_has_36_points_and_expected_springs():
    m = robot(np.full((5, 5), 2))
    assert m.n_points == 36
    # 5*6 horizontal + 6*5 vertical sides, 2 diagonals per cell
    assert m.n_springs == 30 + 30 + 50
    assert (m.stiffness[m.rest0 == K.SIDE_REST] == K.K_SOFT_SIDE).all()
    assert (m.stiffness[m.rest0 == K.DIAG_REST] == K.K_SOFT_DIAG).all()


def test_cells_touching_only_at_a_corner_get_separate_points():
    # cells (1, 0) and (2, 1) meet only at a corner; both shared neighbours are empty
    m = robot(np.array([[3, 3, 3], [3, 0, 3], [0, 3, 3]]))
    a, b = m.cell_corners[3, 3], m.cell_corners[5, 0]  # BR of (1, 0), TL of (2, 1)
    np.testing.assert_array_equal(m.pos0[a], m.pos0[b])
    assert a != b
    assert m.n_points == 16


def test_corner_shared_through_an_l_shape():
    m = robot(np.array([[3, 0], [3, 3]]))
    assert m.n_points == 8  # 3 cells, the inner corner is one point
    top, bl, br = m.cell_corners
    assert top[2] == bl[0]
    assert top[3] == bl[1] == br[0]


def test_initial_positions_follow_the_spec_rounding():
    m = robot(np.full((2, 3), 3), x=7, y=3)
    sx, top = 7 * 0.1, 3 * 0.1 + 2 * 0.1
    expect = {(sx + c * 0.1, top - r * 0.1) for r in range(3) for c in range(4)}
    assert {tuple(p) for p in m.pos0} == expect


def test_shared_side_takes_the_later_soft_or_actuator_cell():
    m = robot(np.array([[2, 3]]))  # soft left of actuator: shared side is the actuator's
    shared = m.cell_sides[0, 1]
    assert shared == m.cell_sides[1, 3]
    assert m.stiffness[shared] == K.K_ACT_SIDE
    m = robot(np.array([[3, 2]]))
    assert m.stiffness[m.cell_sides[0, 1]] == K.K_SOFT_SIDE
    m = robot(np.array([[1, 3]]))
    assert m.stiffness[m.cell_sides[0, 1]] == K.K_ACT_SIDE
    assert m.stiffness[m.cell_sides[0, 3]] == K.K_RIGID_SIDE


def test_surface_sides_point_outward():
    m = robot(np.array([[1]]))
    pos = m.pos0
    for side, normal in zip(range(4), [(0, 1), (1, 0), (0, -1), (-1, 0)], strict=True):
        a, b = m.cell_side_ends[0, side]
        e = pos[b] - pos[a]
        n = np.array([-e[1], e[0]]) / np.hypot(*e)
        np.testing.assert_allclose(n, normal, atol=1e-12)
    assert m.cell_surface.all()


def test_actuators_drive_their_width_or_height_springs():
    m = robot(np.array([[3, 4]]))
    h, v = m.act_springs
    assert set(h) == {m.cell_sides[0, 0], m.cell_sides[0, 2]}  # top, bottom
    assert set(v) == {m.cell_sides[1, 3], m.cell_sides[1, 1]}  # left, right


def test_fixed_cells_fix_their_points():
    m = vs.build_world([vs.worlds.bridge_terrain()])
    assert m.fixed.sum() == 182  # floor and pillars (EvoGym BridgeWalker minus robot: 353-33)
    assert not m.fixed[m.cell_corners[m.cell_material == K.SOFT]].all()


@pytest.mark.parametrize(
    ("grid", "match"),
    [
        (np.array([1, 2, 3]), "non-empty 2-D grid"),
        (np.zeros((0, 3)), "non-empty 2-D grid"),
        (np.array([[1, 7]]), "unknown material 7 at row 0, column 1"),
        (np.array([[1.5, 3]]), "integer material codes"),
        (np.array([[True, False]]), "integer material codes"),
        (np.zeros((2, 2)), "is empty"),
        (np.array([[3, 0, 3]]), "not connected"),
        (np.array([[3, 0], [0, 3]]), "not connected"),
    ],
)
def test_bad_structures(grid, match):
    with pytest.raises(ValueError, match=match):
        vs.WorldObject("robot", grid, 0, 0)


def test_bad_connections_and_placement():
    with pytest.raises(ValueError, match="not 4-adjacent"):
        vs.WorldObject("r", np.full((2, 2), 3), 0, 0, connections=[(0, 3)])
    with pytest.raises(ValueError, match="touches empty cell"):
        vs.WorldObject("r", np.array([[3, 0]]), 0, 0, connections=[(0, 1)])
    with pytest.raises(ValueError, match="not connected"):
        vs.WorldObject("r", np.array([[3, 3]]), 0, 0, connections=np.zeros((0, 2)))
    with pytest.raises(ValueError, match="x must be an integer"):
        vs.WorldObject("r", np.array([[3]]), 0.5, 0)
    with pytest.raises(ValueError, match="overlap at grid cell"):
        vs.build_world([vs.WorldObject("a", [[3]], 0, 0), vs.WorldObject("b", [[2]], 0, 0)])
    with pytest.raises(ValueError, match="unique"):
        vs.build_world([vs.WorldObject("a", [[3]], 0, 0), vs.WorldObject("a", [[2]], 1, 0)])
    with pytest.raises(ValueError, match="no actuator"):
        vs.worlds.walker(np.full((3, 3), 1))
