"""EvoGym's ``evogym.envs.walk``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("walk")
WalkingFlat = _CLASSES["WalkingFlat"]
SoftBridge = _CLASSES["SoftBridge"]
Duck = _CLASSES["Duck"]

__all__ = ["Duck", "SoftBridge", "WalkingFlat"]
