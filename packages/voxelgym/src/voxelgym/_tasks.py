"""The four EvoGym tasks: observations and rewards from simulator snapshots (physics §7).

Everything here works on one world of a :class:`voxelsim.Simulator` at a time, reading the
snapshot views, so that the single env and the vector env compute the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import voxelsim as vs
from voxelgym import _observe

UNSTABLE_PENALTY = 3.0
OBS_BOUND = 100.0
GOAL_BONUS = 1.0


@dataclass(frozen=True)
class Task:
    """What distinguishes one EvoGym task from another."""

    name: str
    world: Callable[..., list[vs.WorldObject]]
    goal_x: float  # robot COM x beyond which the episode ends with +1
    package: bool  # the world has a box named "package"
    orientation: bool  # the observation carries the robot orientation (BridgeWalker)

    def head_dim(self) -> int:
        """Observation entries before the 2n relative positions."""
        return 6 if self.package else (3 if self.orientation else 2)


TASKS = {
    "Walker-v0": Task("Walker-v0", vs.worlds.walker, 9.9, False, False),
    "Carrier-v0": Task("Carrier-v0", vs.worlds.carrier, 9.9, True, False),
    "Pusher-v0": Task("Pusher-v0", vs.worlds.pusher, 9.9, True, False),
    "BridgeWalker-v0": Task("BridgeWalker-v0", vs.worlds.bridge_walker, 6.0, False, True),
}


def task(name: str) -> Task:
    """The :class:`Task` called ``name`` (bare EvoGym id, e.g. ``"Carrier-v0"``)."""
    try:
        return TASKS[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known: {sorted(TASKS)}") from None


class Tracker:
    """Observation and reward of one world of a simulator (physics §6 and 7)."""

    def __init__(self, sim: vs.Simulator, world: int, spec: Task) -> None:
        self.sim, self.world, self.task = sim, world, spec
        self.robot = sim.object_slice(world, "robot")
        self.box = sim.object_slice(world, "package") if spec.package else None
        self.n_points = self.robot.stop - self.robot.start
        self.obs_dim = spec.head_dim() + 2 * self.n_points
        self.kind = (
            _observe.BOX
            if spec.package
            else (_observe.BRIDGE if spec.orientation else _observe.WALKER)
        )
        box = (self.box.start, self.box.stop) if self.box is not None else (-1, -1)
        self.ranges = np.array([[self.robot.start, self.robot.stop]]), np.array([box])
        self._obs = np.zeros((1, self.obs_dim))
        self._com = np.zeros((1, 4))
        self._kind, self._one = np.array([self.kind]), np.zeros(1, dtype=np.int64)

    def observe_com(self) -> tuple[np.ndarray, tuple[float, float, float], np.ndarray]:
        """Observation (float64, clipped to the observation bounds), the COMs used by the
        rewards and the robot COM (x, y), at the current snapshot."""
        robot, box = self.ranges
        _observe.observe_worlds(
            self.sim, robot, box, self._kind, self._one, self._obs, self._com, OBS_BOUND
        )
        c = self._com[0]
        return self._obs[0].copy(), (c[0], c[2], c[3]), c[:2].copy()

    def coms(self) -> tuple[float, float, float]:
        """Robot COM x, package COM x and y (NaN without a package) at the current snapshot."""
        return self.observe_com()[1]

    def reward(
        self, before: tuple[float, float, float], after: tuple[float, float, float]
    ) -> float:
        """Per-step reward from the COMs before and after the step (physics §7.1-7.4)."""
        rx0, bx0, by0 = before
        rx1, bx1, by1 = after
        name = self.task.name
        if name == "Carrier-v0":
            r = 0.5 * (bx1 - bx0) + 0.5 * (rx1 - rx0)
            if by1 < 0.3:
                r += 10.0 * (by1 - by0)
            return r
        if name == "Pusher-v0":
            r = 0.75 * (bx1 - bx0) + 0.5 * (rx1 - rx0) + (abs(rx0 - bx0) - abs(rx1 - bx1))
            if by1 < 0.0:
                r += 10.0 * (by1 - by0)
            return r
        return rx1 - rx0

    def outcome(
        self,
        before: tuple[float, float, float],
        after: tuple[float, float, float],
        unstable: bool,
    ) -> tuple[float, bool]:
        """The step's reward and whether the episode ends (physics §7): the task reward, minus
        ``UNSTABLE_PENALTY`` and the end if the simulator found the step unstable, plus
        ``GOAL_BONUS`` and the end once the robot's COM passes the task's goal x."""
        r = self.reward(before, after)
        terminated = bool(unstable)
        if unstable:
            r -= UNSTABLE_PENALTY
        if after[0] > self.task.goal_x:
            r += GOAL_BONUS
            terminated = True
        return r, terminated

    def info(self, unstable: bool) -> dict:
        """Extras for ``info``: robot COM, package COM (if any), whether it was unstable."""
        c = self._com[0]
        out = {"robot_com": c[:2].copy(), "unstable": bool(unstable)}
        if self.box is not None:
            out["package_com"] = c[2:].copy()
        return out
