"""EvoGym's ``evogym.envs.change_shape``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("change_shape")
MaximizeShape = _CLASSES["MaximizeShape"]
MinimizeShape = _CLASSES["MinimizeShape"]
MaximizeXShape = _CLASSES["MaximizeXShape"]
MaximizeYShape = _CLASSES["MaximizeYShape"]

__all__ = ["MaximizeShape", "MaximizeXShape", "MaximizeYShape", "MinimizeShape"]
