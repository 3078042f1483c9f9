"""Random bodies x random actions on every task for whole episodes: no crash, no NaN, the
spaces kept (issue 29)."""

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import voxelgym
import voxelsim as vs


def random_body(rng: np.random.Generator) -> np.ndarray:
    """A connected 5x5 body with an actuator, EvoGym's sampling weights (3/7 empty)."""
    while True:
        body = rng.choice(5, size=(5, 5), p=[3 / 7, 1 / 7, 1 / 7, 1 / 7, 1 / 7])
        if np.isin(body, (3, 4)).any() and vs.is_connected(body):
            return body


@pytest.mark.parametrize("task", sorted(voxelgym.TASKS))
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_random_bodies_and_actions_run_whole_episodes(task, seed):
    rng = np.random.default_rng(seed)
    env = gym.make(voxelgym.env_id(task), body=random_body(rng))
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    steps = 0
    while True:
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        steps += 1
        assert np.isfinite(obs).all()
        assert np.isfinite(reward)
        assert obs.shape == env.observation_space.shape
        if terminated or truncated:
            break
    assert steps <= env.spec.max_episode_steps
    assert truncated == (steps == env.spec.max_episode_steps and not terminated)
