"""A native vector env: many task envs (any bodies, any tasks) stepped by one voxelsim call."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike

import voxelsim as vs
from voxelgym import _observe, _tasks
from voxelgym.envs import ACTION_HIGH, ACTION_LOW, OBS_BOUND, build_task_world
from voxelgym.render import Camera, render_world


class VoxelVectorEnv(VectorEnv):
    """``num_envs`` EvoGym task envs stepped together through one batched simulator call.

    Args:
        bodies: One body grid per env.
        tasks: A bare task id for all envs (``"Carrier-v0"``) or one per env.
        connections: ``None`` (full connectivity) or one connection list (or None) per env.
        max_episode_steps: Truncation limit, as the registered single envs (500).
        action_shift: The v1 "+1" action convention (see the single envs).
        render_mode: ``"rgb_array"`` for :meth:`render`.
        pad_to: ``(obs_size, action_size)`` to pad to instead of the largest env (e.g.
            :func:`voxelgym.max_dims`), so that batches of different bodies share one shape.

    When every env has the same body and task, ``single_observation_space`` and
    ``single_action_space`` are the single env's spaces. Otherwise observations and actions
    are zero-padded to the largest env: ``obs_dims`` / ``action_dims`` give each env's true
    sizes and ``obs_mask`` / ``action_mask`` mark the valid entries; padded action entries are
    ignored. Autoreset follows gymnasium's default NEXT_STEP mode: the step after an episode
    ends resets that env and returns its first observation with reward 0.
    """

    metadata: ClassVar[dict] = {
        "render_modes": ["rgb_array"],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        bodies: Sequence[ArrayLike],
        tasks: str | Sequence[str] = "Walker-v0",
        connections: Sequence[ArrayLike | None] | None = None,
        max_episode_steps: int = 500,
        action_shift: bool = False,
        render_mode: str | None = None,
        pad_to: tuple[int, int] | None = None,
    ) -> None:
        super().__init__()
        n = len(bodies)
        if n == 0:
            raise ValueError("a vector env needs at least one body")
        names = [tasks] * n if isinstance(tasks, str) else list(tasks)
        if len(names) != n:
            raise ValueError(f"got {n} bodies but {len(names)} tasks")
        conns = [None] * n if connections is None else list(connections)
        if len(conns) != n:
            raise ValueError(f"got {n} bodies but {len(conns)} connection lists")
        if max_episode_steps <= 0:
            raise ValueError(f"max_episode_steps must be > 0, got {max_episode_steps}")
        self.specs = [_tasks.task(t) for t in names]
        worlds = [
            build_task_world(s, b, c) for s, b, c in zip(self.specs, bodies, conns, strict=True)
        ]
        self.sim = vs.Simulator(worlds)
        self.trackers = [_tasks.Tracker(self.sim, i, s) for i, s in enumerate(self.specs)]
        self.num_envs = n
        self.max_episode_steps = int(max_episode_steps)
        self.action_shift = bool(action_shift)
        self.render_mode = render_mode
        self.obs_dims = np.array([t.obs_dim for t in self.trackers])
        self.action_dims = self.sim.n_actuators.copy()
        d, m = int(self.obs_dims.max()), int(self.action_dims.max())
        if pad_to is not None:
            if pad_to[0] < d or pad_to[1] < m:
                raise ValueError(
                    f"pad_to {tuple(pad_to)} is smaller than the bodies need {(d, m)}"
                )
            d, m = int(pad_to[0]), int(pad_to[1])
        self.obs_mask = np.arange(d)[None, :] < self.obs_dims[:, None]
        self.action_mask = np.arange(m)[None, :] < self.action_dims[:, None]
        shift = 1.0 if self.action_shift else 0.0
        self.single_observation_space = gym.spaces.Box(-OBS_BOUND, OBS_BOUND, (d,), np.float32)
        self.single_action_space = gym.spaces.Box(
            ACTION_LOW - shift, ACTION_HIGH - shift, (m,), np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        first = np.asarray(bodies[0])
        self.homogeneous = all(
            s.name == self.specs[0].name and np.array_equal(np.asarray(b), first)
            for s, b in zip(self.specs, bodies, strict=True)
        ) and all(c is None for c in conns)
        self._elapsed = np.zeros(n, dtype=np.int64)
        self._needs_reset = np.zeros(n, dtype=bool)
        self._obs = np.zeros((n, d), dtype=np.float64)
        self._com = np.zeros((n, 4))
        self._has_box = np.array([t.box is not None for t in self.trackers])
        self._robot = np.concatenate([t.ranges[0] for t in self.trackers])
        self._box = np.concatenate([t.ranges[1] for t in self.trackers])
        self._kind = np.array([t.kind for t in self.trackers])
        self.camera = Camera()

    # -- helpers
    def _observe(self, envs: np.ndarray) -> None:
        """Observations and COMs of ``envs`` at the current snapshot, in one kernel call."""
        _observe.observe_worlds(
            self.sim, self._robot, self._box, self._kind, envs, self._obs, self._com, OBS_BOUND
        )

    def _infos(self, unstable: np.ndarray) -> dict:
        every = np.ones(self.num_envs, dtype=bool)
        return {
            "robot_com": self._com[:, :2].copy(),
            "_robot_com": every,
            "unstable": unstable.copy(),
            "_unstable": every,
            "package_com": np.where(self._has_box[:, None], self._com[:, 2:], np.nan),
            "_package_com": self._has_box.copy(),
        }

    # -- gymnasium API
    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        """Reset every env, or only those in ``options["reset_mask"]`` (gymnasium's partial
        reset, used by trainers that reset finished episodes in the same step); the tasks are
        deterministic, ``seed`` only seeds ``np_random``."""
        super().reset(seed=seed if isinstance(seed, int | None) else seed[0])
        mask = np.ones(self.num_envs, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (self.num_envs,) or mask.dtype != bool:
                raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},)")
        self.sim.reset(mask)
        self._elapsed[mask] = 0
        self._needs_reset[mask] = False
        self._observe(np.flatnonzero(mask))
        return self._obs.astype(np.float32), self._infos(np.zeros(self.num_envs, dtype=bool))

    def step(self, actions: ArrayLike):
        """Step all envs (autoresetting those whose episode ended at the previous step)."""
        n, m = self.num_envs, self.single_action_space.shape[0]
        try:
            acts = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"actions must be a ({n}, {m}) array of numbers") from None
        if acts.shape != (n, m):
            raise ValueError(f"actions must have shape ({n}, {m}), got {acts.shape}")
        bad = self.action_mask & ~np.isfinite(acts)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise ValueError(f"actions must be finite, got {acts[i, j]} for env {i}, actuator {j}")
        if self.action_shift:
            acts = acts + 1.0
        acts = np.where(self.action_mask, acts, 1.0)
        resetting = self._needs_reset.copy()
        stepping = ~resetting
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        if resetting.any():
            self.sim.reset(resetting)
            self._elapsed[resetting] = 0
        idx = np.flatnonzero(stepping)
        before = self._com.copy()  # COMs of the current snapshot, from the last observation
        unstable = self.sim.step(acts[:, : self.sim.max_actuators], active=stepping)
        self._observe(np.arange(n))
        for i in idx:
            t = self.trackers[i]
            after = (self._com[i, 0], self._com[i, 2], self._com[i, 3])
            coms = (before[i, 0], before[i, 2], before[i, 3])
            rewards[i], terminated[i] = t.outcome(coms, after, bool(unstable[i]))
        self._elapsed[stepping] += 1
        truncated[stepping] = (self._elapsed[stepping] >= self.max_episode_steps) & ~terminated[
            stepping
        ]
        self._needs_reset = terminated | truncated
        return self._obs.astype(np.float32), rewards, terminated, truncated, self._infos(unstable)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB frame per env when ``render_mode="rgb_array"``."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(render_world(self.sim, i, self.camera) for i in range(self.num_envs))
