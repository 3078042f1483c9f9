"""``evogym`` as an alias of :mod:`voxelgym.evogym`: EvoGym 2.0.0's scripts run unchanged.

``import evogym`` gives voxelgym.evogym's names, and every submodule ``evogym.X`` (``envs``,
``envs.walk``, ``utils``, ``world``, ...) is the module ``voxelgym.evogym.X`` itself, imported
when first asked for: ``import evogym.envs`` registers EvoGym's ids as EvoGym's does, and
``from evogym.envs import WalkingFlat`` is voxelgym's class. Installing this package beside
the real ``evogym`` makes one shadow the other: the install is for machines without EvoGym.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

from voxelgym.evogym import *  # noqa: F403
from voxelgym.evogym import __all__

__version__ = "0.1.0"  # this alias package's, not EvoGym's
TARGET = "voxelgym.evogym"


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``evogym.X`` as the module ``voxelgym.evogym.X`` (the same object)."""

    def __init__(self) -> None:
        self._specs: dict[str, object] = {}

    def find_spec(self, fullname, path, target=None):
        if not fullname.startswith(__name__ + "."):
            return None
        real = TARGET + fullname[len(__name__) :]
        if importlib.util.find_spec(real) is None:
            return None  # the usual ModuleNotFoundError for evogym.X
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        module = importlib.import_module(TARGET + spec.name[len(__name__) :])
        self._specs[spec.name] = module.__spec__
        return module

    def exec_module(self, module) -> None:
        """Nothing to run (voxelgym's import ran the module); the import system set the
        alias's spec on it, and the module keeps its own."""
        for name in list(self._specs):
            if sys.modules.get(name) is module:
                module.__spec__ = self._specs.pop(name)


if not any(isinstance(finder, _Alias) for finder in sys.meta_path):
    sys.meta_path.insert(0, _Alias())

__all__ = list(__all__)
