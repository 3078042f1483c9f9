"""The general path: co-design on any gymnasium env whose constructor takes ``body`` (and
``connections``), such as an ``EvoGymBase`` subclass written against ``voxelgym.evogym``.

Such an env is a black box: its observation size for a body is known only by building it,
and it steps one world per Python call. :class:`SingleEnvVector` puts single envs of one
body behind the vector-env interface ppo-lite trains through (padded spaces, ``obs_dims`` /
``action_dims``, ``reset(options={"reset_mask": ...})``, gymnasium's NEXT_STEP autoreset,
the v1 action shift), and a segment trains each body in a trainer of its own, so a body's
result never depends on which bodies share its shard. It is far slower than voxelgym's
batched engine (the codesign README gives the measured factor); registry tasks never take it.
"""

from __future__ import annotations

import functools
import inspect

import gymnasium as gym
import numpy as np

# Time per body-iteration against the batched engine on the same physics (Walker-v0's world
# and observation), from docs/benchmarks.md's Current figures (benchmarks/general_path.py).
MEASURED_COST = "about 4.6x the batched engine's time per body-iteration (2026-12-24)"


def engine_path(task: str) -> str:
    """How a run of ``task`` trains, in a line for ``codesign show``."""
    if is_registry_task(task):
        return "voxelgym's batched engine (every body of a shard in one engine call)"
    return (f"general path: gymnasium single envs of {task}, one body at a time, "
            f"{MEASURED_COST}")  # fmt: skip


def is_registry_task(task: str) -> bool:
    """Whether ``task`` is one of voxelgym's registry (the batched engine's path)."""
    import voxelgym

    try:
        voxelgym.task(task)
    except ValueError:
        return False
    return True


def _creator(task: str):
    """The callable a registered env id builds its env with (its entry point, loaded)."""
    entry = gym.spec(task).entry_point
    return gym.envs.registration.load_env_creator(entry) if isinstance(entry, str) else entry


def _parameters(task: str):
    return inspect.signature(_creator(task)).parameters


def body_env_spec(task: str) -> gym.envs.registration.EnvSpec | None:
    """The gymnasium spec of ``task`` if it is a registered env whose constructor takes a
    ``body``; ``None`` otherwise."""
    try:
        spec = gym.spec(task)
        parameters = _parameters(task)
    except (gym.error.Error, ImportError, AttributeError, TypeError, ValueError):
        return None
    return spec if "body" in parameters else None


def _takes(task: str, parameter: str) -> bool:
    """Whether the env's constructor takes ``parameter`` (or any keyword)."""
    parameters = _parameters(task)
    return parameter in parameters or any(
        p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()
    )


@functools.cache
def fingerprint(task: str) -> dict[str, str]:
    """An env id's definition as a run records it: its entry point, step limit and the
    source of the module that defines it."""
    import hashlib

    creator = _creator(task)
    module = inspect.getmodule(creator)
    try:
        source = inspect.getsource(module) if module is not None else ""
    except (OSError, TypeError):
        source = ""
    return {
        "entry_point": f"{creator.__module__}:{creator.__qualname__}",
        "max_episode_steps": str(gym.spec(task).max_episode_steps),
        "source": hashlib.sha256(source.encode()).hexdigest(),
    }


class SingleEnvVector:
    """``copies`` single envs of one body as the padded vector env ppo-lite trains in."""

    def __init__(
        self,
        task: str,
        body: np.ndarray,
        copies: int,
        action_shift: bool,
        connections=None,
        render_mode: str | None = None,
    ) -> None:
        kwargs = {"body": np.asarray(body)}
        if connections is not None:
            kwargs["connections"] = connections
        self.render_mode = render_mode
        if render_mode is not None and _takes(task, "render_mode"):
            kwargs["render_mode"] = render_mode
        self.envs = [gym.make(task, **kwargs) for _ in range(copies)]
        self.num_envs = copies
        self.action_shift = bool(action_shift)
        first = self.envs[0]
        self.single_observation_space = gym.spaces.Box(
            -np.inf, np.inf, (int(np.prod(first.observation_space.shape)),), np.float64
        )
        self.single_action_space = first.action_space
        self.obs_dims = np.full(copies, self.single_observation_space.shape[0], dtype=np.int64)
        self.action_dims = np.full(copies, first.action_space.shape[0], dtype=np.int64)
        self.episode_limits = np.array([e.spec.max_episode_steps or 0 for e in self.envs])
        self._needs_reset = np.zeros(copies, dtype=bool)
        self._obs = np.zeros((copies, self.single_observation_space.shape[0]))

    def reset(self, seed: int | None = None, options: dict | None = None):
        mask = (options or {}).get("reset_mask")
        which = range(self.num_envs) if mask is None else np.flatnonzero(mask)
        for i in which:
            obs, _ = self.envs[i].reset(seed=None if seed is None else int(seed) + int(i))
            self._obs[i] = np.ravel(obs)
            self._needs_reset[i] = False
        return self._obs.copy(), {}

    def step(self, actions: np.ndarray):
        n = self.num_envs
        rewards = np.zeros(n)
        terminated, truncated = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        space = self.single_action_space
        for i, env in enumerate(self.envs):
            if self._needs_reset[i]:  # gymnasium's NEXT_STEP autoreset
                obs, _ = env.reset()
                self._obs[i] = np.ravel(obs)
                self._needs_reset[i] = False
                continue
            a = np.asarray(actions[i][: self.action_dims[i]], dtype=np.float64)
            a = np.clip(a + (1.0 if self.action_shift else 0.0), space.low, space.high)
            obs, reward, term, trunc, _ = env.step(a)
            self._obs[i] = np.ravel(obs)
            rewards[i], terminated[i], truncated[i] = float(reward), bool(term), bool(trunc)
        self._needs_reset = terminated | truncated
        return self._obs.copy(), rewards, terminated, truncated, {}

    def render(self) -> tuple[np.ndarray, ...]:
        """One RGB frame per env: the env's own ``render()``, or, for an env built without a
        render mode (EvoGym's tutorial env takes none), its EvoGym viewer's image."""
        frames = []
        for env in self.envs:
            frame = env.render() if self.render_mode else None
            viewer = getattr(env.unwrapped, "default_viewer", None)
            if frame is None and viewer is not None:
                frame = viewer.render("img")
            if frame is None:
                raise ValueError(f"{env.spec.id} renders no frames (no render_mode, no viewer)")
            frames.append(np.asarray(frame))
        return tuple(frames)

    def close(self) -> None:
        for env in self.envs:
            env.close()


__all__ = ["SingleEnvVector", "body_env_spec", "engine_path", "fingerprint", "is_registry_task"]
