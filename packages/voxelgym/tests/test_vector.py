"""The native vector env equals gymnasium's SyncVectorEnv over the single envs."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import SyncVectorEnv

import voxelgym

BODIES = [
    np.array(
        [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
    ),
    np.array(
        [[1, 1, 2, 2, 1], [4, 3, 3, 4, 2], [3, 0, 1, 0, 3], [4, 0, 2, 0, 4], [3, 0, 0, 0, 3]]
    ),
    np.array([[3, 3, 3], [4, 2, 4], [1, 0, 1]]),
]


@pytest.mark.parametrize("task", sorted(voxelgym.TASKS))
def test_same_body_equals_sync_vector_env(task):
    n, steps, limit = 3, 45, 20  # short limit to exercise truncation and autoreset
    sync = SyncVectorEnv(
        [lambda: gym.make(voxelgym.env_id(task), body=BODIES[1], max_episode_steps=limit)] * n
    )
    ours = voxelgym.VoxelVectorEnv([BODIES[1]] * n, task, max_episode_steps=limit)
    assert ours.homogeneous
    assert ours.single_observation_space == sync.single_observation_space
    assert ours.single_action_space == sync.single_action_space
    o1, _ = sync.reset(seed=0)
    o2, _ = ours.reset(seed=0)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        a = rng.uniform(0.6, 1.6, (n, ours.single_action_space.shape[0]))
        r1 = sync.step(a)
        r2 = ours.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)


def test_mixed_bodies_and_tasks_equal_single_envs():
    tasks = ["Walker-v0", "Carrier-v0", "BridgeWalker-v0"]
    limit = 15
    ours = voxelgym.VoxelVectorEnv(BODIES, tasks, max_episode_steps=limit)
    assert not ours.homogeneous
    singles = [
        gym.make(voxelgym.env_id(t), body=b, max_episode_steps=limit)
        for t, b in zip(tasks, BODIES, strict=True)
    ]
    obs, _ = ours.reset(seed=0)
    done = [False] * 3
    for i, env in enumerate(singles):
        o, _ = env.reset()
        np.testing.assert_array_equal(obs[i, : ours.obs_dims[i]], o)
        assert not obs[i, ours.obs_dims[i] :].any()
    rng = np.random.default_rng(1)
    for _ in range(40):
        a = rng.uniform(0.6, 1.6, ours.action_space.shape)
        obs, rew, term, trunc, info = ours.step(a)
        for i, env in enumerate(singles):
            if done[i]:
                o, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(a[i, : ours.action_dims[i]])
            done[i] = te or tr
            np.testing.assert_array_equal(obs[i, : ours.obs_dims[i]], o)
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
    assert info["_package_com"].tolist() == [False, True, False]


def test_vector_env_validates_input():
    env = voxelgym.VoxelVectorEnv(BODIES[:2], "Walker-v0")
    env.reset()
    with pytest.raises(ValueError, match=r"shape \(2, 11\)"):
        env.step(np.ones((2, 5)))
    bad = np.ones((2, 11))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="env 1, actuator 0"):
        env.step(bad)
    with pytest.raises(ValueError, match="2 bodies but 1 tasks"):
        voxelgym.VoxelVectorEnv(BODIES[:2], ["Walker-v0"])


def test_pad_to_a_fixed_size_changes_nothing_but_the_padding():
    bodies = BODIES[:2]
    pad = voxelgym.max_dims("Carrier-v0")
    assert pad == (110, 25)  # 6 + 2 x 52 points, 25 actuators
    plain = voxelgym.VoxelVectorEnv(bodies, "Carrier-v0")
    padded = voxelgym.VoxelVectorEnv(bodies, "Carrier-v0", pad_to=pad)
    assert padded.single_observation_space.shape == (110,)
    assert padded.single_action_space.shape == (25,)
    d, m = plain.single_observation_space.shape[0], plain.single_action_space.shape[0]
    o1, _ = plain.reset(seed=0)
    o2, _ = padded.reset(seed=0)
    np.testing.assert_array_equal(o2[:, :d], o1)
    assert not o2[:, d:].any()
    rng = np.random.default_rng(0)
    for _ in range(5):
        a = rng.uniform(0.6, 1.6, (2, m))
        wide = np.concatenate([a, np.full((2, 25 - m), np.nan)], axis=1)  # padding is ignored
        r1 = plain.step(a)
        r2 = padded.step(wide)
        np.testing.assert_array_equal(r2[0][:, :d], r1[0])
        np.testing.assert_array_equal(r2[1], r1[1])
    with pytest.raises(ValueError, match="smaller than the bodies need"):
        voxelgym.VoxelVectorEnv(bodies, "Carrier-v0", pad_to=(10, 2))


def _connected(g: np.ndarray) -> bool:
    cells = {(int(r), int(c)) for r, c in np.argwhere(g > 0)}
    if not cells:
        return False
    todo, seen = [next(iter(cells))], set()
    while todo:
        r, c = todo.pop()
        if (r, c) in seen:
            continue
        seen.add((r, c))
        todo += [n for n in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)) if n in cells]
    return seen == cells


def test_max_dims_bounds_every_body_including_diagonal_contacts():
    """Bodies whose cells touch diagonally have more points than the full grid."""
    rng = np.random.default_rng(3)
    bodies = []
    while len(bodies) < 60:
        g = np.where(rng.random((5, 5)) < 0.45, 0, rng.integers(3, 5, (5, 5)))
        if _connected(g):
            bodies.append(g)
    stairs = np.array(
        [[3, 3, 0, 0, 0], [0, 3, 3, 0, 0], [0, 0, 3, 3, 0], [0, 0, 0, 3, 3], [0, 0, 0, 0, 3]]
    )  # side-connected, every bend a diagonal split
    bodies.append(stairs)
    for task in voxelgym.TASKS:
        full = voxelgym.VoxelVectorEnv([np.full((5, 5), 4)], task).obs_dims[0]
        env = voxelgym.VoxelVectorEnv(bodies, task)
        obs_max, act_max = voxelgym.max_dims(task)
        assert env.obs_dims.max() <= obs_max
        assert env.action_dims.max() <= act_max
        assert env.obs_dims.max() > full  # the full grid is not the largest body
        voxelgym.VoxelVectorEnv(bodies, task, pad_to=(obs_max, act_max))


def test_mixed_tasks_with_random_resets_equal_single_envs():
    """Catcher's layout and BiWalk's goals are drawn per env at every reset, from env i's
    generator seeded with seed + i, exactly as single envs seeded that way draw them."""
    tasks = ["Catcher-v0", "BidirectionalWalker-v0", "Jumper-v0", "Catcher-v0"]
    bodies = [BODIES[0], BODIES[1], BODIES[0], BODIES[1]]
    limit = 12
    ours = voxelgym.VoxelVectorEnv(bodies, tasks, max_episode_steps=limit)
    singles = [gym.make(voxelgym.env_id(t), body=b, max_episode_steps=limit)
               for t, b in zip(tasks, bodies, strict=True)]  # fmt: skip
    obs, _ = ours.reset(seed=10)
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=10 + i)
        np.testing.assert_array_equal(obs[i, : ours.obs_dims[i]], o)
    layouts = {ours._layouts[0]["package"]}
    done = [False] * len(tasks)
    rng = np.random.default_rng(2)
    for _ in range(40):
        a = rng.uniform(0.6, 1.6, ours.action_space.shape)
        obs, rew, term, trunc, _ = ours.step(a)
        layouts.add(ours._layouts[0]["package"])
        for i, env in enumerate(singles):
            if done[i]:
                o, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(a[i, : ours.action_dims[i]])
            done[i] = te or tr
            np.testing.assert_array_equal(obs[i, : ours.obs_dims[i]], o)
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
    assert len(layouts) > 1  # the package really moved between episodes


def test_each_env_truncates_at_its_tasks_registered_length_unless_told():
    """EvoGym registers 300 to 1000 steps per task: a vector env of mixed tasks keeps each
    env's own limit by default, and ``max_episode_steps`` sets one for all."""
    tasks = ["Lifter-v0", "Climber-v0", "Walker-v0", "Hurdler-v0"]
    bodies = [BODIES[1]] * len(tasks)
    mixed = voxelgym.VoxelVectorEnv(bodies, tasks)
    registered = [voxelgym.task(t).max_episode_steps for t in tasks]
    assert registered == [300, 400, 500, 1000]
    np.testing.assert_array_equal(mixed.episode_limits, registered)
    forced = voxelgym.VoxelVectorEnv(bodies, tasks, max_episode_steps=7)
    np.testing.assert_array_equal(forced.episode_limits, [7] * len(tasks))
    for name in sorted(voxelgym.TASKS):
        env = voxelgym.VoxelVectorEnv([BODIES[1]], name)
        assert env.episode_limits.tolist() == [gym.spec(voxelgym.env_id(name)).max_episode_steps]


def test_a_short_task_truncates_at_its_registered_length_as_the_single_env():
    task, body = "Lifter-v0", BODIES[1]
    ours = voxelgym.VoxelVectorEnv([body], task)
    single = gym.make(voxelgym.env_id(task), body=body)
    ours.reset(seed=0)
    single.reset(seed=0)
    action = np.ones((1, ours.single_action_space.shape[0]))
    for step in range(1, 301):
        mine = ours.step(action)
        theirs = single.step(action[0])
        assert bool(mine[3][0]) == bool(theirs[3]), step
        assert bool(mine[2][0]) == bool(theirs[2]), step
        if mine[2][0]:
            pytest.fail(f"{task} terminated at step {step}; the test needs a steady body")
    assert mine[3][0]
    assert step == voxelgym.task(task).max_episode_steps
