"""The Simulator API: shapes, validation, state access."""

import os
import subprocess
import sys

import numpy as np
import pytest
from strategies import random_body

import voxelsim as vs


@pytest.fixture
def sim():
    return vs.Simulator([vs.worlds.carrier(random_body(1)), vs.worlds.walker(random_body(2))])


def test_action_shape_and_finiteness_are_checked(sim):
    n = sim.max_actuators
    with pytest.raises(ValueError, match=rf"actions must have shape \(2, {n}\)"):
        sim.step(np.ones((2, n + 1)))
    bad = np.ones((2, n))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="finite, got nan for world 1, actuator 0"):
        sim.step(bad)
    assert sim.steps.tolist() == [0, 0]  # checked before any world is stepped
    pad = np.ones((2, n))
    pad[1, sim.n_actuators[1] :] = np.nan  # padding beyond a world's actuators is ignored
    assert sim.step(pad).shape == (2,)
    with pytest.raises(ValueError, match="bool array of shape"):
        sim.step(np.ones((2, n)), active=[1, 0])


def test_snapshots(sim):
    n = sim.max_actuators
    start = sim.com(0, "robot")
    sim.step(np.ones((2, n)))
    sim.step(np.ones((2, n)))
    assert sim.steps.tolist() == [2, 2]
    np.testing.assert_array_equal(sim.com(0, "robot", "initial"), start)
    assert sim.positions(0, "package").shape == (12, 2)
    assert sim.velocities(1).shape == (sim.models[1].n_points, 2)
    assert not np.array_equal(sim.positions(0, which="previous"), sim.positions(0))
    with pytest.raises(KeyError, match="no object named 'box'"):
        sim.com(0, "box")
    with pytest.raises(ValueError, match="which must be"):
        sim.positions(0, which="later")
    with pytest.raises(IndexError):
        sim.positions(5)


def test_restore_is_a_reset_to_a_stored_snapshot_alone_and_in_lanes():
    """Restoring snapshot 0 steps on exactly as a reset does; restoring a later snapshot
    (finite-difference velocity restarting at the RK4 velocity, as EvoGym's revert) steps on
    the same twice, and the same in a lane group of four worlds as alone."""
    body = np.array([[3, 3, 3], [4, 1, 4], [3, 0, 3]])
    acts = np.random.default_rng(0).uniform(0.6, 1.6, (40, 1, 7))
    ends = {}
    for worlds in (1, 4):
        sim = vs.Simulator([vs.worlds.walker(body)] * worlds)
        rows = sim.object_slice(0)
        start = [arr[rows].copy() for arr in sim.snapshot()]
        kept = []
        for t, a in enumerate(acts):
            if t == 15:
                kept = [arr[rows].copy() for arr in sim.snapshot()]
            sim.step(np.repeat(a, worlds, axis=0))
        first_end = sim.positions(0)
        alone = np.arange(worlds) == 0
        runs = []
        for snapshot, at in ((start, 0), (kept, 15), (kept, 15)):
            sim.restore(0, *snapshot, at)
            assert sim.steps[0] == at
            np.testing.assert_array_equal(sim.positions(0), snapshot[0])
            for a in acts[at:]:
                sim.step(np.repeat(a, worlds, axis=0), active=alone)
            runs.append(sim.positions(0))
        np.testing.assert_array_equal(runs[0], first_end)  # from step 0: as after a reset
        np.testing.assert_array_equal(runs[1], runs[2])
        assert np.isfinite(runs[1]).all()
        ends[worlds] = runs[1]
    np.testing.assert_array_equal(ends[1], ends[4])


def test_restore_refuses_bad_states_in_one_line():
    sim = vs.Simulator([vs.worlds.walker(np.array([[3, 3], [4, 4]]))])
    pos, vel = (arr.copy() for arr in sim.snapshot())
    with pytest.raises(ValueError, match=r"positions must have shape \(\d+, 2\)"):
        sim.restore(0, pos[:3], vel, 0)
    with pytest.raises(ValueError, match="velocities must be finite"):
        sim.restore(0, pos, np.full_like(vel, np.nan), 0)
    with pytest.raises(ValueError, match="steps must be a count"):
        sim.restore(0, pos, vel, -1)
    with pytest.raises(IndexError):
        sim.restore(1, pos, vel, 0)


def test_orientation_at_reset_is_the_small_evogym_quirk():
    body = np.array(
        [[1, 1, 2, 2, 1], [4, 3, 3, 4, 2], [3, 0, 1, 0, 3], [4, 0, 2, 0, 4], [3, 0, 0, 0, 3]]
    )
    sim = vs.Simulator([vs.worlds.bridge_walker(body)])
    theta = sim.orientation(0, "robot")
    assert 0.0 <= theta < 1e-2  # EvoGym reports ~5.35e-4 for body B (physics §12)


def test_orientation_of_a_rotated_body():
    pts = np.random.default_rng(0).normal(size=(10, 2))
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])  # +90 degrees, counter-clockwise
    assert vs.orientation(pts @ rot.T, pts) == pytest.approx(np.pi / 2, abs=1e-6)


_PLAIN_PYTHON = """
import sys
import numpy as np
import voxelsim as vs
body = np.array([[3, 3, 0], [0, 1, 4], [2, 2, 4]])
sim = vs.Simulator([vs.worlds.carrier(body)] * 3 + [vs.worlds.walker(body)])
acts = np.random.default_rng(0).uniform(0.6, 1.6, (2, 4, sim.max_actuators))
for a in acts:
    sim.step(a)
np.save(sys.argv[1], np.concatenate([sim.positions(w) for w in range(4)]))
"""


def test_the_kernels_run_as_plain_python_with_the_same_numbers(tmp_path):
    """With NUMBA_DISABLE_JIT=1 (for debugging with pdb or coverage) the same kernels run as
    Python code, lane group included, and give the compiled build's numbers bit for bit."""
    out = {}
    for jit in ("0", "1"):
        path = tmp_path / f"jit{jit}.npy"
        env = dict(os.environ, NUMBA_DISABLE_JIT=jit)
        subprocess.run([sys.executable, "-c", _PLAIN_PYTHON, str(path)], check=True, env=env)
        out[jit] = np.load(path)
    np.testing.assert_array_equal(out["0"], out["1"])


def _catcher_like(dx: int, dy: int) -> list:
    """A robot under a soft box resting on fixed pegs, all shifted by (dx, dy) cells."""
    body = np.array([[3, 3, 3], [4, 2, 4], [3, 0, 3]])
    return [
        vs.WorldObject("robot", body, 5, 1),
        vs.WorldObject("ground", np.full((1, 30), 5), 0, 0),
        vs.WorldObject("box", np.full((2, 3), 2), 6 + dx, 12 + dy),
        vs.WorldObject("peg", np.full((1, 5), 5), 4 + dx, 10 + dy),
    ]


@pytest.mark.parametrize("lanes", [False, True])
def test_set_layout_equals_a_world_built_there(lanes):
    """Moving objects for the next reset (Catcher's layout) gives bit for bit the world built
    at the new cells, alone and in a lane group of identical worlds."""
    n = 4 if lanes else 1
    moved = vs.Simulator([_catcher_like(0, 0)] * n, lanes=lanes)
    fresh = vs.Simulator([_catcher_like(0, 0)] * (n - 1) + [_catcher_like(-3, 2)], lanes=lanes)
    rng = np.random.default_rng(0)
    acts = rng.uniform(0.6, 1.6, (30, n, moved.max_actuators))
    for a in acts[:10]:  # the moved world has a history before its layout changes
        moved.step(a)
    moved.set_layout(n - 1, _catcher_like(-3, 2))
    moved.reset()
    for a in acts:
        u1, u2 = moved.step(a), fresh.step(a)
        np.testing.assert_array_equal(u1, u2)
        np.testing.assert_array_equal(moved.positions(n - 1), fresh.positions(n - 1))
    np.testing.assert_array_equal(
        moved.positions(n - 1, which="initial"), fresh.positions(n - 1, which="initial")
    )


def test_set_layout_refuses_another_world():
    sim = vs.Simulator([_catcher_like(0, 0)])
    other = _catcher_like(0, 0)
    other[2] = vs.WorldObject("box", np.full((2, 2), 2), 6, 12)
    with pytest.raises(ValueError, match="differs from the old in more than the positions"):
        sim.set_layout(0, other)
