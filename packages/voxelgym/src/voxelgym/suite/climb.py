"""Climbing (EvoGym ``envs/climb.py``): Climber-v0, -v1 and -v2."""

from voxelgym.suite._common import VOXEL
from voxelgym.taskspec import (
    CeilingSight,
    Com,
    Orientation,
    Relative,
    Task,
    Velocity,
    register_task,
)


def climb_to(goal_y: float):
    """Reward the rise of the COM; a bonus of 1 and the end once it passes ``goal_y``."""

    def outcome(before, after, episode):
        reward = after["robot.y"] - before["robot.y"]
        terminated = False
        if after["robot.y"] > goal_y:
            terminated = True
            reward += 1.0
        return reward, terminated

    return outcome


def climb_pipe(before, after, episode):
    """Climber-v2: the rise of the COM plus a fifth of its motion to the right."""
    reward = (after["robot.y"] - before["robot.y"]) + (after["robot.x"] - before["robot.x"]) * 0.2
    return reward, False


register_task(
    Task(
        id="Climber-v0",
        summary="climb up a vertical chimney with flat walls",
        description="The robot stands at the bottom of a narrow vertical chimney; the reward "
        "is the upward motion of its centre of mass (pushing against both walls); reaching "
        "y = 8.6 ends the episode with a bonus of 1.",
        family="climb",
        world="Climber-v0.json",
        robot_at=(1, 1),
        observation=(Velocity(), Relative()),
        measures=(Com(),),
        outcome=climb_to(86 * VOXEL),
        max_episode_steps=400,
        evogym_class="evogym.envs.climb:Climb0",
    )
)

register_task(
    Task(
        id="Climber-v1",
        summary="climb up a vertical chimney with soft, uneven walls",
        description="As Climber-v0 in a chimney whose walls have soft, moving parts; the "
        "reward is the upward motion of the robot's centre of mass; reaching y = 6.5 ends "
        "the episode with a bonus of 1.",
        family="climb",
        world="Climber-v1.json",
        robot_at=(1, 1),
        observation=(Velocity(), Relative()),
        measures=(Com(),),
        outcome=climb_to(65 * VOXEL),
        max_episode_steps=600,
        evogym_class="evogym.envs.climb:Climb1",
    )
)

register_task(
    Task(
        id="Climber-v2",
        summary="climb up and to the right through a stepped pipe",
        description="The robot climbs a pipe that rises in steps to the right; the reward is "
        "the upward motion of its centre of mass plus a fifth of its motion to the right. "
        "It sees its orientation and the pipe's ceiling in the 7 columns around it. There "
        "is no goal.",
        family="climb",
        world="Climber-v2.json",
        robot_at=(1, 1),
        observation=(Velocity(), Orientation(), Relative(), CeilingSight(("pipe",), 3)),
        measures=(Com(),),
        outcome=climb_pipe,
        max_episode_steps=1000,
        evogym_class="evogym.envs.climb:Climb2",
    )
)
