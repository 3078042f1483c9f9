"""EvoGym's ``evogym.envs.flip``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("flip")
Flipping = _CLASSES["Flipping"]

__all__ = ["Flipping"]
