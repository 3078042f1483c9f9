"""EvoGym's ``evogym.envs.traverse``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("traverse")
StepsUp = _CLASSES["StepsUp"]
StepsDown = _CLASSES["StepsDown"]
WalkingBumpy = _CLASSES["WalkingBumpy"]
WalkingBumpy2 = _CLASSES["WalkingBumpy2"]
VerticalBarrier = _CLASSES["VerticalBarrier"]
FloatingPlatform = _CLASSES["FloatingPlatform"]
Gaps = _CLASSES["Gaps"]
BlockSoup = _CLASSES["BlockSoup"]

__all__ = [
    "BlockSoup",
    "FloatingPlatform",
    "Gaps",
    "StepsDown",
    "StepsUp",
    "VerticalBarrier",
    "WalkingBumpy",
    "WalkingBumpy2",
]
