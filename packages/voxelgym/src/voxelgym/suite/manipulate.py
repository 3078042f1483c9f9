"""Moving objects (EvoGym ``envs/manipulate.py``): carrying, pushing, throwing, lifting,
toppling and sliding a beam, catching."""

from voxelgym.suite._common import VOXEL
from voxelgym.taskspec import (
    Com,
    Offset,
    Orientation,
    Placed,
    Relative,
    Task,
    Velocity,
    register_task,
)

PACKAGE_VIEW = (Velocity(), Offset("package"), Velocity("package"))  # EvoGym's PackageBase
PACKAGE_OBSERVATION = (*PACKAGE_VIEW, Relative())


def carry(thresh_y: float, goal_x: float | None):
    """CarrySmallRect: half the package's and half the robot's displacement to the right,
    plus 10 x the package's change in height while it is below ``thresh_y`` (dropping it
    costs); a bonus of 1 and the end once the robot passes ``goal_x``."""

    def outcome(before, after, episode):
        reward = (after["package.x"] - before["package.x"]) * 0.5
        reward += (after["robot.x"] - before["robot.x"]) * 0.5
        if after["package.y"] < thresh_y:
            reward += 10 * (after["package.y"] - before["package.y"])
        terminated = False
        if goal_x is not None and after["robot.x"] > goal_x:
            terminated = True
            reward += 1.0
        return reward, terminated

    return outcome


def carry_to_table(before, after, episode):
    """CarrySmallRectToTable. EvoGym's first line (twice the package's approach to
    x = 4.85) is overwritten by the second before use, so only the robot's approach to
    x = 4.0 pays; the drop penalty applies below y = 0.6, or 0.4 once the package is past
    x = 2.0."""
    reward = abs(40 * VOXEL - before["robot.x"]) - abs(40 * VOXEL - after["robot.x"])
    thresh = 6.0 * VOXEL
    if after["package.x"] > 20 * VOXEL:
        thresh = 4.0 * VOXEL
    if after["package.y"] < thresh:
        reward += 10 * (after["package.y"] - before["package.y"])
    return reward, False


def push(goal_x: float):
    """PackageBase.get_reward: 0.75 x the package's and 0.5 x the robot's displacement to the
    right, plus the decrease of their distance in x, plus 10 x the package's change in height
    once it is below y = 0 (fallen off); a bonus of 1 and the end past ``goal_x``."""

    def outcome(before, after, episode):
        reward = (after["package.x"] - before["package.x"]) * 0.75
        reward += (after["robot.x"] - before["robot.x"]) * 0.5
        reward += (abs(before["robot.x"] - before["package.x"])
                   - abs(after["robot.x"] - after["package.x"]))  # fmt: skip
        if after["package.y"] < 0.0 * VOXEL:
            reward += 10 * (after["package.y"] - before["package.y"])
        terminated = False
        if after["robot.x"] > goal_x:
            terminated = True
            reward += 1.0
        return reward, terminated

    return outcome


def throw(before, after, episode):
    """ThrowSmallRect: the package's displacement to the right, plus a quarter of the
    robot's displacement to the left (sign flipped while the robot is left of x = 0)."""
    motion_penalty = (before["robot.x"] - after["robot.x"]) * 0.25
    if after["robot.x"] < 0:
        motion_penalty *= -1
    reward = after["package.x"] - before["package.x"] + motion_penalty
    return reward, False


def lift(before, after, episode):
    """LiftSmallRect: 10 x the package's rise, 10 x its approach to x = 0.55, and 20 x the
    robot's change in height while the robot is below y = 0.3."""
    reward = (after["package.y"] - before["package.y"]) * 10
    goal = 5.5 * VOXEL
    reward += (abs(goal - before["package.x"]) - abs(goal - after["package.x"])) * 10
    thresh = 3
    if after["robot.y"] < thresh * VOXEL:
        reward += 20 * (after["robot.y"] - before["robot.y"])
    return reward, False


def topple(before, after, episode):
    """ToppleBeam: the robot's approach to the beam in x, the beam's motion in x (1 x) and in
    y (3 x, either way), and 10 x its fall; a bonus of 1 and the end once the beam's COM is
    left of x = 0.2."""
    reward = abs(before["beam.x"] - before["robot.x"]) - abs(after["beam.x"] - after["robot.x"])
    reward += abs(after["beam.x"] - before["beam.x"]) * 1.0
    reward += abs(after["beam.y"] - before["beam.y"]) * 3.0
    reward += (before["beam.y"] - after["beam.y"]) * 10
    complete = after["beam.x"] < 2 * VOXEL
    if complete:
        reward += 1.0
    return reward, complete


def slide(before, after, episode):
    """SlideBeam: the robot's approach to the beam in x and the beam's displacement in x; a
    bonus of 1 and the end once the beam's COM is left of x = 0.2."""
    reward = abs(before["beam.x"] - before["robot.x"]) - abs(after["beam.x"] - after["robot.x"])
    reward += (after["beam.x"] - before["beam.x"]) * 1.0
    complete = after["beam.x"] < 2 * VOXEL
    if complete:
        reward += 1.0
    return reward, complete


def _package_task(id, summary, description, robot_at, outcome, steps, evogym_class,
                  observation=PACKAGE_OBSERVATION, thing="package"):  # fmt: skip
    return register_task(
        Task(
            id=id,
            summary=summary,
            description=description,
            family="manipulate",
            world=f"{id}.json",
            robot_at=robot_at,
            observation=observation,
            measures=(Com(), Com(thing)),
            outcome=outcome,
            max_episode_steps=steps,
            evogym_class=evogym_class,
            tracked=("robot", thing),
        )
    )


_package_task(
    "Carrier-v0",
    "carry a soft box to the right without dropping it",
    "A soft 3x2 box rests on top of the robot; the reward is half the box's and half the "
    "robot's displacement to the right, minus 10 times any fall of the box below y = 0.3 "
    "(dropping it); reaching x = 9.9 ends the episode with a bonus of 1.",
    (1, 1),
    carry(3.0 * VOXEL, 99 * VOXEL),
    500,
    "evogym.envs.manipulate:CarrySmallRect",
)
_package_task(
    "Carrier-v1",
    "carry a box over a gap and put it on a table",
    "The robot carries a rigid box from a ledge towards a table; the reward is the robot's "
    "approach to x = 4.0, minus 10 times any fall of the box below y = 0.6 (below 0.4 once "
    "the box is past x = 2). There is no goal.",
    (1, 4),
    carry_to_table,
    1000,
    "evogym.envs.manipulate:CarrySmallRectToTable",
)
_package_task(
    "Pusher-v0",
    "push a soft box to the right",
    "A soft 3x2 box lies on the ground ahead of the robot; the reward is 0.75 times the "
    "box's and 0.5 times the robot's displacement to the right plus how much closer they "
    "get in x, minus 10 times the box's fall once it drops off the terrain; reaching "
    "x = 9.9 ends the episode with a bonus of 1.",
    (1, 1),
    push(99 * VOXEL),
    500,
    "evogym.envs.manipulate:PushSmallRect",
)
_package_task(
    "Pusher-v1",
    "push a box to the right from the far side",
    "The robot starts to the right of a rigid box and must bring it along to the right; "
    "the reward is as in Pusher-v0 (the box's and the robot's displacement to the right "
    "and their approach in x); reaching x = 6.9 ends the episode with a bonus of 1.",
    (13, 1),
    push(69 * VOXEL),
    600,
    "evogym.envs.manipulate:PushSmallRectOnOppositeSide",
)
_package_task(
    "Thrower-v0",
    "throw a box as far to the right as possible",
    "A soft 3x2 box rests on the robot; the reward is the box's displacement to the right "
    "plus a quarter of the robot's own displacement to the left (the robot should throw, "
    "not walk). There is no goal.",
    (1, 1),
    throw,
    300,
    "evogym.envs.manipulate:ThrowSmallRect",
)
_package_task(
    "Lifter-v0",
    "lift a box out of a pit",
    "The robot stands in a pit under a small rigid box; the reward is 10 times the box's "
    "rise and 10 times its approach to x = 0.55, plus 20 times the robot's change in height "
    "while the robot is below y = 0.3. It sees the box's orientation. There is no goal.",
    (2, 3),
    lift,
    300,
    "evogym.envs.manipulate:LiftSmallRect",
    observation=(*PACKAGE_VIEW, Orientation("package"), Relative()),
)
_BEAM_VIEW = (Offset("beam"), Velocity(), Velocity("beam"), Orientation("beam"), Relative())
_package_task(
    "BeamToppler-v0",
    "topple a beam off its pegs",
    "A rigid beam lies on two pegs; the reward is the robot's approach to the beam in x, "
    "the beam's motion (1 x in x and 3 x in y, either way) and 10 times its fall; the beam "
    "reaching x < 0.2 ends the episode with a bonus of 1.",
    (1, 1),
    topple,
    1000,
    "evogym.envs.manipulate:ToppleBeam",
    observation=_BEAM_VIEW,
    thing="beam",
)
_package_task(
    "BeamSlider-v0",
    "slide a beam along a row of pegs",
    "A rigid beam lies across a row of pegs; the reward is the robot's approach to the beam "
    "in x and the beam's displacement to the right, while (EvoGym's quirk) the episode ends "
    "with a bonus of 1 only when the beam's COM reaches x < 0.2, on the left.",
    (1, 1),
    slide,
    1000,
    "evogym.envs.manipulate:SlideBeam",
    observation=_BEAM_VIEW,
    thing="beam",
)


def catch(before, after, episode):
    """CatchSmallRect: the robot's approach to the package in x, plus 10 x the package's
    change in height while it is below y = 0.5 (letting it fall costs). No end but the step
    limit."""
    reward = (abs(before["robot.x"] - before["package.x"])
              - abs(after["robot.x"] - after["package.x"]))  # fmt: skip
    if after["package.y"] < 5.0 * VOXEL:
        reward += 10 * (after["package.y"] - before["package.y"])
    return reward, False


def catcher_layout(rng) -> dict[str, tuple[int, int]]:
    """Catcher's package and pegs shifted by one offset drawn at every reset: x in [-6, 4]
    and y in [0, 5] cells (EvoGym's ``random.randint``; here the env's ``np_random``)."""
    dx, dy = int(rng.integers(-6, 5)), int(rng.integers(0, 6))
    return {"package": (21 + dx, 41 + dy), "peg1": (17 + dx, 39 + dy), "peg2": (19 + dx, 25 + dy)}


register_task(
    Task(
        id="Catcher-v0",
        summary="catch a falling box",
        description="A soft box slides off two pegs high above and falls; the reward is "
        "the robot's approach to the box in x, minus 10 times the box's fall while it is "
        "below y = 0.5 (so it pays for catching it). The box and pegs move to a random "
        "offset at every reset. There is no goal.",
        family="manipulate",
        world="Walker-v0.json",
        robot_at=(22, 1),
        observation=(
            Offset("package"),
            Velocity(),
            Velocity("package"),
            Orientation("package"),
            Relative(),
        ),
        measures=(Com(), Com("package")),
        outcome=catch,
        max_episode_steps=400,
        evogym_class="evogym.envs.manipulate:CatchSmallRect",
        objects=(
            Placed("package.json", "package", 21, 41),
            Placed("peg.json", "peg1", 17, 39),
            Placed("peg.json", "peg2", 19, 25),
        ),
        layout=catcher_layout,
        tracked=("robot", "package"),
    )
)
