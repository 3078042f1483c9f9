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
    """Largest ``(observation size, action size)`` of any body of ``shape`` on a task: those
    of the full grid of actuators (most points, most actuators)."""
    import numpy as np

    env = VoxelVectorEnv([np.full(shape, 4)], task_name)
    return int(env.obs_dims[0]), int(env.action_dims[0])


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
