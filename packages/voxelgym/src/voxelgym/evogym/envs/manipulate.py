"""EvoGym's ``evogym.envs.manipulate``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("manipulate")
CarrySmallRect = _CLASSES["CarrySmallRect"]
CarrySmallRectToTable = _CLASSES["CarrySmallRectToTable"]
PushSmallRect = _CLASSES["PushSmallRect"]
PushSmallRectOnOppositeSide = _CLASSES["PushSmallRectOnOppositeSide"]
ThrowSmallRect = _CLASSES["ThrowSmallRect"]
LiftSmallRect = _CLASSES["LiftSmallRect"]
ToppleBeam = _CLASSES["ToppleBeam"]
SlideBeam = _CLASSES["SlideBeam"]
CatchSmallRect = _CLASSES["CatchSmallRect"]

__all__ = [
    "CarrySmallRect",
    "CarrySmallRectToTable",
    "CatchSmallRect",
    "LiftSmallRect",
    "PushSmallRect",
    "PushSmallRectOnOppositeSide",
    "SlideBeam",
    "ThrowSmallRect",
    "ToppleBeam",
]
