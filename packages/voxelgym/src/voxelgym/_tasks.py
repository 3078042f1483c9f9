"""Running a :class:`~voxelgym.taskspec.Task` on worlds of a simulator (physics §6, 7).

``task_world`` builds a task's world for a body; ``Programs`` compiles the observation and
measurements of many envs into the integer programs of :mod:`voxelgym._observe` and runs
them in one kernel call; ``EnvTask`` holds one env's episode state and turns measurements
into reward and termination. The single env and the vector env share all of it.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

import voxelsim as vs
from voxelgym import _observe
from voxelgym import taskspec as ts

OBS_BOUND = 100.0
WORLDS = Path(str(resources.files("voxelgym") / "worlds"))


@functools.cache
def world_file(name: str) -> tuple[vs.WorldObject, ...]:
    """The objects of a world file, read once per process: a bare file name is one shipped
    in ``voxelgym/worlds``, anything with a directory part a file of your own."""
    return tuple(vs.worldfile.read_world(_world_path(name)))


def _world_path(name: str) -> Path:
    path = Path(name)
    return path if path.parent != Path(".") else WORLDS / name


def task_world(
    spec: ts.Task,
    body: ArrayLike,
    connections: ArrayLike | None = None,
    layout: dict[str, tuple[int, int]] | None = None,
) -> list[vs.WorldObject]:
    """The objects of ``spec``'s world with ``body`` placed as EvoGym places it.

    ``layout`` moves named objects (a randomised reset). A body holding material 5 (fixed,
    terrain only), a ``robot_at`` outside the world, and a body whose array overlaps an
    occupied cell (EvoGym's rule: the whole array, empty cells included) are refused with
    one line naming the task and the cell."""
    if isinstance(body, str | bytes) or body is None:
        raise ValueError(f"body must be a 2-D grid of material codes 0..4, got {body!r}")
    objects = list(world_file(spec.world))
    for placed in spec.objects:
        (obj,) = world_file(placed.file)
        objects.append(vs.worldfile.place(obj, placed.name, placed.x, placed.y))
    if layout:
        objects = [
            vs.worldfile.place(o, o.name, *layout[o.name]) if o.name in layout else o
            for o in objects
        ]
    robot = vs.WorldObject("robot", body, *spec.robot_at, connections)
    fixed = np.argwhere(robot.structure == vs.constants.FIXED)
    if fixed.size:
        row, col = fixed[0]
        raise ValueError(
            f"{spec.id}: the robot body holds material 5 (fixed) at row {row}, column {col}; "
            "fixed voxels are terrain: a body is made of 0 (empty), 1 (rigid), 2 (soft), "
            "3 and 4 (actuators)"
        )
    check_placement(spec)
    if not robot.is_robot:
        raise ValueError("the robot body has no actuator (material 3 or 4): it cannot move")
    _check_free(spec, robot, objects)
    return [robot, *objects]


@functools.cache
def world_width(name: str) -> int:
    """A world file's declared grid width (the cells a robot may start in)."""
    return vs.worldfile.grid_size(_world_path(name))[0]


def check_placement(spec: ts.Task) -> None:
    """Refuse a task whose world file does not load, or whose ``robot_at`` (the body's
    bottom-left cell) lies outside the world's width or below its floor."""
    world_file(spec.world)
    width = world_width(spec.world)
    x, y = spec.robot_at
    if not (0 <= x < width and y >= 0):
        raise ValueError(
            f"{spec.id}: robot_at ({x}, {y}) is outside the world, whose cells are "
            f"x = 0..{width - 1}, y >= 0 ({spec.world})"
        )


def _check_free(spec: ts.Task, robot: vs.WorldObject, objects: Sequence[vs.WorldObject]):
    h, w = robot.structure.shape
    x0, y0 = robot.x, robot.y
    for obj in objects:
        oh, _ow = obj.structure.shape
        rows, cols = np.nonzero(obj.structure)
        xs, ys = obj.x + cols, obj.y + (oh - 1 - rows)
        inside = (xs >= x0) & (xs < x0 + w) & (ys >= y0) & (ys < y0 + h)
        if inside.any():
            k = int(np.flatnonzero(inside)[0])
            raise ValueError(
                f"{spec.id}: a {h}x{w} body at cell ({x0}, {y0}) overlaps {obj.name!r} at cell "
                f"({int(xs[k])}, {int(ys[k])}): the body does not fit there (EvoGym refuses it "
                "too); use a smaller body"
            )


# ---------------------------------------------------------------------------- programs
def _compile(spec: ts.Task, sim: vs.Simulator, world: int):
    """One env's program: object slots (point ranges), observation rows (each piece's own
    :class:`~voxelgym.taskspec.OpRow`), measurement rows ``(code, slot)``."""
    slots: list[str] = list(spec.named_objects())
    rows = []
    for piece in spec.observation:
        first = ts.UNUSED
        if piece.contiguous():
            first = len(slots)
            slots.extend(piece.contiguous())
        rows.append(piece.row(slots.index, first))
    mops = [(m.code, slots.index(m.name)) for m in spec.measures]
    ranges = []
    for name in slots:
        sl = sim.object_slice(world, name)
        ranges.append((sl.start, sl.stop))
    points = {n: hi - lo for n, (lo, hi) in zip(slots, ranges, strict=True)}
    ops = [tuple(getattr(r, f) for f in ts.OP_FIELDS) for r in rows]
    return ranges, ops, [r.real for r in rows], mops, spec.observation_size(points)


def _stack(rows: list[list[tuple]], width: int, fill=0, dtype=np.int64) -> np.ndarray:
    longest = max((len(r) for r in rows), default=0)
    out = np.full((len(rows), max(longest, 1), width), fill, dtype=dtype)
    for i, r in enumerate(rows):
        if r:
            out[i, : len(r)] = r
    return out


class Programs:
    """The compiled observation and measurements of every world of a simulator."""

    def __init__(self, sim: vs.Simulator, specs: Sequence[ts.Task]) -> None:
        self.sim = sim
        compiled = [_compile(s, sim, i) for i, s in enumerate(specs)]
        self.ranges = _stack([c[0] for c in compiled], 2)
        self.ops = _stack([c[1] for c in compiled], len(ts.OP_FIELDS), ts.UNUSED)
        self.op_count = np.array([len(c[1]) for c in compiled], dtype=np.int64)
        floats = [[(f,) for f in c[2]] for c in compiled]
        self.op_float = _stack(floats, 1, 0.0, np.float64)[:, :, 0]
        self.mops = _stack([c[3] for c in compiled], 2)
        self.mop_count = np.array([len(c[3]) for c in compiled], dtype=np.int64)
        self.obs_dims = np.array([c[4] for c in compiled], dtype=np.int64)
        self.meas_dims = np.array(
            [sum(ts.measure_size(m) for m in s.measures) for s in specs], dtype=np.int64
        )
        self.values = np.zeros((len(specs), max([s.n_values for s in specs] + [1])))
        self.meas = np.zeros((len(specs), max(int(self.meas_dims.max(initial=0)), 1)))

    def run(self, envs: ArrayLike, obs: np.ndarray) -> None:
        """Observations of ``envs`` into ``obs`` and their measurements into ``self.meas``,
        at the simulator's current snapshot."""
        pos, vel = self.sim.snapshot("current")
        init, _ = self.sim.snapshot("initial")
        _observe.observe(
            pos, vel, init, self.ranges, self.ops, self.op_count, self.op_float, self.mops,
            self.mop_count, self.values, np.asarray(envs, dtype=np.int64), obs, self.meas,
            OBS_BOUND,
        )  # fmt: skip


@functools.cache
def _takes_unstable(outcome) -> bool:
    """Whether ``outcome`` is of the older four-argument form (before, after, unstable,
    episode)."""
    try:
        params = inspect.signature(outcome).parameters.values()
    except (TypeError, ValueError):
        return False
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return len(positional) == 4


class EnvTask:
    """One env's task at run time: episode state, reward and termination."""

    def __init__(self, spec: ts.Task, programs: Programs, world: int) -> None:
        self.spec, self.programs, self.world = spec, programs, world
        self.obs_dim = int(programs.obs_dims[world])
        self.meas_dim = int(programs.meas_dims[world])
        self.episode = None
        self._outcome_takes_unstable = _takes_unstable(spec.outcome)
        self._labels = {label: k for k, label in enumerate(spec.measure_labels())}
        # object name -> its COM's offset in the measurements (the label of its x)
        self.com_at = {m.name: self._labels[f"{m.name}.x"] for m in spec.measures
                       if isinstance(m, ts.Com)}  # fmt: skip

    def new_episode(self, rng: np.random.Generator, state=None) -> None:
        """Fresh episode state: ``state`` if given, else drawn from ``rng`` where the task
        makes one."""
        if state is not None:
            self.episode = state
        else:
            self.episode = self.spec.new_episode(rng) if self.spec.new_episode else None
        self._write_values()

    def _write_values(self) -> None:
        if self.spec.values is not None:
            vals = self.spec.values(self.episode)
            self.programs.values[self.world, : len(vals)] = vals

    def measures(self) -> ts.Readings:
        """This env's measurements at the last kernel run, as plain floats read by name."""
        return ts.Readings(self.programs.meas[self.world, : self.meas_dim].tolist(),
                           self._labels)  # fmt: skip

    def outcome(self, before: list[float], after: list[float], unstable: bool):
        """Reward and termination of a step from the measurements before and after it: the
        task's own, and for an unstable step EvoGym's cost and end (the one place)."""
        if self._outcome_takes_unstable:
            reward, terminated = self.spec.outcome(before, after, False, self.episode)
        else:
            reward, terminated = self.spec.outcome(before, after, self.episode)
        self._write_values()
        if unstable:
            return float(reward) - ts.UNSTABLE_COST, True
        return float(reward), bool(terminated)

    def com(self, name: str) -> np.ndarray | None:
        """The COM of a measured object at the last kernel run (None if not measured)."""
        k = self.com_at.get(name)
        return None if k is None else self.programs.meas[self.world, k : k + 2].copy()

    def info(self, unstable: bool) -> dict:
        """Extras for ``info``: the COM of every measured object, and whether the step was
        unstable."""
        out = {f"{name}_com": self.com(name) for name in self.com_at}
        out["unstable"] = bool(unstable)
        return out
