"""Gymnasium envs for the EvoGym tasks on the voxelsim engine: one class per task of
:data:`voxelgym.taskspec.TASKS`, generated with its documentation from the task's entry."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

import voxelsim as vs
from voxelgym import _tasks
from voxelgym import taskspec as ts
from voxelgym.render import Window, camera_for, render_world

ACTION_LOW, ACTION_HIGH = vs.constants.ACTION_MIN, vs.constants.ACTION_MAX  # physics §3.1
OBS_BOUND = _tasks.OBS_BOUND


def check_action(action: ArrayLike, n: int) -> np.ndarray:
    """``action`` as float64 of shape ``(n,)`` (float64 input passes unrounded), or raise."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action must be {n} numbers, one per actuator, got {action!r}") from None
    if a.shape != (n,):
        raise ValueError(f"action must have shape ({n},), one per actuator, got {a.shape}")
    if not np.isfinite(a).all():
        i = int(np.flatnonzero(~np.isfinite(a))[0])
        raise ValueError(f"action must be finite, got {a[i]} for actuator {i}")
    return a


def build_task_world(
    spec: ts.Task, body: ArrayLike, connections: ArrayLike | None, layout=None
) -> vs.WorldModel:
    """The world model of ``spec`` for ``body``, with body errors raised as clear ValueErrors."""
    return vs.build_world(_tasks.task_world(spec, body, connections, layout))


# EvoGym's render options (EvoGymBase.render): voxelgym draws no grid and prints no speed,
# so hide_grid and verbose change nothing; its background is white, so hide_background too
RENDER_OPTIONS = ("verbose", "hide_background", "hide_grid", "hide_edges", "hide_voxels")


def check_render_options(options: dict | None) -> dict[str, bool]:
    """EvoGym's ``render_options`` (a dict of the :data:`RENDER_OPTIONS` flags), checked."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"render_options must be a dict of flags, got {options!r}")
    unknown = sorted(set(options) - set(RENDER_OPTIONS))
    if unknown:
        raise ValueError(f"unknown render option(s) {unknown}; known: {', '.join(RENDER_OPTIONS)}")
    return {key: bool(value) for key, value in options.items()}


class VoxelEnv(gym.Env):
    """Base class of the task envs; see the subclasses for the documentation of each task."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array", "human", "img", "screen"],  # the last two: EvoGym's names
        "render_fps": 50,
    }
    task_name: ClassVar[str] = ""

    def __init__(
        self,
        body: ArrayLike,
        connections: ArrayLike | None = None,
        render_mode: str | None = None,
        action_shift: bool = False,
        render_options: dict[str, bool] | None = None,
        resolution: tuple[int, int] = (640, 320),
        dtype: type = np.float32,
    ) -> None:
        self.task = ts.task(self.task_name)
        if np.dtype(dtype) not in (np.float32, np.float64):
            raise ValueError(f"dtype must be float32 or float64 (EvoGym's), got {dtype!r}")
        self.dtype = np.dtype(dtype)
        self.render_options = check_render_options(render_options)
        render_mode = {"img": "rgb_array", "screen": "human"}.get(render_mode, render_mode)
        if render_mode not in (None, "rgb_array", "human"):
            raise ValueError(
                f"render_mode must be None, 'rgb_array' (EvoGym's 'img') or 'human' (EvoGym's "
                f"'screen'), got {render_mode!r}"
            )
        self._window = Window() if render_mode == "human" else None
        self.body = np.array(body)
        self.connections = connections
        self._layout = self.task.layout(np.random.default_rng(0)) if self.task.layout else None
        world = build_task_world(self.task, body, connections, self._layout)
        self.simulator = vs.Simulator([world])
        self.programs = _tasks.Programs(self.simulator, [self.task])
        self.runtime = _tasks.EnvTask(self.task, self.programs, 0)
        self.n_actuators = int(self.simulator.n_actuators[0])
        self.action_shift = bool(action_shift)
        shift = 1.0 if self.action_shift else 0.0
        self.action_space = gym.spaces.Box(
            ACTION_LOW - shift, ACTION_HIGH - shift, (self.n_actuators,), self.dtype
        )
        self.observation_space = gym.spaces.Box(
            -OBS_BOUND, OBS_BOUND, (self.runtime.obs_dim,), self.dtype
        )
        self.render_mode = render_mode
        self.camera = camera_for(resolution)
        self._obs = np.zeros((1, self.runtime.obs_dim))
        self._measures: list[float] = []

    def _observe(self) -> np.ndarray:
        self.programs.run(np.zeros(1, dtype=np.int64), self._obs)
        return self._obs[0].astype(self.dtype)  # a copy, in either dtype

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Back to the initial state. Tasks with a random layout or random goals draw them
        from ``self.np_random`` (seeded by ``seed``); ``options={"layout": {name: (x, y)}}``
        or ``options={"episode": state}`` sets them instead (to replay a given episode).
        The other tasks are deterministic."""
        super().reset(seed=seed)
        options = options or {}
        unknown = sorted(set(options) - {"layout", "episode"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; known: layout, episode")
        if self.task.layout is not None:
            layout = options.get("layout") or self.task.layout(self.np_random)
            if layout != self._layout:
                model = build_task_world(self.task, self.body, self.connections, layout)
                self.simulator.set_layout(0, model)
                self._layout = layout
        elif "layout" in options:
            raise ValueError(f"{self.task.id} has no random layout to set")
        self.simulator.reset()
        self.runtime.new_episode(self.np_random, options.get("episode"))
        obs = self._observe()
        self._measures = self.runtime.measures()
        return obs, self.runtime.info(False)

    def step(self, action: ArrayLike):
        """One env step: 30 substeps of 1e-4 s with the given target length fractions."""
        a = check_action(action, self.n_actuators)
        if self.action_shift:
            a = a + 1.0
        before = self._measures
        unstable = bool(self.simulator.step(a[None])[0])
        obs = self._observe()
        self._measures = after = self.runtime.measures()
        reward, terminated = self.runtime.outcome(before, after, unstable)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, self.runtime.info(unstable)

    def render(self) -> np.ndarray | None:
        """An RGB frame ``(H, W, 3)`` uint8 following the robot (``rgb_array``), or the frame
        shown in a window (``human``; one clear error without a display)."""
        if self.render_mode is None:
            return None
        frame = render_world(self.simulator, 0, self.camera, self.task.tracked,
                             edges=not self.render_options.get("hide_edges"),
                             voxels=not self.render_options.get("hide_voxels"))  # fmt: skip
        if self.render_mode == "human":
            self._window.show(frame)
            return None
        return frame

    def close(self) -> None:
        if self._window is not None:
            self._window.close()


def docstring(task: ts.Task) -> str:
    """The env's documentation in gymnasium's sections, written from the task's entry."""
    rows = (piece.describe() for piece in task.observation)
    table = "\n".join(f"    | {n} | {w} | {u} |" for n, w, u in rows)
    start = (
        "Random: " + ("the object layout " if task.layout else "")
        + ("the episode's goals " if task.new_episode and task.values else "")
        + "are drawn from ``np_random`` at every reset."
        if task.randomised and (task.layout or task.values)
        else "Deterministic: the body at rest where the task places it."
    )  # fmt: skip
    evogym = task.evogym_class.rsplit(":", 1)[-1]  # "evogym.envs.walk:WalkingFlat": the class
    return f"""{task.id}: {task.summary} (EvoGym ``{evogym}``).

    ## Description
    The robot's whole body array is placed with its bottom-left cell at grid cell
    {task.robot_at} of the world ``{task.world}`` (EvoGym's world file).

    ## Action Space
    ``Box(0.6, 1.6, (n_actuators,), float32)``: one entry per actuator voxel (materials 3 and 4)
    in row-major order, top row first: the target length of its two driven springs as a
    fraction of their rest length, clipped to [0.6, 1.6]. With ``action_shift=True`` the space
    is ``Box(-0.4, 0.6)`` and 1 is added (the v1 EvoGym convention).

    ## Observation Space
    ``Box(-100, 100, ({task.head_size()} + 2n,), float32)``, n = number of robot points, in order:

    | size | observation | unit |
    | --- | --- | --- |
{table}

    ## Rewards
    {task.description} An unstable step costs {ts.UNSTABLE_COST:g} and ends the episode.

    ## Starting State
    {start}

    ## Episode End
    Terminated by the task's goal or failure conditions (see Rewards) or an unstable step;
    truncated after {task.max_episode_steps} steps.

    ## Arguments
    ``gymnasium.make("voxelgym/{task.id}", body=grid, connections=None, render_mode=None,
    action_shift=False, render_options=None, resolution=(640, 320), dtype=np.float32)``:
    ``body`` a 2-D int grid of materials 0 empty, 1 rigid, 2 soft, 3 horizontal and 4
    vertical actuator (row 0 on top), connected, with an actuator; ``connections`` an
    optional ``(m, 2)`` list of glued cell index pairs (default: full connectivity);
    ``render_mode="rgb_array"`` draws frames of ``resolution`` pixels (a view 40 voxels
    wide) without a display; ``render_options`` EvoGym's flags (``hide_edges``,
    ``hide_voxels``, ...). Under EvoGym's plain id (``import voxelgym.evogym.envs``) frames
    are EvoGym's 1200 x 600, and spaces and observations float64 as EvoGym's (``dtype``;
    float32 otherwise).

    ## Version History
    - v0/v1/v2 as EvoGym 2.0.0's task of the same id, re-implemented on voxelsim.
"""


def env_class(task: ts.Task) -> type[VoxelEnv]:
    """The env class of ``task`` (``Walker-v0`` -> ``WalkerEnv``, ``Balancer-v1`` ->
    ``BalancerV1Env``)."""
    base, version = task.id.rsplit("-", 1)
    name = f"{base}Env" if version == "v0" else f"{base}{version.upper()}Env"
    return type(name, (VoxelEnv,), {"__doc__": docstring(task), "task_name": task.id,
                                    "__module__": __name__})  # fmt: skip


ENV_CLASSES: dict[str, type[VoxelEnv]] = {}  # task id -> its env class


def _add_class(task: ts.Task) -> None:
    cls = env_class(task)
    globals()[cls.__name__] = cls
    ENV_CLASSES[task.id] = cls


import voxelgym.suite  # noqa: E402, F401  (fills the task table)

ts.on_register(_add_class)
