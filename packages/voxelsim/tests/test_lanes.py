"""Lane groups (voxelsim._lanes): worlds of one topology stepped together give, bit for bit,
the numbers each would get alone, whatever the group's size, masks, resets or verdicts."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import KINDS, random_body, seeds, small_world

import voxelsim as vs
from voxelsim._lanes import NL
from voxelsim._pack import LANES_MIN

TASKS = sorted(vs.worlds.TASK_WORLDS)


def _assert_same_world(batch: vs.Simulator, i: int, alone: vs.Simulator) -> None:
    for which in ("current", "previous"):
        np.testing.assert_array_equal(
            batch.positions(i, which=which), alone.positions(0, which=which)
        )
        np.testing.assert_array_equal(
            batch.velocities(i, which=which), alone.velocities(0, which=which)
        )
    assert batch.steps[i] == alone.steps[0]


def _lockstep(worlds: list, steps: int, seed: int, p_active: float = 1.0) -> int:
    """Step ``worlds`` as one batch and each alone with the same actions and masks, resetting
    unstable worlds; assert every verdict and state is the same. Returns the unstable count."""
    batch = vs.Simulator(worlds)
    alone = [vs.Simulator([w]) for w in worlds]
    rng = np.random.default_rng(seed)
    n_unstable = 0
    for _ in range(steps):
        acts = rng.uniform(0.5, 1.7, (len(worlds), batch.max_actuators))
        active = rng.random(len(worlds)) < p_active
        verdict = batch.step(acts, active=active)
        for i, sim in enumerate(alone):
            if active[i]:
                assert sim.step(acts[i : i + 1, : sim.max_actuators])[0] == verdict[i]
            else:
                assert not verdict[i]
            if verdict[i]:
                sim.reset()
        batch.reset(verdict)
        n_unstable += int(verdict.sum())
    for i, sim in enumerate(alone):
        _assert_same_world(batch, i, sim)
    return n_unstable


def test_identical_worlds_are_grouped_in_lanes_and_pairs_are_not() -> None:
    body = random_body(0)
    carrier, walker = vs.worlds.TASK_WORLDS["Carrier-v0"], vs.worlds.TASK_WORLDS["Walker-v0"]
    sim = vs.Simulator([carrier(body)] * 6 + [walker(body)] * 2 + [carrier(body)])
    topo = sim._topo
    groups = [tuple(int(w) for w in row[:n]) for row, n in zip(topo.g_w, topo.g_n, strict=True)]
    # the seven Carrier worlds: a group of NL, then a group of the other three (>= LANES_MIN)
    assert NL == 4
    assert LANES_MIN == 3
    assert groups == [(0, 1, 2, 3), (4, 5, 8), (6,), (7,)]
    assert topo.g_lanes.tolist() == [True, True, False, False]
    alone = vs.Simulator([carrier(body)] * 4, lanes=False)._topo
    assert alone.g_n.tolist() == [1, 1, 1, 1]
    assert not alone.g_lanes.any()


@pytest.mark.parametrize("kind", KINDS)
@settings(max_examples=2, deadline=None)
@given(seed=seeds, copies=st.integers(LANES_MIN, NL + 1))
def test_lane_groups_equal_worlds_stepped_alone(kind, seed, copies):
    """Small worlds cover the y < 0 plane, fixed anchors and boxes; a fifth copy runs alone."""
    world = small_world(kind, random_body(seed, (3, 3)))
    assert vs.Simulator([world] * copies)._topo.g_lproj.any()  # projected in the lanes
    _lockstep([world] * copies, 25, seed)


def test_lanes_on_the_y0_plane_equal_worlds_stepped_alone() -> None:
    """A robot with no terrain rests on the y < 0 plane (physics §3.3), whose terms the lanes
    keep in their own columns."""
    world = [vs.WorldObject("robot", random_body(7), 0, 0)]
    sim = vs.Simulator([world] * NL)
    sim.step(np.ones((NL, sim.max_actuators)))
    assert sim._state.g_plane.all()
    assert (sim.positions(0)[:, 1] < 0).any()
    _lockstep([world] * NL, 20, 7)


@pytest.mark.parametrize("task", TASKS)
@settings(max_examples=1, deadline=None)
@given(seed=seeds)
def test_task_world_lanes_with_masks_equal_worlds_stepped_alone(task, seed):
    """Four envs of one body on a task world, some of them idle in each call; BridgeWalker's
    group is too big to project in its lanes (``_pack.LANE_PROJECT_BYTES``), the others do."""
    world = vs.worlds.TASK_WORLDS[task](random_body(seed))
    if task == "BridgeWalker-v0":
        assert not vs.Simulator([world] * NL)._topo.g_lproj.any()
    _lockstep([world] * NL, 40, seed, p_active=0.7)


@pytest.mark.parametrize("lane", [0, 2])
def test_an_unstable_lane_stops_alone_and_the_others_go_on(lane) -> None:
    """Crushing one world's robot makes its step unstable (physics §5.6): that lane's step ends
    at the substep of the verdict, as alone, and the other lanes' steps are unaffected."""
    body = random_body(5)
    world = vs.worlds.TASK_WORLDS["Walker-v0"](body)
    batch = vs.Simulator([world] * NL)
    alone = [vs.Simulator([world]) for _ in range(NL)]
    acts = np.random.default_rng(1).uniform(0.6, 1.6, (3, NL, batch.max_actuators))
    for a in acts[:2]:
        batch.step(a)
        for i, sim in enumerate(alone):
            sim.step(a[i : i + 1])
    robot = batch.object_slice(lane, "robot")
    pts = robot.stop - robot.start
    crushed = np.random.default_rng(2).uniform(0.0, 0.05, (pts, 2)) + batch.com(lane, "robot")
    for sim, rows in ((batch, robot), (alone[lane], alone[lane].object_slice(0, "robot"))):
        sim._state.pos[rows] = crushed
        sim._state.pos_last[rows] = crushed  # between steps pos_last == pos (State)
    verdict = batch.step(acts[2])
    assert verdict.tolist() == [i == lane for i in range(NL)]
    for i, sim in enumerate(alone):
        assert sim.step(acts[2, i : i + 1])[0] == (i == lane)
        np.testing.assert_array_equal(sim._state.pos, batch._state.pos[batch.object_slice(i)])
        np.testing.assert_array_equal(sim._state.vel, batch._state.vel[batch.object_slice(i)])
        _assert_same_world(batch, i, sim)
    # the rest lengths the unstable lane reached go on in its next steps, as alone
    batch.reset(verdict)
    alone[lane].reset()
    for a in np.random.default_rng(3).uniform(0.6, 1.6, (3, NL, batch.max_actuators)):
        assert not batch.step(a).any()
        for i, sim in enumerate(alone):
            sim.step(a[i : i + 1])
    for i, sim in enumerate(alone):
        _assert_same_world(batch, i, sim)
