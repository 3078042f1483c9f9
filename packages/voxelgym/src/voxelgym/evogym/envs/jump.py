"""EvoGym's ``evogym.envs.jump``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("jump")
StationaryJump = _CLASSES["StationaryJump"]

__all__ = ["StationaryJump"]
