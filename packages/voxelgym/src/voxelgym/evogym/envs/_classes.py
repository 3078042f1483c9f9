"""voxelgym's task envs under EvoGym's class names (``evogym.envs.walk.WalkingFlat``, ...),
with EvoGym's defaults (its 1200 x 600 frames, float64 spaces and observations) and
EvoGymBase's methods in BenchmarkBase's units: ``env.sim`` is an ``EvoSim`` of the env's own
simulation, ``env.get_relative_pos_obs("robot")``, ``env.object_pos_at_time(t, name)``, ..."""

from __future__ import annotations

import numpy as np

import voxelgym
from voxelgym import taskspec
from voxelgym.evogym.envs.base import BenchmarkUnits, EvoGymReaders
from voxelgym.evogym.sim import EvoSim
from voxelgym.evogym.viewer import EvoViewer

EVOGYM_RESOLUTION = (1200, 600)  # EvoGym's viewer: 1200 x 600 pixels over 40 x 20 voxels
_MADE: dict[str, type] = {}


def evogym_class(task_id: str) -> type:
    """The env class of ``task_id`` as EvoGym's class (its name; EvoGym's render size and
    dtype by default), made once per task."""
    if task_id not in _MADE:
        task = taskspec.task(task_id)
        base = voxelgym.ENV_CLASSES[task.id]
        module, _, name = task.evogym_class.partition(":")
        if not name.isidentifier():
            name = base.__name__

        def init(self, body, connections=None, render_mode=None, render_options=None,
                 **kwargs) -> None:  # fmt: skip
            kwargs.setdefault("resolution", EVOGYM_RESOLUTION)
            kwargs.setdefault("dtype", np.float64)
            base.__init__(self, body, connections, render_mode, render_options=render_options,
                          **kwargs)  # fmt: skip
            self._evosim = EvoSim.of(self.simulator)
            self._viewer = None

        def reset(self, *, seed=None, options=None):
            out = base.reset(self, seed=seed, options=options)
            self._evosim.follow()
            return out

        def step(self, action):
            out = base.step(self, action)
            self._evosim.follow()
            return out

        def sim(self) -> EvoSim:
            """The simulation as EvoGym's ``EvoSim`` (positions in voxels, every step kept)."""
            return self._evosim

        def default_viewer(self) -> EvoViewer:
            """EvoGym's viewer of the simulation, tracking the robot (made on first use)."""
            if self._viewer is None:
                self._viewer = EvoViewer(self._evosim)
                self._viewer.track_objects(*self.task.tracked)
            return self._viewer

        doc = f"EvoGym's ``{name}`` ({task.id}): {base.__doc__ or ''}"
        members = {"__init__": init, "__doc__": doc, "reset": reset, "step": step,
                   "sim": property(sim), "default_viewer": property(default_viewer)}  # fmt: skip
        made = type(name, (BenchmarkUnits, EvoGymReaders, base), members)
        made.__module__ = module.replace("evogym.envs", __package__, 1) if module else __name__
        _MADE[task_id] = made
    return _MADE[task_id]


def family(module: str) -> dict[str, type]:
    """EvoGym's classes of one ``evogym.envs`` module (``"walk"``): name -> class."""
    out = {}
    for task in taskspec.TASKS.values():
        where, _, name = task.evogym_class.partition(":")
        if where == f"evogym.envs.{module}":
            out[name] = evogym_class(task.id)
    if not out:
        raise ValueError(f"no task is of EvoGym's module evogym.envs.{module}")
    return out
