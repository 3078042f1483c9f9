"""EvoGym's ``evogym.envs.climb``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("climb")
Climb0 = _CLASSES["Climb0"]
Climb1 = _CLASSES["Climb1"]
Climb2 = _CLASSES["Climb2"]

__all__ = ["Climb0", "Climb1", "Climb2"]
