"""EvoGym 2.0.0's Python API on voxelsim: change ``evogym`` to ``voxelgym.evogym``.

``from voxelgym.evogym import EvoWorld, EvoSim, EvoViewer, sample_robot`` and
``import voxelgym.evogym.envs`` (which registers ``Walker-v0`` ... with gymnasium) work as
EvoGym's do, on modern Python and numpy, headless. Submodules: ``utils``, ``world``, ``sim``,
``viewer``, ``envs``. See the voxelgym README, "Coming from EvoGym", for what differs.
"""

from voxelgym.evogym.sim import EvoSim
from voxelgym.evogym.utils import (
    BASELINE_ENV_NAMES,
    VOXEL_TYPES,
    Timer,
    draw,
    get_full_connectivity,
    get_uniform,
    has_actuator,
    hashable,
    is_connected,
    sample_robot,
)
from voxelgym.evogym.viewer import EvoViewer
from voxelgym.evogym.world import EvoWorld, Pair, WorldObject

__all__ = [
    "BASELINE_ENV_NAMES",
    "VOXEL_TYPES",
    "EvoSim",
    "EvoViewer",
    "EvoWorld",
    "Pair",
    "Timer",
    "WorldObject",
    "draw",
    "get_full_connectivity",
    "get_uniform",
    "has_actuator",
    "hashable",
    "is_connected",
    "sample_robot",
]
