"""Walking tasks (EvoGym ``envs/walk.py``): Walker, BridgeWalker, CaveCrawler."""

from voxelgym.suite._common import VOXEL, walk_to
from voxelgym.taskspec import (
    CeilingSight,
    Com,
    FloorSight,
    Orientation,
    Relative,
    Task,
    Velocity,
    register_task,
)

register_task(
    Task(
        id="Walker-v0",
        summary="walk as far right as possible on flat ground",
        description="The reward is the robot's displacement to the right on flat ground; "
        "reaching x = 9.9 ends the episode with a bonus of 1.",
        family="walk",
        world="Walker-v0.json",
        robot_at=(1, 1),
        observation=(Velocity(), Relative()),
        measures=(Com(),),
        outcome=walk_to(99 * VOXEL),
        max_episode_steps=500,
        evogym_class="evogym.envs.walk:WalkingFlat",
    )
)

register_task(
    Task(
        id="BridgeWalker-v0",
        summary="walk right across a soft rope bridge that sags under load",
        description="The reward is the robot's displacement to the right along soft bridge "
        "spans hung between fixed pillars; reaching x = 6.0 ends the episode with a bonus "
        "of 1. The robot sees its own orientation.",
        family="walk",
        world="BridgeWalker-v0.json",
        robot_at=(2, 5),
        observation=(Velocity(), Orientation(), Relative()),
        measures=(Com(),),
        outcome=walk_to(60 * VOXEL),
        max_episode_steps=500,
        evogym_class="evogym.envs.walk:SoftBridge",
    )
)

register_task(
    Task(
        id="CaveCrawler-v0",
        summary="crawl right through a low, winding cave",
        description="The reward is the robot's displacement to the right through a cave "
        "whose ceiling comes down low, so tall bodies get stuck; the robot sees the floor "
        "and the ceiling in the 11 voxel columns around it; reaching x = 6.9 ends the "
        "episode with a bonus of 1.",
        family="walk",
        world="CaveCrawler-v0.json",
        robot_at=(1, 2),
        observation=(
            Velocity(),
            Relative(),
            FloorSight(("terrain",), 5),
            CeilingSight(("terrain",), 5),
        ),
        measures=(Com(),),
        outcome=walk_to(69 * VOXEL),
        max_episode_steps=1000,
        evogym_class="evogym.envs.walk:Duck",
    )
)
