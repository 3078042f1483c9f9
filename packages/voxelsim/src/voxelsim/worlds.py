"""The four EvoGym task worlds (physics §7) as lists of :class:`WorldObject`.

Each function takes the robot body and returns the objects of the world with the robot placed
where the task places it. The layouts are written from docs/physics.md §7's description of EvoGym's
world files (``WalkingFlat``, ``CarrySmallRect``, ``PushSmallRect``, ``SoftBridge``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from voxelsim import constants as K
from voxelsim._build import WorldObject

BRIDGE_PILLARS = (0, 5, 10, 18, 29, 46, 58, 59)


def flat_ground(width: int = 100) -> WorldObject:
    """100 fixed cells at y = 0 (x in [0, 10], y in [0, 0.1])."""
    return WorldObject("ground", np.full((1, width), K.FIXED), 0, 0)


def package(x: int, y: int) -> WorldObject:
    """The 3 x 2 soft box of Carrier and Pusher with its bottom-left cell at (x, y)."""
    return WorldObject("package", np.full((2, 3), K.SOFT), x, y)


def bridge_terrain() -> WorldObject:
    """BridgeWalker's terrain: fixed floor and pillars, 2-cell-thick soft deck spans."""
    grid = np.zeros((5, 60), dtype=np.int64)  # row 0 is y = 4
    grid[4, :] = K.FIXED
    grid[0:2, :] = K.SOFT
    grid[:, list(BRIDGE_PILLARS)] = K.FIXED
    return WorldObject("new_object_2", grid, 0, 0)


def _robot(body: ArrayLike, x: int, y: int, connections: ArrayLike | None) -> WorldObject:
    robot = WorldObject("robot", body, x, y, connections)
    if not robot.is_robot:
        raise ValueError("the robot body has no actuator (material 3 or 4): it cannot move")
    return robot


def walker(body: ArrayLike, connections: ArrayLike | None = None) -> list[WorldObject]:
    """Walker-v0: flat ground, robot at (1, 1)."""
    return [_robot(body, 1, 1, connections), flat_ground()]


def carrier(body: ArrayLike, connections: ArrayLike | None = None) -> list[WorldObject]:
    """Carrier-v0: flat ground, package at (3, 6) on top of a 5-tall robot at (1, 1)."""
    return [_robot(body, 1, 1, connections), flat_ground(), package(3, 6)]


def pusher(body: ArrayLike, connections: ArrayLike | None = None) -> list[WorldObject]:
    """Pusher-v0: flat ground, package at (8, 1) in front of the robot at (1, 1)."""
    return [_robot(body, 1, 1, connections), flat_ground(), package(8, 1)]


def bridge_walker(body: ArrayLike, connections: ArrayLike | None = None) -> list[WorldObject]:
    """BridgeWalker-v0: the soft bridge terrain, robot at (2, 5) on the first span."""
    return [_robot(body, 2, 5, connections), bridge_terrain()]


TASK_WORLDS = {
    "Walker-v0": walker,
    "Carrier-v0": carrier,
    "Pusher-v0": pusher,
    "BridgeWalker-v0": bridge_walker,
}
