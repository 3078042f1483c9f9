"""voxelgym: Evolution Gym's tasks as gymnasium envs on the voxelsim engine.

Importing the package registers ``voxelgym/Walker-v0``, ``voxelgym/Carrier-v0``,
``voxelgym/Pusher-v0`` and ``voxelgym/BridgeWalker-v0`` (500-step limit).
"""

import gymnasium as gym

from voxelgym._tasks import TASKS, task
from voxelgym.envs import BridgeWalkerEnv, CarrierEnv, PusherEnv, VoxelEnv, WalkerEnv
from voxelgym.render import Camera, render_world, save_animation
from voxelgym.vector import VoxelVectorEnv

__version__ = "0.1.0"

NAMESPACE = "voxelgym"
MAX_EPISODE_STEPS = 500


def register_envs() -> None:
    """Register the four tasks under the ``voxelgym/`` namespace (idempotent)."""
    for name, cls in (
        ("Walker-v0", "WalkerEnv"),
        ("Carrier-v0", "CarrierEnv"),
        ("Pusher-v0", "PusherEnv"),
        ("BridgeWalker-v0", "BridgeWalkerEnv"),
    ):
        env_id = f"{NAMESPACE}/{name}"
        if env_id not in gym.registry:
            gym.register(
                id=env_id, entry_point=f"voxelgym.envs:{cls}", max_episode_steps=MAX_EPISODE_STEPS
            )


def env_id(task_name: str) -> str:
    """Registered id of a bare EvoGym task name: ``"Carrier-v0"`` -> ``"voxelgym/Carrier-v0"``."""
    task(task_name)  # raises for unknown names
    return f"{NAMESPACE}/{task_name}"


def max_dims(task_name: str, shape: tuple[int, int] = (5, 5)) -> tuple[int, int]:
    """Upper bounds of ``(observation size, action size)`` over all bodies of ``shape`` with
    full connectivity on a task.

    Observations grow by 2 per point. Cells share a corner point only through a common side,
    so a lattice corner becomes two points where exactly two diagonal cells meet: at most
    ``(h + 1)(w + 1)`` corners plus one extra point per interior corner, ``(h - 1)(w - 1)``
    (52 for 5x5, where the full grid has 36). Actions are at most one per cell.
    """
    import numpy as np

    h, w = shape
    env = VoxelVectorEnv([np.full(shape, 4)], task_name)  # every corner shared once
    full_points = (h + 1) * (w + 1)
    max_points = full_points + (h - 1) * (w - 1)
    return int(env.obs_dims[0]) + 2 * (max_points - full_points), h * w


register_envs()

__all__ = [
    "TASKS",
    "BridgeWalkerEnv",
    "Camera",
    "CarrierEnv",
    "PusherEnv",
    "VoxelEnv",
    "VoxelVectorEnv",
    "WalkerEnv",
    "__version__",
    "env_id",
    "max_dims",
    "register_envs",
    "render_world",
    "save_animation",
]
