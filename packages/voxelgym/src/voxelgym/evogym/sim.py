"""EvoGym 2.0.0's ``evogym.sim.EvoSim`` on voxelsim: build, step, reset and read a world.

EvoGym's units: positions and velocities in voxels (``EvoSim`` divides the simulator's
lengths, a voxel being 0.1, by ``VOXEL_SIZE``), ``(2, n)`` arrays, times counted in steps
from 0. Every step's snapshot is kept, so ``pos_at_time(t)`` answers for any past ``t`` as
EvoGym's does. The numbers are voxelsim's, which reproduce EvoGym's physics
(docs/physics.md).
"""

from __future__ import annotations

import numpy as np

import voxelsim as vs
from voxelgym.evogym.world import EvoWorld


class EvoSim:
    """A simulation of one :class:`EvoWorld` (EvoGym's ``EvoSim``)."""

    VOXEL_SIZE = vs.constants.CELL

    def __init__(self, world: EvoWorld) -> None:
        if not isinstance(world, EvoWorld):
            raise TypeError(f"EvoSim needs an EvoWorld, got {type(world).__name__}")
        objects = world.to_voxelsim()
        if not objects:
            raise ValueError("the world has no objects to simulate")
        self._attach(vs.Simulator([objects]))

    @classmethod
    def of(cls, simulator: vs.Simulator) -> EvoSim:
        """The EvoSim of world 0 of an existing one-world ``simulator`` (a task env's, for
        ``env.sim``): it reads and steps that simulator, and keeps the history from now."""
        if simulator.n_worlds != 1:
            raise ValueError(f"EvoSim.of needs a one-world simulator, got {simulator.n_worlds}")
        sim = cls.__new__(cls)
        sim._attach(simulator)
        return sim

    def _attach(self, simulator: vs.Simulator) -> None:
        self._sim = simulator
        model = self._sim.models[0]
        self._object_names = set(model.names)
        self._actuators: dict[str, np.ndarray] = {}
        self._action_slices: dict[str, slice] = {}
        start = 0
        for info in model.objects:
            if info.is_robot:
                cells = info.structure.ravel()
                local = np.flatnonzero(np.isin(cells, (3, 4)))
                self._actuators[info.name] = local
                self._action_slices[info.name] = slice(start, start + local.size)
                start += local.size
        self._action = np.ones((1, self._sim.max_actuators))
        self._history: list[tuple[np.ndarray, np.ndarray]] = []
        self._sim.reset()
        self._record()

    # -- actions and stepping
    def get_actuator_indices(self, robot_name: str) -> np.ndarray:
        """The robot's actuator cells, as indices into its structure (row 0 on top)."""
        self._check_robot(robot_name)
        return self._actuators[robot_name].copy()

    def get_dim_action_space(self, robot_name: str) -> int:
        self._check_robot(robot_name)
        return int(self._actuators[robot_name].size)

    def set_action(self, robot_name: str, action: np.ndarray) -> None:
        """Target length fractions of the robot's actuators for the next steps."""
        self._check_robot(robot_name)
        flat = np.asarray(action, dtype=np.float64).ravel()
        n = self._actuators[robot_name].size
        if flat.shape != (n,):
            raise ValueError(f"expected action with {n} values but got action with "
                             f"{flat.size} values for {robot_name}")  # fmt: skip
        if not np.isfinite(flat).all():
            raise ValueError(f"action for {robot_name} must be finite, got {flat}")
        self._action[0, self._action_slices[robot_name]] = flat

    def step(self) -> bool:
        """One step (30 substeps of 1e-4 s); True when it was unstable (EvoGym's meaning:
        the simulation cannot go on and should be reset)."""
        unstable = bool(self._sim.step(self._action)[0])
        if not unstable:
            self._record()
        return unstable

    def reset(self) -> None:
        """Back to time 0."""
        self._sim.reset()
        self._history = []
        self._record()

    def revert(self, time: int) -> None:
        """Back to the stored step ``time`` (0 .. ``get_time()``), forgetting the later ones:
        stepping on gives the numbers the simulation gave the first time."""
        pos, vel = self._at(time)
        self._sim.restore(0, pos, vel, int(time))
        del self._history[int(time) + 1 :]

    def get_time(self) -> int:
        """Steps since the last reset."""
        return len(self._history) - 1

    def follow(self) -> None:
        """Catch up with steps and resets made on the simulator by its owner (a task env):
        a step that advanced its counter is recorded, a reset restarts the history."""
        steps = int(self._sim.steps[0])
        if steps == 0:
            self._history = []
            self._record()
        elif steps == self.get_time() + 1:
            self._record()

    def _record(self) -> None:
        pos, vel = self._sim.snapshot("current")
        self._history.append((pos.copy(), vel.copy()))  # the engine's lengths, (n, 2)

    # -- state
    def pos_at_time(self, time: int) -> np.ndarray:
        """All points' positions at ``time``, ``(2, n)``, in voxels."""
        return self._at(time)[0].T / self.VOXEL_SIZE

    def vel_at_time(self, time: int) -> np.ndarray:
        return self._at(time)[1].T / self.VOXEL_SIZE

    def object_pos_at_time(self, time: int, object_name: str) -> np.ndarray:
        """One object's point positions at ``time``, ``(2, n)``, in voxels."""
        return self._at(time)[0][self._points(object_name)].T / self.VOXEL_SIZE

    def object_vel_at_time(self, time: int, object_name: str) -> np.ndarray:
        return self._at(time)[1][self._points(object_name)].T / self.VOXEL_SIZE

    def object_orientation_at_time(self, time: int, object_name: str) -> float:
        """The object's rotation since time 0 in [0, 2 pi], counter-clockwise (radians),
        computed from the engine's lengths as EvoGym's C++ does (equal to its bits)."""
        rows = self._points(object_name)
        return vs.orientation(self._at(time)[0][rows], self._history[0][0][rows])

    # -- checks
    def _at(self, time: int) -> tuple[np.ndarray, np.ndarray]:
        if isinstance(time, bool) or not isinstance(time, int | np.integer):
            raise TypeError(f"time {time} is not of type int")
        if not 0 <= time <= self.get_time():
            raise ValueError(f"time {time} is outside valid range [0, {self.get_time()}]")
        return self._history[int(time)]

    def _points(self, object_name: str) -> slice:
        if object_name not in self._object_names:
            raise ValueError(f"{object_name} is not a valid object name; the world's objects:"
                             f" {', '.join(sorted(self._object_names))}")  # fmt: skip
        return self._sim.object_slice(0, object_name)

    def _check_robot(self, robot_name: str) -> None:
        if robot_name not in self._actuators:
            raise ValueError(f"{robot_name} is not a valid robot name; robots: "
                             f"{', '.join(self._actuators) or 'none'}")  # fmt: skip

    @property
    def simulator(self) -> vs.Simulator:
        """The voxelsim simulator underneath (the faster native API)."""
        return self._sim
