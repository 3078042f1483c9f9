"""A native vector env: many task envs (any bodies, any tasks) stepped by one voxelsim call."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike

import voxelsim as vs
from voxelgym import _tasks
from voxelgym import taskspec as ts
from voxelgym.envs import ACTION_HIGH, ACTION_LOW, OBS_BOUND, build_task_world
from voxelgym.render import Camera, render_world


class VoxelVectorEnv(VectorEnv):
    """``num_envs`` EvoGym task envs stepped together through one batched simulator call.

    Args:
        bodies: One body grid per env.
        tasks: A bare task id for all envs (``"Carrier-v0"``) or one per env.
        connections: ``None`` (full connectivity) or one connection list (or None) per env.
        max_episode_steps: Truncation limit of every env; ``None`` (the default): each env's
            task's registered limit (``voxelgym.task(id).max_episode_steps``, EvoGym's
            registration: 300 to 1000 steps), as the registered single envs.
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
        max_episode_steps: int | None = None,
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
        if max_episode_steps is not None and max_episode_steps <= 0:
            raise ValueError(f"max_episode_steps must be > 0, got {max_episode_steps}")
        self.specs = [ts.task(t) for t in names]
        self.episode_limits = np.array(
            [s.max_episode_steps if max_episode_steps is None else max_episode_steps
             for s in self.specs],
            dtype=np.int64,
        )  # fmt: skip
        self.bodies = [np.asarray(b) for b in bodies]
        self.connections = conns
        self._layouts = [
            s.layout(np.random.default_rng(0)) if s.layout else None for s in self.specs
        ]
        worlds = [
            build_task_world(s, b, c, lay)
            for s, b, c, lay in zip(self.specs, bodies, conns, self._layouts, strict=True)
        ]
        self.simulator = vs.Simulator(worlds)
        self.programs = _tasks.Programs(self.simulator, self.specs)
        self.runtimes = [_tasks.EnvTask(s, self.programs, i) for i, s in enumerate(self.specs)]
        self.num_envs = n
        self.action_shift = bool(action_shift)
        self.render_mode = render_mode
        self.obs_dims = self.programs.obs_dims.copy()
        self.action_dims = self.simulator.n_actuators.copy()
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
            s.id == self.specs[0].id and np.array_equal(np.asarray(b), first)
            for s, b in zip(self.specs, bodies, strict=True)
        ) and all(c is None for c in conns)
        self._elapsed = np.zeros(n, dtype=np.int64)
        self._needs_reset = np.zeros(n, dtype=bool)
        self._obs = np.zeros((n, d), dtype=np.float64)
        self._measures: list[list[float]] = [[] for _ in range(n)]
        names = sorted({m.name for s in self.specs for m in s.measures if isinstance(m, ts.Com)})
        # per measured object: which envs measure its COM, and at which column of the
        # measurements (fixed by each task), so that info is two array reads per step
        self._com_columns = {
            name: np.array([rt.com_at.get(name, -1) for rt in self.runtimes]) for name in names
        }
        self._rngs = [seeding.np_random(None)[0] for _ in range(n)]
        self._randomised = np.array([s.randomised for s in self.specs])
        self.camera = Camera()

    # -- helpers
    def _begin_episodes(self, envs: np.ndarray) -> None:
        """Reset ``envs`` in the simulator (moving objects first where the task draws a new
        layout) and start their episode state."""
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[envs] = True
        for i in envs:
            spec = self.specs[i]
            if spec.layout is not None:
                layout = spec.layout(self._rngs[i])
                if layout != self._layouts[i]:
                    self._layouts[i] = layout
                    model = build_task_world(spec, self.bodies[i], self.connections[i], layout)
                    self.simulator.set_layout(int(i), model)
        self.simulator.reset(mask)
        for i in envs:
            self.runtimes[i].new_episode(self._rngs[i])
        self._elapsed[mask] = 0
        self.programs.run(envs, self._obs)
        for i in envs:
            self._measures[i] = self.runtimes[i].measures()

    def _infos(self, unstable: np.ndarray) -> dict:
        every = np.ones(self.num_envs, dtype=bool)
        out = {"unstable": unstable.copy(), "_unstable": every}
        rows = np.arange(self.num_envs)
        meas = self.programs.meas
        for name, col in self._com_columns.items():
            has = col >= 0
            values = np.full((self.num_envs, 2), np.nan)
            values[has, 0] = meas[rows[has], col[has]]
            values[has, 1] = meas[rows[has], col[has] + 1]
            out[f"{name}_com"], out[f"_{name}_com"] = values, has
        return out

    # -- gymnasium API
    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        """Reset every env, or only those in ``options["reset_mask"]`` (gymnasium's partial
        reset, used by trainers that reset finished episodes in the same step). Env ``i``'s
        reset randomness (a task's layout or goals) comes from its own generator, seeded
        with ``seed + i`` (or ``seed[i]``) as ``SyncVectorEnv`` seeds its envs."""
        super().reset(seed=seed if isinstance(seed, int | None) else seed[0])
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else seed
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} ints")
            self._rngs = [seeding.np_random(int(s))[0] for s in seeds]
        mask = np.ones(self.num_envs, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (self.num_envs,) or mask.dtype != bool:
                raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},)")
        self._needs_reset[mask] = False
        self._begin_episodes(np.flatnonzero(mask))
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
            self._begin_episodes(np.flatnonzero(resetting))
        idx = np.flatnonzero(stepping)
        unstable = self.simulator.step(acts[:, : self.simulator.max_actuators], active=stepping)
        self.programs.run(idx, self._obs)
        for i in idx:
            rt = self.runtimes[i]
            after = rt.measures()
            rewards[i], terminated[i] = rt.outcome(self._measures[i], after, bool(unstable[i]))
            self._measures[i] = after
        self._elapsed[stepping] += 1
        over = self._elapsed[stepping] >= self.episode_limits[stepping]
        truncated[stepping] = over & ~terminated[stepping]
        self._needs_reset = terminated | truncated
        return self._obs.astype(np.float32), rewards, terminated, truncated, self._infos(unstable)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB frame per env when ``render_mode="rgb_array"``."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(
            render_world(self.simulator, i, self.camera, self.specs[i].tracked)
            for i in range(self.num_envs)
        )
