"""EvoGym's ``evogym.envs.balance``: voxelgym's envs under its class names."""

from voxelgym.evogym.envs._classes import family

_CLASSES = family("balance")
Balance = _CLASSES["Balance"]
BalanceJump = _CLASSES["BalanceJump"]

__all__ = ["Balance", "BalanceJump"]
