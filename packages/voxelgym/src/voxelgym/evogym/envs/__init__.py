"""EvoGym 2.0.0's ``evogym.envs``: ``EvoGymBase`` and ``BenchmarkBase`` (``base``) for tasks
written the EvoGym way, EvoGym's task classes in its modules (``walk.WalkingFlat``,
``manipulate.CarrySmallRect``, ...), and every task registered under its plain id.

Importing this package registers ``Walker-v0`` ... (EvoGym's 32 ids) with gymnasium, as
``import evogym.envs`` does. The classes are voxelgym's own envs (one definition of each
task, :data:`voxelgym.TASKS`) under EvoGym's names and with EvoGym's defaults: 1200 x 600
frames, float64 spaces and observations. A task added later gets its plain id too.
"""

from __future__ import annotations

import gymnasium as gym

import voxelgym
from voxelgym.evogym.envs._classes import EVOGYM_RESOLUTION, evogym_class
from voxelgym.evogym.envs.balance import *  # noqa: F403
from voxelgym.evogym.envs.base import BenchmarkBase, EvoGymBase
from voxelgym.evogym.envs.change_shape import *  # noqa: F403
from voxelgym.evogym.envs.climb import *  # noqa: F403
from voxelgym.evogym.envs.flip import *  # noqa: F403
from voxelgym.evogym.envs.jump import *  # noqa: F403
from voxelgym.evogym.envs.manipulate import *  # noqa: F403
from voxelgym.evogym.envs.multi_goal import *  # noqa: F403
from voxelgym.evogym.envs.traverse import *  # noqa: F403
from voxelgym.evogym.envs.walk import *  # noqa: F403
from voxelgym.evogym.utils import BASELINE_ENV_NAMES


def _register_plain(task) -> None:
    if task.id not in gym.registry:
        gym.register(id=task.id, entry_point=evogym_class(task.id),
                     max_episode_steps=task.max_episode_steps)  # fmt: skip


def register_envs() -> None:
    """Register voxelgym's tasks under EvoGym's plain ids (those not registered yet), and
    every task registered later as it comes."""
    voxelgym.taskspec.on_register(_register_plain)


register_envs()

__all__ = ["BASELINE_ENV_NAMES", "EVOGYM_RESOLUTION", "BenchmarkBase", "EvoGymBase",
           "register_envs"]  # fmt: skip
