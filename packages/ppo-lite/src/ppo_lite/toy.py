"""A tiny deterministic vector env for tests and examples: a 1-D point mass to a target.

Each sub-env may have its own observation and action sizes (zero-padded, like voxelgym's
vector env with different bodies), so population training can be tested without a simulator.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space


class PointMassVectorEnv(VectorEnv):
    """Push a unit mass from x = -1 to the target x = +1 within ``horizon`` steps.

    Observation ``[x, v, target - x]`` (then zeros up to the sub-env's size); the force is the
    mean of the action entries, clipped to [-1, 1]; reward ``-|target - x|`` per step.
    Supports ``reset(options={"reset_mask": mask})``.
    """

    def __init__(
        self,
        dims: Sequence[tuple[int, int]],
        horizon: int = 50,
        dt: float = 0.1,
        pad_to: tuple[int, int] | None = None,
    ):
        super().__init__()
        self.num_envs = len(dims)
        self.obs_dims = np.array([d for d, _ in dims])
        self.action_dims = np.array([a for _, a in dims])
        D, A = int(self.obs_dims.max()), int(self.action_dims.max())
        if pad_to is not None:  # pad observations and actions to fixed sizes
            D, A = max(D, int(pad_to[0])), max(A, int(pad_to[1]))
        self._D = D
        self.single_observation_space = gym.spaces.Box(-10, 10, (D,), np.float32)
        self.single_action_space = gym.spaces.Box(-1, 1, (A,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.horizon, self.dt = horizon, dt
        self.x = np.full(self.num_envs, -1.0)
        self.v = np.zeros(self.num_envs)
        self.t = np.zeros(self.num_envs, dtype=np.int64)
        self._amask = np.arange(A)[None] < self.action_dims[:, None]

    def _obs(self) -> np.ndarray:
        out = np.zeros((self.num_envs, self._D), dtype=np.float32)
        full = np.stack([self.x, self.v, 1.0 - self.x], axis=1)
        for i, d in enumerate(self.obs_dims):
            out[i, : min(d, 3)] = full[i, : min(d, 3)]
        return out

    def reset(self, *, seed=None, options=None):
        mask = np.ones(self.num_envs, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
        self.x[mask], self.v[mask], self.t[mask] = -1.0, 0.0, 0
        return self._obs(), {}

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float64)
        force = np.clip((a * self._amask).sum(1) / self.action_dims, -1.0, 1.0)
        self.v = self.v + force * self.dt
        self.x = self.x + self.v * self.dt
        self.t += 1
        reward = -np.abs(1.0 - self.x)
        truncated = self.t >= self.horizon
        return self._obs(), reward, np.zeros(self.num_envs, dtype=bool), truncated, {}
