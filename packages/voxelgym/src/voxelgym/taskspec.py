"""What a task is: one :class:`Task` entry in one table, from which everything else derives.

A task names its world (an EvoGym world file shipped in ``voxelgym/worlds``, extra objects,
where the robot goes), its observation (an ordered list of pieces), the measurements its
reward reads, its outcome function (reward and termination of one step, in EvoGym's order
of operations), its step limit and its reset randomness. The gymnasium registration, the
single and vector envs, ``max_dims``, rendering, codesign's task list and LASeR's prompts
all read :data:`TASKS`. This module imports numpy only.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar, NamedTuple

import numpy as np

# ------------------------------------------------------------------ observation pieces
# Each piece is one declaration: its opcode, the objects it reads, its size, the kernel row
# it compiles to, its row of the env docstring's table, and what makes its value sensitive
# to the last bit of a position (the fidelity test's concern).

# the observation kernel's opcodes (voxelgym._observe dispatches on them)
VEL, POS, OFFSET, REL, ORIENT, FLOOR, CEIL, VALUE, GOAL_DX = range(9)
UNUSED = -1  # a row field the piece does not use


class OpRow(NamedTuple):
    """One compiled piece, each field meaning one thing: the opcode, the slot of the object
    it reads and of a second one (an origin, or the first terrain object), the number of
    terrain objects, a reach in voxel columns, an episode value's index, and a range in
    voxels."""

    code: int
    obj: int = UNUSED
    other: int = UNUSED
    count: int = 0
    reach: int = 0
    value: int = UNUSED
    real: float = 0.0


OP_FIELDS = OpRow._fields[:-1]  # the integer fields, in the kernel's column order
Slot = Callable[[str], int]


class _Piece:
    """What every observation piece declares (the subclasses below are the pieces)."""

    code: ClassVar[int]
    sensitive_to: ClassVar[str | None] = None  # "turn": an unturned orientation; "edge":
    # a terrain point on a sight column's edge (both decided by a position's last bit)

    def objects(self) -> tuple[str, ...]:
        """The objects it reads, each its own slot (first use order)."""
        return (self.name,)

    def contiguous(self) -> tuple[str, ...]:
        """Objects it reads as one run of consecutive slots (a sight's terrain): given slots
        of their own after the named objects, the first passed to :meth:`row`."""
        return ()

    def size(self, points: Mapping[str, int]) -> int:
        """Its number of entries, given each object's point count."""
        return 2

    def row(self, slot: Slot, first_terrain: int) -> OpRow:
        return OpRow(self.code, obj=slot(self.name))

    def describe(self) -> tuple[str, str, str]:
        """(size, what, unit): its row of the env docstring's observation table."""
        raise NotImplementedError


@dataclass(frozen=True)
class Velocity(_Piece):
    """The object's centre-of-mass velocity (x, y): EvoGym's ``get_vel_com_obs``."""

    name: str = "robot"
    code: ClassVar[int] = VEL

    def describe(self):
        return "2", f"{self.name} centre-of-mass velocity (x, y)", "sim units/s"


@dataclass(frozen=True)
class Position(_Piece):
    """The object's centre of mass (x, y): EvoGym's ``get_pos_com_obs``."""

    name: str = "robot"
    code: ClassVar[int] = POS

    def describe(self):
        return "2", f"{self.name} centre of mass (x, y)", "sim units"


@dataclass(frozen=True)
class Offset(_Piece):
    """Centre of mass of ``name`` minus that of ``origin`` (x, y), e.g. package - robot."""

    name: str
    origin: str = "robot"
    code: ClassVar[int] = OFFSET

    def objects(self):
        return (self.name, self.origin)

    def row(self, slot, first_terrain):
        return OpRow(self.code, obj=slot(self.name), other=slot(self.origin))

    def describe(self):
        return "2", f"{self.name} COM minus {self.origin} COM (x, y)", "sim units"


@dataclass(frozen=True)
class Relative(_Piece):
    """Every point of the object minus its COM: all x, then all y (``get_relative_pos_obs``)."""

    name: str = "robot"
    code: ClassVar[int] = REL

    def size(self, points):
        return 2 * points[self.name]

    def describe(self):
        return "2n", f"x of each {self.name} point minus its COM x, then y", "sim units"


@dataclass(frozen=True)
class Orientation(_Piece):
    """The object's rotation since reset in [0, 2 pi] (``get_ort_obs``, physics §6)."""

    name: str = "robot"
    code: ClassVar[int] = ORIENT
    sensitive_to: ClassVar[str | None] = "turn"

    def size(self, points):
        return 1

    def describe(self):
        return "1", f"{self.name} orientation since reset, [0, 2 pi], ccw", "radians"


class _Sight(_Piece):
    """Floor and ceiling sight: the object and its terrain objects (contiguous slots)."""

    sensitive_to: ClassVar[str | None] = "edge"
    looking: ClassVar[str]

    def objects(self):
        return (self.name, *self.terrain)

    def contiguous(self):
        return self.terrain

    def size(self, points):
        return 2 * self.reach + 1

    def row(self, slot, first_terrain):
        return OpRow(self.code, obj=slot(self.name), other=first_terrain,
                     count=len(self.terrain), reach=self.reach,
                     real=float(self.sight_range))  # fmt: skip

    def describe(self):
        more = " ..." if len(self.terrain) > 3 else ""
        return (str(2 * self.reach + 1),
                f"distance {self.looking} {', '.join(self.terrain[:3])}{more} per voxel column "
                f"within {self.reach} of the {self.name} COM, at most {self.sight_range:g} "
                "voxels", "sim units")  # fmt: skip


@dataclass(frozen=True)
class FloorSight(_Sight):
    """Distance down to the terrain in each voxel column within ``reach`` columns of the
    object's COM, at most ``sight_range`` voxels (``get_floor_obs``): ``2 reach + 1`` values."""

    terrain: tuple[str, ...]
    reach: int
    sight_range: float = 5.0
    name: str = "robot"
    code: ClassVar[int] = FLOOR
    looking: ClassVar[str] = "down to"


@dataclass(frozen=True)
class CeilingSight(_Sight):
    """As :class:`FloorSight`, looking up (``get_ceil_obs``)."""

    terrain: tuple[str, ...]
    reach: int
    sight_range: float = 5.0
    name: str = "robot"
    code: ClassVar[int] = CEIL
    looking: ClassVar[str] = "up to"


@dataclass(frozen=True)
class EpisodeValue(_Piece):
    """One number the task's episode state provides (``Task.values``), e.g. a goal index."""

    index: int
    code: ClassVar[int] = VALUE

    def objects(self):
        return ()

    def size(self, points):
        return 1

    def row(self, slot, first_terrain):
        return OpRow(self.code, value=self.index)

    def describe(self):
        return "1", f"episode value {self.index} (see Rewards)", ""


@dataclass(frozen=True)
class GoalOffset(_Piece):
    """Episode value ``index`` (an x position) minus the object's COM x."""

    index: int
    name: str = "robot"
    code: ClassVar[int] = GOAL_DX

    def size(self, points):
        return 1

    def row(self, slot, first_terrain):
        return OpRow(self.code, obj=slot(self.name), value=self.index)

    def describe(self):
        return "1", f"episode value {self.index} minus the {self.name} COM x", "sim units"


Piece = Velocity | Position | Offset | Relative | Orientation | FloorSight | CeilingSight
Piece = Piece | EpisodeValue | GoalOffset

# ------------------------------------------------------------------ measurements
# the measurement kernel's opcodes
M_COM, M_ORIENT, M_HULL, M_SPAN_X, M_SPAN_Y = range(5)


@dataclass(frozen=True)
class Com:
    """Measurement: the object's centre of mass, two values: ``<name>.x``, ``<name>.y``."""

    name: str = "robot"
    code: ClassVar[int] = M_COM
    size: ClassVar[int] = 2

    def labels(self) -> tuple[str, ...]:
        """The names an outcome reads its values by (``after["robot.x"]``)."""
        return (f"{self.name}.x", f"{self.name}.y")


@dataclass(frozen=True)
class Heading:
    """Measurement: the object's orientation (physics §6): ``<name>.heading``."""

    name: str = "robot"
    code: ClassVar[int] = M_ORIENT
    size: ClassVar[int] = 1

    def labels(self) -> tuple[str, ...]:
        return (f"{self.name}.heading",)


@dataclass(frozen=True)
class HullArea:
    """Measurement: the area of the convex hull of the object's points, as EvoGym finds it:
    ``<name>.hull_area``."""

    name: str = "robot"
    code: ClassVar[int] = M_HULL
    size: ClassVar[int] = 1

    def labels(self) -> tuple[str, ...]:
        return (f"{self.name}.hull_area",)


@dataclass(frozen=True)
class Span:
    """Measurement: the extent of the object's points along ``axis`` (0 = x, 1 = y):
    ``<name>.span_x`` or ``<name>.span_y``."""

    axis: int
    name: str = "robot"
    size: ClassVar[int] = 1

    @property
    def code(self) -> int:
        return M_SPAN_X if self.axis == 0 else M_SPAN_Y

    def labels(self) -> tuple[str, ...]:
        return (f"{self.name}.span_{'xy'[self.axis]}",)


class Readings(list):
    """A step's measurement values, read by name (``after["robot.x"]``, the labels of the
    task's measures) or by position (in :attr:`Task.measures` order)."""

    def __init__(self, values: Sequence[float], index: Mapping[str, int]) -> None:
        super().__init__(values)
        self.index = index

    def __getitem__(self, key):
        if isinstance(key, str):
            if key not in self.index:
                raise KeyError(f"no measurement {key!r}; this task measures "
                               f"{', '.join(self.index)}")  # fmt: skip
            key = self.index[key]
        return super().__getitem__(key)


Measure = Com | Heading | HullArea | Span


def measure_size(m: Measure) -> int:
    return m.size


# ------------------------------------------------------------------ the task


@dataclass(frozen=True)
class Placed:
    """An object from a single-object world file, renamed and placed at cell ``(x, y)``."""

    file: str
    name: str
    x: int
    y: int


Outcome = Callable[[Sequence[float], Sequence[float], Any], tuple[float, bool]]
UNSTABLE_COST = 3.0  # EvoGym's cost of an unstable step, which also ends the episode


@dataclass(frozen=True)
class Task:
    """One EvoGym task.

    Attributes:
        id: EvoGym's id (``Walker-v0``); registered as ``voxelgym/<id>``.
        summary: One line: what the robot must do.
        description: What the reward pays for, in words (docs and LASeR's prompts).
        family: ``walk``, ``traverse``, ``climb``, ``jump``, ``balance``, ``flip``,
            ``manipulate``, ``shape`` or ``multi-goal``.
        world: World file in ``voxelgym/worlds`` holding the terrain and objects.
        robot_at: Cell of the bottom-left corner of the robot's whole body array.
        observation: The observation, piece by piece, in order.
        measures: What :attr:`outcome` reads, each step before and after.
        outcome: ``outcome(before, after, episode) -> (reward, terminated)``: the task's
            own reward and goal; ``before`` and ``after`` are the measurement values (in
            :attr:`measures` order) at the previous and the current step, ``episode`` the
            state :attr:`new_episode` made. An unstable step is the registry's: it costs
            :data:`UNSTABLE_COST` and ends the episode, whatever the task (an outcome of the
            older form ``(before, after, unstable, episode)`` is still called, with
            ``unstable`` False).
        max_episode_steps: Truncation limit (EvoGym's registration).
        objects: Objects added from single-object files (Traverser's blocks).
        layout: ``layout(rng) -> {name: (x, y)}``: where objects go at each reset (Catcher).
        new_episode: ``new_episode(rng) -> state`` at every reset (BiWalk's goals).
        values: ``values(state) -> list[float]`` read by :class:`EpisodeValue` pieces.
        tracked: Objects the camera follows.
        evogym_class: EvoGym's class of the task (``evogym.envs.walk:WalkingFlat``).
    """

    id: str
    summary: str
    description: str
    family: str
    world: str
    robot_at: tuple[int, int]
    observation: tuple[Piece, ...]
    measures: tuple[Measure, ...]
    outcome: Outcome
    max_episode_steps: int
    evogym_class: str
    objects: tuple[Placed, ...] = ()
    layout: Callable[[np.random.Generator], dict[str, tuple[int, int]]] | None = None
    new_episode: Callable[[np.random.Generator], Any] | None = None
    values: Callable[[Any], Sequence[float]] | None = None
    n_values: int = 0
    tracked: tuple[str, ...] = ("robot",)

    @property
    def randomised(self) -> bool:
        """Whether a reset draws anything (layout or episode state) from ``np_random``."""
        return self.layout is not None or self.new_episode is not None

    def named_objects(self) -> tuple[str, ...]:
        """Objects the observation and measurements refer to, in first-use order."""
        names: list[str] = ["robot"]
        wanted = [n for piece in self.observation for n in piece.objects()]
        wanted += [m.name for m in self.measures] + list(self.tracked)
        for n in wanted:
            if n not in names:
                names.append(n)
        return tuple(names)

    def measure_labels(self) -> tuple[str, ...]:
        """Every measured value's name, in order (what outcomes read them by)."""
        return tuple(label for m in self.measures for label in m.labels())

    def head_size(self) -> int:
        """Observation entries that do not depend on the robot's point count."""
        return sum(p.size({}) for p in self.observation if not isinstance(p, Relative))

    def observation_size(self, points: dict[str, int]) -> int:
        """Observation length given each object's point count."""
        return sum(piece.size(points) for piece in self.observation)


TASKS: dict[str, Task] = {}
ALIASES = {"WingspanMaximizer-v0": "WingspanMazimizer-v0"}  # EvoGym's id is misspelled
ENTRY_POINT_GROUP = "voxelgym.tasks"  # installed packages' tasks, loaded on an unknown id
_HOOKS: list[Callable[[Task], None]] = []  # what else a registration fills (envs, gymnasium)


def _code_digest(code) -> str:
    """SHA-256 of a code object's behaviour: bytecode, constants (nested code included) and
    names, not its file or line numbers."""
    import hashlib

    parts = [code.co_code, repr(code.co_names).encode(), repr(code.co_varnames).encode()]
    for const in code.co_consts:
        parts.append(_code_digest(const).encode() if hasattr(const, "co_code")
                     else repr(const).encode())  # fmt: skip
    return hashlib.sha256(b"\0".join(parts)).hexdigest()


def _value_digest(value: Any) -> str:
    import hashlib

    if callable(value) and hasattr(value, "__code__"):
        return "code:" + _code_digest(value.__code__)
    if isinstance(value, tuple | list):
        return "[" + ",".join(_value_digest(v) for v in value) + "]"
    text = repr(value)
    return hashlib.sha256(text.encode()).hexdigest() if len(text) > 64 else text


def fingerprint(task: Task) -> dict[str, str]:
    """Each field of ``task`` as a short text that changes when its definition does (the
    code of its functions, not where they are written): what a stored run compares."""
    return {f.name: _value_digest(getattr(task, f.name)) for f in fields(task)
            if f.compare}  # fmt: skip


def register_task(task: Task) -> Task:
    """Make ``task`` known everywhere, the one way to do so: :data:`TASKS`, and through the
    hooks the env modules add, its env class, ``voxelgym/<id>`` with gymnasium and (while
    ``voxelgym.evogym`` is imported) EvoGym's plain id. Registering an equal definition again
    (a module imported twice) is a no-op; another task under a known id is an error."""
    labels = task.measure_labels()
    twice = sorted({label for label in labels if labels.count(label) > 1})
    if twice:
        raise ValueError(f"task {task.id!r} measures {', '.join(twice)} twice; measure each "
                         "value once")  # fmt: skip
    known = TASKS.get(task.id)
    if known is not None:
        if fingerprint(known) == fingerprint(task):
            return known
        raise ValueError(f"task {task.id!r} is registered already, with another definition")
    TASKS[task.id] = task
    for hook in _HOOKS:
        hook(task)
    return task


def on_register(hook: Callable[[Task], None]) -> None:
    """Call ``hook(task)`` for every task registered so far and for each one after (a hook
    given again is called on every task again, and kept once)."""
    if hook not in _HOOKS:
        _HOOKS.append(hook)
    for task in list(TASKS.values()):
        hook(task)


_loaded_entry_points = False


def load_entry_points() -> None:
    """Import every installed package's tasks (entry points of :data:`ENTRY_POINT_GROUP`:
    a module that registers its tasks, or a :class:`Task`), once per process."""
    global _loaded_entry_points
    if _loaded_entry_points:
        return
    _loaded_entry_points = True
    from importlib.metadata import entry_points

    for point in entry_points(group=ENTRY_POINT_GROUP):
        loaded = point.load()
        if isinstance(loaded, Task):
            register_task(loaded)


def task(name: str) -> Task:
    """The task called ``name`` (EvoGym's id, e.g. ``"Carrier-v0"``; ``voxelgym/`` allowed),
    or a ValueError naming the closest known ids."""
    bare = (
        name.split("/", 1)[1] if isinstance(name, str) and name.startswith("voxelgym/") else name
    )
    bare = ALIASES.get(bare, bare)
    if bare not in TASKS:
        load_entry_points()
    if bare in TASKS:
        return TASKS[bare]
    close = difflib.get_close_matches(str(bare), list(TASKS), n=3, cutoff=0.5)
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    raise ValueError(f"unknown task {name!r}; {hint}known tasks: {', '.join(TASKS)}")
