"""Jumping in place (EvoGym ``envs/jump.py``): Jumper."""

from voxelgym.taskspec import Com, FloorSight, Relative, Task, Velocity, register_task


def jumper(before, after, episode):
    """10 x the rise of the COM minus 5 x its sideways drift (either way)."""
    rise, drift = after["robot.y"] - before["robot.y"], after["robot.x"] - before["robot.x"]
    reward = rise * 10 - abs(drift) * 5
    return reward, False


register_task(
    Task(
        id="Jumper-v0",
        summary="jump as high as possible while staying in place",
        description="The reward is 10 times the upward motion of the robot's centre of mass "
        "minus 5 times its sideways motion, so it pays for jumping straight up; the robot "
        "sees the ground in the 5 voxel columns around it. There is no goal.",
        family="jump",
        world="Jumper-v0.json",
        robot_at=(32, 1),
        observation=(Velocity(), Relative(), FloorSight(("ground",), 2)),
        measures=(Com(),),
        outcome=jumper,
        max_episode_steps=500,
        evogym_class="evogym.envs.jump:StationaryJump",
    )
)
