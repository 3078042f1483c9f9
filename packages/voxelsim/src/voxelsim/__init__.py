"""voxelsim: a numba voxel soft-body engine re-implementing Evolution Gym's physics.

Build a world from :class:`WorldObject` grids (read from an EvoGym world file with
:mod:`voxelsim.worldfile`, or take a task world from :mod:`voxelsim.worlds`), then step many
worlds at once with :class:`Simulator`.
"""

from voxelsim import worldfile, worlds
from voxelsim._build import (
    WorldModel,
    WorldObject,
    build_world,
    full_connectivity,
    has_actuator,
    is_connected,
)
from voxelsim._orientation import orientation
from voxelsim._sim import Simulator

__version__ = "0.1.0"

__all__ = [
    "Simulator",
    "WorldModel",
    "WorldObject",
    "__version__",
    "build_world",
    "full_connectivity",
    "has_actuator",
    "is_connected",
    "orientation",
    "worldfile",
    "worlds",
]
