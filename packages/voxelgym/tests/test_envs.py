"""The single envs: gymnasium contract, spaces, validation, info, action conventions."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import voxelgym
import voxelsim as vs

BODY = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)
TASKS = sorted(voxelgym.TASKS)


# check_env recommends a symmetric [-1, 1] action space; EvoGym's is [0.6, 1.6] by design
@pytest.mark.filterwarnings("ignore:.*symmetric and normalized space:UserWarning")
@pytest.mark.parametrize("task", TASKS)
def test_check_env_passes(task):
    env = gym.make(voxelgym.env_id(task), body=BODY)
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize(
    ("task", "head"),
    [("Walker-v0", 2), ("Carrier-v0", 6), ("Pusher-v0", 6), ("BridgeWalker-v0", 3)],
)
def test_spaces(task, head):
    env = gym.make(voxelgym.env_id(task), body=BODY)
    assert env.observation_space.shape == (head + 2 * 33,)
    assert env.observation_space.dtype == np.float32
    assert env.action_space == gym.spaces.Box(0.6, 1.6, (11,), np.float32)
    assert env.spec.max_episode_steps == 500
    assert all(
        s in env.unwrapped.__doc__
        for s in (
            "## Description",
            "## Action Space",
            "## Observation Space",
            "## Rewards",
            "## Starting State",
            "## Episode End",
            "## Arguments",
            "## Version History",
        )
    )


def test_truncation_at_500_steps_and_info():
    env = gym.make("voxelgym/Carrier-v0", body=np.full((5, 5), 3))
    _, info = env.reset(seed=1)
    assert set(info) == {"robot_com", "package_com", "unstable"}
    for t in range(500):
        _obs, _r, terminated, truncated, info = env.step(np.ones(25))
        assert not terminated
        assert truncated == (t == 499)
    assert info["package_com"].shape == (2,)


def test_action_shift_is_the_v1_convention():
    plain = gym.make("voxelgym/Walker-v0", body=BODY)
    shifted = gym.make("voxelgym/Walker-v0", body=BODY, action_shift=True)
    assert shifted.action_space.low[0] == pytest.approx(-0.4)
    plain.reset()
    shifted.reset()
    a = np.random.default_rng(0).uniform(-0.4, 0.6, 11)
    for _ in range(5):
        o1, r1, *_ = plain.step(a + 1.0)
        o2, r2, *_ = shifted.step(a)
    np.testing.assert_array_equal(o1, o2)
    assert r1 == r2


def test_float64_actions_reach_the_engine_unrounded():
    a = 1 + 0.5 * np.sin(np.arange(11) + 0.1)
    env = gym.make("voxelgym/Walker-v0", body=BODY).unwrapped
    env.reset()
    sim = vs.Simulator([vs.worlds.walker(BODY)])
    for _ in range(20):
        env.step(a)
        sim.step(a[None])
    np.testing.assert_array_equal(env.simulator.positions(0), sim.positions(0))


def test_unstable_step_gives_minus_three_and_terminates():
    body = np.array(
        [[1, 1, 2, 2, 1], [4, 3, 3, 4, 2], [3, 0, 1, 0, 3], [4, 0, 2, 0, 4], [3, 0, 0, 0, 3]]
    )
    env = gym.make("voxelgym/Walker-v0", body=body)
    env.reset()
    n = env.action_space.shape[0]
    for t in range(400):
        _, r, terminated, _truncated, info = env.step(1 + 0.5 * np.sin(0.2 * t + np.arange(n)))
        if terminated:
            break
    assert t + 1 == 303  # EvoGym ends this episode at step 303 (physics §12)
    assert info["unstable"]
    assert r == pytest.approx(-3.0)  # the snapshot did not move: only the penalty


@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("robot", "2-D grid"),
        (np.array([1, 2, 3]), "2-D grid"),
        (np.array([[1, 9]]), "unknown material 9"),
        (np.array([[3, 0, 3]]), "not connected"),
        (np.array([[1, 2]]), "no actuator"),
    ],
)
def test_bad_bodies(body, match):
    with pytest.raises(ValueError, match=match):
        gym.make("voxelgym/Walker-v0", body=body)


def test_bad_actions_and_task_names():
    env = gym.make("voxelgym/Pusher-v0", body=BODY)
    env.reset()
    with pytest.raises(ValueError, match=r"shape \(11,\)"):
        env.step(np.ones(10))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(11, np.inf))
    with pytest.raises(ValueError, match="unknown task 'Swimmer-v0'"):
        voxelgym.env_id("Swimmer-v0")


def test_readme_table_lists_every_task():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "README.md").read_text()
    for spec in voxelgym.TASKS.values():
        row = f"| {spec.family} | `{spec.id}` | {spec.max_episode_steps} | {spec.summary} |"
        assert row in text, f"README's task table lacks {spec.id}"


def test_there_are_evogym_s_32_tasks_and_the_alias():
    assert len(voxelgym.TASKS) == 32
    env = gym.make("voxelgym/WingspanMaximizer-v0", body=BODY)
    assert env.unwrapped.task.id == "WingspanMazimizer-v0"


def test_an_unknown_task_names_the_closest():
    with pytest.raises(ValueError, match="unknown task 'Climbr-v0'; did you mean Climber-v0"):
        voxelgym.task("Climbr-v0")
    with pytest.raises(ValueError, match="known tasks: Balancer-v0"):
        voxelgym.VoxelVectorEnv([BODY], "nothing-like-it")


def test_a_body_overlapping_the_terrain_is_refused_naming_task_and_cell():
    with pytest.raises(ValueError, match=r"Climber-v0: a 8x8 body at cell \(1, 1\) overlaps "
                       r"'pipe' at cell \(6, 8\)"):  # fmt: skip
        gym.make("voxelgym/Climber-v0", body=np.full((8, 8), 3))


def test_a_body_holding_fixed_material_is_refused_naming_the_cell():
    body = np.full((3, 3), 3)
    body[1, 2] = 5
    with pytest.raises(ValueError, match=r"Walker-v0: the robot body holds material 5 "
                       r"\(fixed\) at row 1, column 2; fixed voxels are terrain"):  # fmt: skip
        gym.make("voxelgym/Walker-v0", body=body)
    with pytest.raises(ValueError, match="holds material 5"):
        voxelgym.VoxelVectorEnv([body], "Walker-v0")


def glue(obj: vs.WorldObject) -> list[tuple[int, int]]:
    """An object's glued cell pairs, full connectivity spelled out."""
    pairs = obj.connections if obj.connections is not None else vs.full_connectivity(
        obj.structure)  # fmt: skip
    return sorted(tuple(sorted(map(int, p))) for p in pairs)


@pytest.mark.parametrize("task", sorted(vs.worlds.TASK_WORLDS))
def test_voxelsim_s_hand_built_worlds_equal_the_task_s_world_file(task):
    """voxelsim builds four worlds by hand (it sits below voxelgym's world files): each must
    be the world the task's file and robot_at make, object for object."""
    by_hand = vs.worlds.TASK_WORLDS[task](BODY)
    from_file = voxelgym.task_world(task, BODY)
    assert sorted(o.name for o in by_hand) == sorted(o.name for o in from_file)
    files = {o.name: o for o in from_file}
    for obj in by_hand:
        twin = files[obj.name]
        assert (obj.x, obj.y) == (twin.x, twin.y), obj.name
        np.testing.assert_array_equal(obj.structure, twin.structure)
        assert glue(obj) == glue(twin), obj.name
    built, twin = vs.build_world(by_hand), vs.build_world(from_file)
    np.testing.assert_array_equal(built.pos0, twin.pos0)
