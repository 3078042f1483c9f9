"""EvoGym's ``evogym.envs.multi_goal``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("multi_goal")
BiWalk = _CLASSES["BiWalk"]

__all__ = ["BiWalk"]
