"""Gymnasium envs for the EvoGym tasks on the voxelsim engine."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

import voxelsim as vs
from voxelgym import _tasks
from voxelgym.render import Camera, render_world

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


def build_task_world(spec: _tasks.Task, body: ArrayLike, connections: ArrayLike | None):
    """The world of ``spec`` for ``body``, with body errors raised as clear ValueErrors."""
    if isinstance(body, str | bytes) or body is None:
        raise ValueError(f"body must be a 2-D grid of material codes 0..4, got {body!r}")
    return vs.build_world(spec.world(body, connections))


class VoxelEnv(gym.Env):
    """Base class of the task envs; see the subclasses for the documentation of each task."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 50}
    task_name: ClassVar[str] = ""

    def __init__(
        self,
        body: ArrayLike,
        connections: ArrayLike | None = None,
        render_mode: str | None = None,
        action_shift: bool = False,
    ) -> None:
        self.task = _tasks.task(self.task_name)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.body = np.array(body)
        self.sim = vs.Simulator([build_task_world(self.task, body, connections)])
        self.tracker = _tasks.Tracker(self.sim, 0, self.task)
        self.n_actuators = int(self.sim.n_actuators[0])
        self.action_shift = bool(action_shift)
        shift = 1.0 if self.action_shift else 0.0
        self.action_space = gym.spaces.Box(
            ACTION_LOW - shift, ACTION_HIGH - shift, (self.n_actuators,), np.float32
        )
        self.observation_space = gym.spaces.Box(
            -OBS_BOUND, OBS_BOUND, (self.tracker.obs_dim,), np.float32
        )
        self.render_mode = render_mode
        self.camera = Camera()
        self._coms = self.tracker.coms()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Back to the initial state (the tasks are deterministic: ``seed`` only seeds
        ``self.np_random``)."""
        super().reset(seed=seed)
        self.sim.reset()
        obs, self._coms, _ = self.tracker.observe_com()
        return obs.astype(np.float32), self.tracker.info(False)

    def step(self, action: ArrayLike):
        """One env step: 30 substeps of 1e-4 s with the given target length fractions."""
        a = check_action(action, self.n_actuators)
        if self.action_shift:
            a = a + 1.0
        before = self._coms
        unstable = bool(self.sim.step(a[None])[0])
        obs, after, _ = self.tracker.observe_com()
        self._coms = after
        reward, terminated = self.tracker.outcome(before, after, unstable)
        info = self.tracker.info(unstable)
        return obs.astype(np.float32), float(reward), terminated, False, info

    def render(self) -> np.ndarray | None:
        """An RGB frame ``(H, W, 3)`` uint8 following the robot, when ``render_mode`` is set."""
        if self.render_mode != "rgb_array":
            return None
        return render_world(self.sim, 0, self.camera)


_COMMON = """
    ## Action Space
    ``Box(0.6, 1.6, (n_actuators,), float32)``: one entry per actuator voxel (materials 3 and 4)
    in row-major order, top row first. Each is the target length of the actuator's two driven
    springs as a fraction of their rest length (3: width, 4: height); values are clipped to
    [0.6, 1.6]. Float64 actions reach the engine unrounded. With ``action_shift=True`` the
    space is ``Box(-0.4, 0.6)`` and 1 is added before clipping (the v1 EvoGym convention used
    by the original PPO experiments, where policy output 0 means rest length).

    ## Arguments
    ``gymnasium.make(ID, body=grid, connections=None, render_mode=None, action_shift=False)``:
    ``body`` is a 2-D int grid of materials 0 empty, 1 rigid, 2 soft, 3 horizontal and
    4 vertical actuator (row 0 on top), connected and with at least one actuator;
    ``connections`` an optional ``(m, 2)`` list of glued cell index pairs (default: full
    connectivity); ``render_mode="rgb_array"`` draws frames without a display.

    ## Version History
    - v0: EvoGym 2.0.0's task, re-implemented on voxelsim (returns match EvoGym's).
"""


class WalkerEnv(VoxelEnv):
    __doc__ = (
        """Walker-v0: walk as far right as possible on flat ground (EvoGym ``WalkingFlat``).

    ## Description
    The robot starts at grid position (1, 1) on 100 fixed ground cells (x in [0, 10]).

    ## Observation Space
    ``Box(-100, 100, (2 + 2n,), float32)``, n = number of robot points:

    | index | observation | unit |
    | --- | --- | --- |
    | 0-1 | robot centre-of-mass velocity (x, y) | sim units/s |
    | 2 .. 2+n-1 | x of each robot point minus the robot COM x | sim units |
    | 2+n .. 2+2n-1 | y of each robot point minus the robot COM y | sim units |

    ## Rewards
    The change of the robot COM x during the step; -3 if the step was unstable; +1 when the
    robot COM x passes 9.9.

    ## Starting State
    Deterministic: the body at rest on the ground.

    ## Episode End
    Terminated when the robot COM x > 9.9 or the simulation becomes unstable; truncated after
    500 steps.
"""
        + _COMMON
    )
    task_name = "Walker-v0"


_BOX_OBS = """
    ## Observation Space
    ``Box(-100, 100, (6 + 2n,), float32)``, n = number of robot points:

    | index | observation | unit |
    | --- | --- | --- |
    | 0-1 | robot COM velocity (x, y) | sim units/s |
    | 2-3 | package COM minus robot COM (x, y) | sim units |
    | 4-5 | package COM velocity (x, y) | sim units/s |
    | 6 .. 6+n-1 | x of each robot point minus the robot COM x | sim units |
    | 6+n .. 6+2n-1 | y of each robot point minus the robot COM y | sim units |
"""


class CarrierEnv(VoxelEnv):
    __doc__ = (
        """Carrier-v0: carry a soft box to the right (EvoGym ``CarrySmallRect``).

    ## Description
    Flat ground as in Walker; a 3 x 2 soft box at grid (3, 6) rests on a 5-tall robot at
    (1, 1) (it falls onto whatever is below otherwise).
"""
        + _BOX_OBS
        + """
    ## Rewards
    0.5 x change of the box COM x + 0.5 x change of the robot COM x; when the box COM y ends
    the step below 0.3, also 10 x its change in y (a penalty for dropping it); -3 if unstable;
    +1 when the robot COM x passes 9.9.

    ## Starting State
    Deterministic.

    ## Episode End
    Terminated when the robot COM x > 9.9 or unstable; truncated after 500 steps.
"""
        + _COMMON
    )
    task_name = "Carrier-v0"


class PusherEnv(VoxelEnv):
    __doc__ = (
        """Pusher-v0: push a soft box to the right (EvoGym ``PushSmallRect``).

    ## Description
    Flat ground as in Walker; a 3 x 2 soft box at grid (8, 1) in front of the robot at (1, 1).
"""
        + _BOX_OBS
        + """
    ## Rewards
    0.75 x change of the box COM x + 0.5 x change of the robot COM x + the decrease of the
    robot-box distance in x; when the box falls off the terrain (COM y < 0), 10 x its change
    in y; -3 if unstable; +1 when the robot COM x passes 9.9.

    ## Starting State
    Deterministic.

    ## Episode End
    Terminated when the robot COM x > 9.9 or unstable; truncated after 500 steps.
"""
        + _COMMON
    )
    task_name = "Pusher-v0"


class BridgeWalkerEnv(VoxelEnv):
    __doc__ = (
        """BridgeWalker-v0: cross a soft rope bridge (EvoGym ``SoftBridge``).

    ## Description
    Fixed pillars hold 2-cell-thick soft deck spans that sag under load; the robot starts at
    grid (2, 5) on the first span.

    ## Observation Space
    ``Box(-100, 100, (3 + 2n,), float32)``: robot COM velocity (2), robot orientation since
    the start (1, radians in [0, 2 pi], counter-clockwise; EvoGym reports a small positive
    number at reset), then the robot points' x and y relative to the COM (2n).

    ## Rewards
    The change of the robot COM x; -3 if unstable; +1 when the robot COM x passes 6.0.

    ## Starting State
    Deterministic.

    ## Episode End
    Terminated when the robot COM x > 6.0 or unstable; truncated after 500 steps.
"""
        + _COMMON
    )
    task_name = "BridgeWalker-v0"
