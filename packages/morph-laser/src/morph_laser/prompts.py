"""LASeR's prompts, in this project's words, with the original's content: the voxel robot,
the simulation, the task, the two validity rules, the best evaluated designs with their
fitness in ascending order, and a request for one new design reaching a target fitness,
written between ``<begin>`` and ``<end>`` as a numpy array."""

from __future__ import annotations

import numpy as np

FIVE = "5 x 5"  # the published prompts' body size, replaced by any other shape's


def sized(text: str, shape: tuple[int, int]) -> str:
    """A prompt for bodies of ``shape``: the published (5 x 5) text itself for 5x5."""
    return text.replace(FIVE, f"{shape[0]} x {shape[1]}")


SYSTEM = (
    "You act as the variation operator of an evolutionary algorithm. You receive evaluated "
    "solutions, each a numpy array followed by a comma and its fitness, separated by "
    "semicolons and sorted by fitness in ascending order (higher is better). Propose one new "
    "solution expected to reach the requested fitness, reasoning from how the evaluated "
    "solutions relate to their scores. A solution is a 5 x 5 matrix of integers from 0 to 4. "
    "Write it in numpy array form between <begin> and <end>. It must differ from every "
    "evaluated solution. Output only the solution, no explanation."
)

ROBOT = (
    "We design the body of a two-dimensional voxel-based soft robot: a 5 x 5 grid of square "
    "voxels. Voxels that share a side (same row or same column, adjacent) are joined; "
    "diagonal neighbours are not. Gravity acts on the robot and its bottom row rests on the "
    "ground. Each voxel is one of five materials, written as integers: 0 empty (no voxel), 1 "
    "rigid (does not deform), 2 soft (deforms elastically), 3 horizontal actuator (expands "
    "and contracts left-right), 4 vertical actuator (expands and contracts up-down). "
)

SIMULATION = (
    "The simulator turns every voxel into a square of point masses joined by springs along "
    "its sides and diagonals (a mass-spring system obeying Hooke's law); neighbouring voxels "
    "share the masses and springs of their common side. All masses are equal and all rest "
    "lengths fixed; the spring stiffness depends on the material, the stiffer one winning on "
    "a shared side. Actuators follow the controller's signals by changing the rest lengths "
    "of their springs horizontally or vertically. "
)

TASKS = {
    "Walker-v0": "The task: walk to the right as fast as possible on flat ground. ",
    "Carrier-v0": (
        "The task: a box three voxels wide starts on top of the robot; carry it to the right "
        "as fast as possible, keeping it on top without letting it fall off. "
    ),
    "Pusher-v0": (
        "The task: a box three voxels wide starts to the right of the robot; push it to the "
        "right as fast as possible while staying close to it. "
    ),
    "BridgeWalker-v0": (
        "The task: walk to the right as fast as possible across a soft bridge that sags and "
        "sways under the robot's weight. "
    ),
}

RULES = (
    "A design is valid only if (1) its voxels form one connected piece: every non-empty voxel "
    "has a non-empty voxel directly above, below, left or right of it, for example "
    "[[2,2,2,2,2],[1,0,1,0,1],[0,4,3,4,0],[1,0,1,0,1],[0,0,0,0,0]] is invalid because the 1 in "
    "the fourth row and fifth column touches nothing; and (2) it has at least one actuator "
    "(a 3 or a 4). "
)

HINTS = (
    "Study how the evaluated solutions relate to their fitness and use it. Empty voxels can "
    "shape useful parts such as legs, but use no more than 10 of them. A good design need "
    "not be symmetric. "
)

REFLECT = (
    "The solution you just proposed is too similar to one already evaluated; it needs a "
    "change for diversity. Decide which voxels can take another material without hurting "
    "its fitness, changing at most 3 voxels, based on the evaluated solutions, and keeping "
    "the design valid. Say which voxels you would change and why."
)

REFLECT_ANSWER = (
    "Now write the resulting solution, with at most three voxels changed and no further "
    "explanation, in numpy array form between <begin> and <end>."
)


def grid_text(grid: np.ndarray) -> str:
    """A grid as a nested list, e.g. ``[[0, 3, ...], ...]``."""
    return str(np.asarray(grid, dtype=np.int64).tolist())


def task_words(task: str, task_text: str = "") -> str:
    """The prompt's sentence on the task: ``task_text`` when given (any task, in the words
    of its definition), else LASeR's own text for the four tasks it was published with."""
    if task_text:
        return task_text if task_text.endswith(" ") else task_text + " "
    if task not in TASKS:
        raise ValueError(
            f"no LASeR prompt for task {task!r}; pass task_text (codesign writes it from the "
            f"task's definition in voxelgym) or use one of {', '.join(TASKS)}"
        )
    return TASKS[task]


def system_prompt(shape: tuple[int, int] = (5, 5)) -> str:
    """The system message for bodies of ``shape`` (:data:`SYSTEM` for 5x5)."""
    return sized(SYSTEM, shape)


def user_prompt(
    task: str,
    shots: list[tuple[np.ndarray, float]],
    target: float,
    task_text: str = "",
    shape: tuple[int, int] = (5, 5),
) -> str:
    """The proposal request: robot, simulation, task, rules, ``shots`` (ascending fitness),
    hints and the target fitness; the robot's size is ``shape`` (the published text for
    5x5; the validity example stays the published 5x5 one)."""
    words = task_words(task, task_text)
    ordered = sorted(shots, key=lambda shot: shot[1])
    examples = "; ".join(f"{grid_text(g)}, {f:.3f}" for g, f in ordered)
    return (
        sized(ROBOT, shape)
        + SIMULATION
        + words
        + RULES
        + "Evaluated solutions, each followed by its fitness, separated by semicolons, in "
        + f"ascending order of fitness (higher is better): {examples}. "
        + HINTS
        + f"Now propose a new solution with a fitness of {target:.3f}. It must differ from the "
        + "solutions above. Write it between <begin> and <end>. No explanation."
    )
