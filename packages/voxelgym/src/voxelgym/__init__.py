"""voxelgym: Evolution Gym's tasks as gymnasium envs on the voxelsim engine.

Every task is one entry of :data:`voxelgym.TASKS` (see :mod:`voxelgym.taskspec` and the
task modules of :mod:`voxelgym.suite`); importing the package registers each of them with
gymnasium as ``voxelgym/<EvoGym id>`` (``voxelgym/Walker-v0``, ...) with EvoGym's step limit.
"""

import gymnasium as gym

from voxelgym import taskspec
from voxelgym.envs import ENV_CLASSES, VoxelEnv
from voxelgym.render import Camera, render_world, save_animation
from voxelgym.taskspec import ALIASES, TASKS, Task, task
from voxelgym.vector import VoxelVectorEnv

__version__ = "0.1.0"

NAMESPACE = "voxelgym"


def _register(task_id: str, cls: type[VoxelEnv], steps: int) -> None:
    env_id = f"{NAMESPACE}/{task_id}"
    if env_id not in gym.registry:
        gym.register(id=env_id, entry_point=cls, max_episode_steps=steps)


def _register_task(spec: Task) -> None:
    _register(spec.id, ENV_CLASSES[spec.id], spec.max_episode_steps)


def register_envs() -> None:
    """Register every task (and alias) under the ``voxelgym/`` namespace (idempotent): each
    task as it is registered, the aliases now."""
    taskspec.on_register(_register_task)
    for alias, target in ALIASES.items():
        _register(alias, ENV_CLASSES[target], TASKS[target].max_episode_steps)


def add_task(spec: Task) -> type[VoxelEnv]:
    """Add a task of your own (:func:`voxelgym.taskspec.register_task`, the one way a task
    becomes known) and return its env class. Other processes know it once they import the
    module that adds it: codesign's ``--task-module``, or an entry point of the
    ``voxelgym.tasks`` group in an installed package. A world file that does not load, or
    a ``robot_at`` outside the world, is refused here, before registering."""
    from voxelgym._tasks import check_placement

    check_placement(spec)
    return ENV_CLASSES[taskspec.register_task(spec).id]


def task_world(task_name: str, body, connections=None, layout=None) -> list:
    """The ``voxelsim.WorldObject`` list of a task's world with ``body`` placed as the task
    places it (``layout`` moves named objects), e.g. for ``voxelsim.Simulator``."""
    from voxelgym._tasks import task_world as build

    return build(task(task_name), body, connections, layout)


def env_id(task_name: str) -> str:
    """Registered id of a task name: ``"Carrier-v0"`` -> ``"voxelgym/Carrier-v0"``."""
    return f"{NAMESPACE}/{task(task_name).id}"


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


def __getattr__(name: str):
    """The task env classes by name (``voxelgym.WalkerEnv``, ``voxelgym.BalancerV1Env``)."""
    for cls in ENV_CLASSES.values():
        if cls.__name__ == name:
            return cls
    raise AttributeError(f"module 'voxelgym' has no attribute {name!r}")


__all__ = [
    "ALIASES",
    "TASKS",
    "Camera",
    "Task",
    "VoxelEnv",
    "VoxelVectorEnv",
    "__version__",
    "add_task",
    "env_id",
    "max_dims",
    "register_envs",
    "render_world",
    "save_animation",
    "task",
    "task_world",
    "taskspec",
]
