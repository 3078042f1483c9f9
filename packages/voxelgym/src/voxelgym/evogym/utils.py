"""EvoGym 2.0.0's ``evogym.utils`` on this toolkit: constants, robot sampling and checks.

Same names, signatures, return types and random streams as EvoGym's (``sample_robot`` and
``draw`` draw from Python's global ``random``, so ``random.seed(s)`` gives EvoGym's body for
the same ``s``); connections are ``(2, k)`` arrays of cell indices into ``structure.ravel()``.
"""

from __future__ import annotations

import random
import time

import numpy as np

import voxelsim as vs
from voxelsim import constants as K

VOXEL_TYPES = {"EMPTY": K.EMPTY, "RIGID": K.RIGID, "SOFT": K.SOFT, "H_ACT": K.H_ACT,
               "V_ACT": K.V_ACT, "FIXED": K.FIXED}  # fmt: skip

BASELINE_ENV_NAMES = [
    "Walker-v0", "BridgeWalker-v0", "BidirectionalWalker-v0", "Carrier-v0", "Carrier-v1",
    "Pusher-v0", "Pusher-v1", "Thrower-v0", "Catcher-v0", "BeamToppler-v0", "BeamSlider-v0",
    "Lifter-v0", "Climber-v0", "Climber-v1", "Climber-v2", "UpStepper-v0", "DownStepper-v0",
    "ObstacleTraverser-v0", "ObstacleTraverser-v1", "Hurdler-v0", "PlatformJumper-v0",
    "GapJumper-v0", "Traverser-v0", "CaveCrawler-v0", "AreaMaximizer-v0", "AreaMinimizer-v0",
    "WingspanMazimizer-v0", "HeightMaximizer-v0", "Flipper-v0", "Jumper-v0", "Balancer-v0",
    "Balancer-v1",
]  # fmt: skip


def get_uniform(x: int) -> np.ndarray:
    """The uniform distribution over ``x`` outcomes, ``(x,)``."""
    if not x > 0:
        raise ValueError(f"Invalid size {x} for uniform distribution. Must be positive.")
    return np.ones(x) / x


def draw(pd: np.ndarray) -> int:
    """An index drawn with relative probabilities ``pd`` (from Python's global ``random``)."""
    p = np.array(pd, dtype=float)
    if p.size == 0 or not np.all(p >= 0) or not np.sum(p) > 0:
        raise ValueError(
            f"Invalid probability distribution {pd}: needs at least one entry, all >= 0, a "
            "positive sum"
        )
    p = p / p.sum()
    u = random.uniform(0, 1)
    total = 0
    for i in range(p.size):
        total += p[i]
        if u <= total:
            return i
    return p.size - 1  # only reached when rounding leaves the cumulative sum below u


def sample_robot(
    robot_shape: tuple[int, int], pd: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """A random connected body with an actuator, ``(structure, connections)`` (EvoGym's
    sampler: each cell from ``pd``, default empty 0.6 and 0.2 for each material, redrawn
    whole until valid)."""
    h_act, v_act, empty = VOXEL_TYPES["H_ACT"], VOXEL_TYPES["V_ACT"], VOXEL_TYPES["EMPTY"]
    shape = tuple(robot_shape) if isinstance(robot_shape, tuple | list) else ()
    if len(shape) != 2 or not all(isinstance(n, int | np.integer) and n >= 1 for n in shape):
        # EvoGym loops forever on (0, 0) and fails deep inside on (5,): one clear error here
        raise ValueError(f"robot_shape must be two positive integers (rows, columns), got "
                         f"{robot_shape!r}")  # fmt: skip
    if pd is not None:
        pd = np.asarray(pd, dtype=float)
        if pd.shape != (5,):
            raise ValueError(f"Invalid probability distribution {pd}. Must have shape (5,).")
        if not np.isfinite(pd).all() or (pd < 0).any():
            raise ValueError(f"Invalid probability distribution {pd}. Must be finite and "
                             "non-negative.")  # fmt: skip
        if pd[h_act] + pd[v_act] == 0:
            raise ValueError(f"Invalid probability distribution {pd}. Must have a non-zero "
                             "probability of sampling an actuator.")  # fmt: skip
        if sum(pd) - pd[empty] == 0:
            raise ValueError(f"Invalid probability distribution {pd}. Must have a non-zero "
                             "probability of sampling a non-empty voxel.")  # fmt: skip
    while True:
        if pd is None:
            pd = get_uniform(5)
            pd[0] = 0.6
        robot = np.zeros(robot_shape)
        for i in range(robot.shape[0]):
            for j in range(robot.shape[1]):
                robot[i][j] = draw(pd)
        if is_connected(robot) and has_actuator(robot):
            return robot, get_full_connectivity(robot)


def is_connected(robot: np.ndarray) -> bool:
    """Whether the non-empty cells form one 4-connected piece (False for an empty grid)."""
    return vs.is_connected(np.asarray(robot))


def has_actuator(robot: np.ndarray) -> bool:
    """Whether any cell is an actuator (3 or 4)."""
    return vs.has_actuator(robot)


def get_full_connectivity(robot: np.ndarray) -> np.ndarray:
    """Every pair of 4-adjacent non-empty cells, ``(2, k)``, in EvoGym's order (row-major,
    the right neighbour before the one below: voxelsim's order)."""
    pairs = vs.full_connectivity(np.asarray(robot))
    return pairs.T if len(pairs) else np.empty((0, 2)).T


def hashable(robot: np.ndarray) -> str:
    """The cells' materials as one string, row by row (a dictionary key for a body)."""
    return "".join(str(int(v)) for v in np.asarray(robot).ravel())


class Timer:
    """A step-rate limiter (EvoGym's, used by its viewer's ``target_rps``)."""

    def __init__(self, target_step_frequency: int | None = None) -> None:
        self._target_rps = (
            target_step_frequency if target_step_frequency is not None else float("inf")
        )
        self._total_steps = 0
        self.total_count = 0
        self._steps = 0
        self._old_time = self._current_time()

    def _current_time(self) -> int:
        return round(time.time() * 1000)

    def should_step(self) -> bool:
        """Whether stepping now keeps the target frequency."""
        return (
            not self._steps
            >= (self._target_rps - 1) * (self._current_time() - self._old_time) / 1000
        )

    def step(self, verbose: bool = False) -> None:
        self._steps += 1
        if self._current_time() - self._old_time > 1000:
            self._total_steps += self._steps
            self.total_count += 1
            self._old_time += 1000
            if verbose:
                avg = round(self._total_steps / self.total_count * 100.0) / 100.0
                print(f"rps: {self._steps} | avg rps: {avg}")
            self._steps = 0
