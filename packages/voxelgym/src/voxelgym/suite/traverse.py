"""Traversing terrain (EvoGym ``envs/traverse.py``): the stepper, obstacle, hurdle, gap,
platform and block-soup tasks. All observe COM velocity, orientation, relative positions and
the floor in the 11 voxel columns around the robot, and reward its displacement to the
right."""

import math

from voxelgym.suite._common import VOXEL, upright
from voxelgym.taskspec import (
    Com,
    FloorSight,
    Heading,
    Orientation,
    Placed,
    Relative,
    Task,
    Velocity,
    register_task,
)


def stairs(goal_x=None, window=None, fall_y=None):
    """EvoGym's ``StairsBase`` step: the displacement to the right; a bonus
    of 2 and the end past ``goal_x``; -3 and the end when the robot's COM falls below
    ``fall_y``; -3 and the end inside the fallen-over orientation window (``window`` is its
    margin: 0 for (pi/2, 3 pi/2), pi/12 for UpStepper's wider one). Checks run in EvoGym's
    order."""

    def outcome(before, after, episode):
        reward = after["robot.x"] - before["robot.x"]
        terminated = False
        if goal_x is not None and after["robot.x"] > goal_x:
            terminated = True
            reward += 2.0
        if fall_y is not None and after["robot.y"] < fall_y:
            reward -= 3.0
            terminated = True
        if window is not None and not upright(after["robot.heading"], window):
            terminated = True
            reward -= 3.0
        return reward, terminated

    return outcome


def _traverse(id, summary, description, robot_at, outcome, steps, evogym_class,
              terrain=("ground",), world=None, objects=()):  # fmt: skip
    return register_task(
        Task(
            id=id,
            summary=summary,
            description=description,
            family="traverse",
            world=world or f"{id}.json",
            robot_at=robot_at,
            observation=(Velocity(), Orientation(), Relative(), FloorSight(terrain, 5)),
            measures=(Com(), Heading()),
            outcome=outcome,
            max_episode_steps=steps,
            evogym_class=evogym_class,
            objects=objects,
        )
    )


_traverse(
    "UpStepper-v0",
    "climb up a flight of stairs",
    "The reward is the robot's displacement to the right up a staircase; reaching x = 6.9 "
    "ends the episode with a bonus of 2; tipping over (orientation between pi/2 - pi/12 and "
    "3 pi/2 + pi/12) ends it with a penalty of 3.",
    (1, 1),
    stairs(goal_x=69 * VOXEL, window=math.pi / 12),
    600,
    "evogym.envs.traverse:StepsUp",
)
_traverse(
    "DownStepper-v0",
    "walk down a flight of stairs",
    "The reward is the robot's displacement to the right down a staircase; reaching "
    "x = 7.4 ends the episode with a bonus of 2; tipping over (orientation between pi/2 and "
    "3 pi/2) ends it with a penalty of 3.",
    (1, 11),
    stairs(goal_x=74 * VOXEL, window=0.0),
    500,
    "evogym.envs.traverse:StepsDown",
)
_traverse(
    "ObstacleTraverser-v0",
    "walk right over bumpy ground",
    "The reward is the robot's displacement to the right over ground with bumps; reaching "
    "x = 7.9 ends the episode with a bonus of 2; tipping over (orientation between pi/2 and "
    "3 pi/2) ends it with a penalty of 3.",
    (2, 1),
    stairs(goal_x=79 * VOXEL, window=0.0),
    1000,
    "evogym.envs.traverse:WalkingBumpy",
)
_traverse(
    "ObstacleTraverser-v1",
    "walk right over rough ground with deep holes",
    "The reward is the robot's displacement to the right over very uneven ground; reaching "
    "x = 5.9 ends the episode with a bonus of 2.",
    (2, 4),
    stairs(goal_x=59 * VOXEL),
    1000,
    "evogym.envs.traverse:WalkingBumpy2",
)
_traverse(
    "Hurdler-v0",
    "walk right over tall hurdles",
    "The reward is the robot's displacement to the right over ground with tall vertical "
    "barriers; tipping over (orientation between pi/2 and 3 pi/2) ends the episode with a "
    "penalty of 3. There is no goal.",
    (2, 4),
    stairs(window=0.0),
    1000,
    "evogym.envs.traverse:VerticalBarrier",
)
_traverse(
    "PlatformJumper-v0",
    "jump right from one floating platform to the next",
    "The reward is the robot's displacement to the right across floating platforms at "
    "different heights; falling (COM below y = 0.4) or tipping over (orientation between "
    "pi/2 and 3 pi/2) ends the episode with a penalty of 3. There is no goal.",
    (1, 6),
    stairs(window=0.0, fall_y=0.4),
    1000,
    "evogym.envs.traverse:FloatingPlatform",
    terrain=tuple(f"platform_{i}" for i in range(1, 8)),
)
_traverse(
    "GapJumper-v0",
    "jump right over the gaps between floating platforms",
    "The reward is the robot's displacement to the right across platforms separated by "
    "gaps; falling (COM below y = 0.4) ends the episode with a penalty of 3. There is no "
    "goal.",
    (1, 6),
    stairs(fall_y=4 * VOXEL),
    1000,
    "evogym.envs.traverse:Gaps",
    terrain=tuple(f"platform_{i}" for i in range(1, 6)),
)

# BlockSoup: rigid blocks (x, y, size) poured into a trench, 26 in all, named block_0...
_BLOCKS = [
    (20, 1, 3), (24, 1, 3), (27, 1, 2), (31, 1, 3), (34, 1, 3), (38, 1, 2), (41, 1, 3),
    (45, 1, 3), (21, 4, 3), (24, 4, 2), (26, 4, 1), (29, 4, 2), (31, 4, 3), (34, 4, 2),
    (36, 4, 2), (40, 4, 3), (43, 4, 2), (46, 4, 3),
] + [(x, 7, 2) for x in range(20, 45, 3)]  # fmt: skip
BLOCKS = tuple(
    Placed(f"rigid_{size}x{size}.json", f"block_{i}", x, y)
    for i, (x, y, size) in enumerate(_BLOCKS)
)
_traverse(
    "Traverser-v0",
    "walk right across a trench filled with loose rigid blocks",
    "The reward is the robot's displacement to the right over a pit full of loose rigid "
    "blocks of three sizes that shift under it; the robot sees the ground and the blocks "
    "below it; reaching x = 5.9 ends the episode with a bonus of 2.",
    (1, 9),
    stairs(goal_x=59 * VOXEL),
    600,
    "evogym.envs.traverse:BlockSoup",
    terrain=("ground", *(b.name for b in BLOCKS)),
    objects=BLOCKS,
)
