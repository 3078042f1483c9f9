"""EvoGym 2.0.0's ``evogym.envs.base``: ``EvoGymBase`` and ``BenchmarkBase`` for tasks written
the EvoGym way; their helpers compute what EvoGym's compute, in EvoGym's units.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from voxelgym._tasks import WORLDS
from voxelgym.evogym.sim import EvoSim
from voxelgym.evogym.viewer import EvoViewer
from voxelgym.evogym.world import EvoWorld
from voxelsim.constants import ACTION_MAX, ACTION_MIN, CELL


class EvoGymReaders:
    """EvoGymBase's readers and observation helpers, on ``self.sim`` (an :class:`EvoSim`):
    shared by envs written the EvoGym way and voxelgym's task envs under EvoGym's ids."""

    sim: EvoSim

    def get_actuator_indices(self, robot_name: str) -> np.ndarray:
        return self.sim.get_actuator_indices(robot_name)

    def get_dim_action_space(self, robot_name: str) -> int:
        return self.sim.get_dim_action_space(robot_name)

    def get_time(self) -> int:
        return self.sim.get_time()

    def pos_at_time(self, time: int) -> np.ndarray:
        return self.sim.pos_at_time(time)

    def vel_at_time(self, time: int) -> np.ndarray:
        return self.sim.vel_at_time(time)

    def object_pos_at_time(self, time: int, object_name: str) -> np.ndarray:
        return self.sim.object_pos_at_time(time, object_name)

    def object_vel_at_time(self, time: int, object_name: str) -> np.ndarray:
        return self.sim.object_vel_at_time(time, object_name)

    def object_orientation_at_time(self, time: int, object_name: str) -> float:
        return self.sim.object_orientation_at_time(time, object_name)

    # -- observation helpers (EvoGym's, same arithmetic)
    def get_pos_com_obs(self, object_name: str) -> np.ndarray:
        """The object's centre of mass ``(2,)`` (read from the simulation in voxels, as EvoGym
        does: BenchmarkBase scales the result once, not the positions first)."""
        com = np.mean(self.sim.object_pos_at_time(self.get_time(), object_name), axis=1)
        return np.array([com[0], com[1]])

    def get_vel_com_obs(self, object_name: str) -> np.ndarray:
        """The object's centre-of-mass velocity ``(2,)``."""
        vel = np.mean(self.sim.object_vel_at_time(self.get_time(), object_name), axis=1)
        return np.array([vel[0], vel[1]])

    def get_relative_pos_obs(self, object_name: str) -> np.ndarray:
        """The object's points minus their COM, all x then all y, ``(2n,)``."""
        pos = self.sim.object_pos_at_time(self.get_time(), object_name)
        com = np.mean(pos, axis=1)
        return (pos - np.array([com]).T).flatten()

    def get_ort_obs(self, object_name: str) -> np.ndarray:
        return np.array([self.object_orientation_at_time(self.get_time(), object_name)])

    def _sight(self, object_name, terrain_list, sight_dist, sight_range, below):
        pos = self.sim.object_pos_at_time(self.sim.get_time(), object_name)
        com = np.mean(pos, axis=1)
        if len(terrain_list) == 0:
            return None
        terrain = np.concatenate(
            [self.sim.object_pos_at_time(self.sim.get_time(), t) for t in terrain_list], axis=1
        )
        terrain = terrain[:, terrain[0, :] > com[0] - (sight_dist + 0.5)]
        terrain = terrain[:, terrain[0, :] < com[0] + (sight_dist + 0.5)]
        terrain = (
            terrain[:, terrain[1, :] < com[1]] if below else terrain[:, terrain[1, :] > com[1]]
        )
        sign = -1 if below else 1
        levels = np.zeros(sight_dist * 2 + 1) + sign * sight_range + com[1]
        for i in range(-sight_dist, sight_dist + 1):
            column = (terrain[0, :] > com[0] + (i - 0.5)) & (terrain[0, :] < com[0] + (i + 0.5))
            if column.any():
                ys = terrain[1, column]
                levels[i + sight_dist] = np.max(ys) if below else np.min(ys)
        levels = com[1] - levels if below else levels - com[1]
        return np.clip(levels, 0, sight_range)

    def get_floor_obs(self, object_name, terrain_list, sight_dist, sight_range=5):
        """Distance down to the terrain per voxel column around the object, ``(2k + 1,)``."""
        return self._sight(object_name, terrain_list, sight_dist, sight_range, True)

    def get_ceil_obs(self, object_name, terrain_list, sight_dist, sight_range=5):
        """Distance up to the terrain per voxel column around the object, ``(2k + 1,)``."""
        return self._sight(object_name, terrain_list, sight_dist, sight_range, False)


class EvoGymBase(EvoGymReaders, gym.Env):
    """Base class of an env on one :class:`EvoWorld` (EvoGym's ``EvoGymBase``).

    Args:
        world: The world's layout.
        render_mode: ``"img"`` / ``"rgb_array"`` for ``render()`` to return an RGB array;
            ``"screen"`` / ``"human"`` to show a window each step (needs a display).
        render_options: ``verbose``, ``hide_background``, ``hide_grid``, ``hide_edges``,
            ``hide_voxels``.
    """

    metadata = {"render_modes": ["screen", "human", "img", "rgb_array"], "render_fps": 50}  # noqa: RUF012

    def __init__(
        self,
        world: EvoWorld,
        render_mode: str | None = None,
        render_options: dict[str, Any] | None = None,
    ) -> None:
        self._sim = EvoSim(world)
        self._default_viewer = EvoViewer(self._sim)
        self._render_mode = render_mode
        self._render_options = render_options
        self.render_mode = render_mode

    def step(self, action: dict[str, np.ndarray]) -> bool:
        """Set each robot's action (clipped to [0.6, 1.6]) and step; True when unstable."""
        for robot_name, a in action.items():
            a = np.clip(np.asarray(a, dtype=np.float64), ACTION_MIN, ACTION_MAX)
            a[abs(a) < 1e-8] = 0
            self._sim.set_action(robot_name, a)
        done = self._sim.step()
        if self._render_mode in ("human", "screen"):
            self.render()
        return done

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        super().reset(seed=seed)
        self._sim.reset()

    @property
    def sim(self) -> EvoSim:
        return self._sim

    @property
    def default_viewer(self) -> EvoViewer:
        return self._default_viewer

    def render(self) -> np.ndarray | None:
        mode, opts = self._render_mode, self._render_options or {}
        if mode is None:
            return None
        return self.default_viewer.render(
            mode, opts.get("verbose", False), opts.get("hide_background", False),
            opts.get("hide_grid", False), opts.get("hide_edges", False),
            opts.get("hide_voxels", False),
        )  # fmt: skip

    def close(self) -> None:
        self.default_viewer.close()


class BenchmarkUnits:
    """BenchmarkBase's env units on top of :class:`EvoGymReaders`: a voxel is 0.1, so
    positions, velocities and sight distances are scaled once; ``DATA_PATH`` is the folder of
    EvoGym's world files (shipped with voxelgym)."""

    DATA_PATH = str(WORLDS)
    VOXEL_SIZE = CELL

    def pos_at_time(self, time):
        return super().pos_at_time(time) * self.VOXEL_SIZE

    def vel_at_time(self, time):
        return super().vel_at_time(time) * self.VOXEL_SIZE

    def object_pos_at_time(self, time, object_name):
        return super().object_pos_at_time(time, object_name) * self.VOXEL_SIZE

    def object_vel_at_time(self, time, object_name):
        return super().object_vel_at_time(time, object_name) * self.VOXEL_SIZE

    def get_pos_com_obs(self, object_name):
        return super().get_pos_com_obs(object_name) * self.VOXEL_SIZE

    def get_vel_com_obs(self, object_name):
        return super().get_vel_com_obs(object_name) * self.VOXEL_SIZE

    def get_relative_pos_obs(self, object_name):
        return super().get_relative_pos_obs(object_name) * self.VOXEL_SIZE

    def get_floor_obs(self, object_name, terrain_list, sight_dist, sight_range=5):
        return super().get_floor_obs(object_name, terrain_list, sight_dist, sight_range) * (
            self.VOXEL_SIZE
        )

    def get_ceil_obs(self, object_name, terrain_list, sight_dist, sight_range=5):
        return super().get_ceil_obs(object_name, terrain_list, sight_dist, sight_range) * (
            self.VOXEL_SIZE
        )


class BenchmarkBase(BenchmarkUnits, EvoGymBase):
    """EvoGym's base of its benchmark tasks: env units (a voxel is 0.1), the viewer tracking
    the robot, ``DATA_PATH`` the folder of EvoGym's world files (shipped with voxelgym)."""

    def __init__(self, world, render_mode=None, render_options=None) -> None:
        EvoGymBase.__init__(self, world, render_mode, render_options)
        self.default_viewer.track_objects("robot")


__all__ = ["BenchmarkBase", "BenchmarkUnits", "EvoGymBase", "EvoGymReaders"]
