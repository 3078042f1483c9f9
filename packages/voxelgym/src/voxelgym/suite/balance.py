"""Balancing (EvoGym ``envs/balance.py``): Balancer-v0 and -v1."""

from voxelgym.suite._common import VOXEL
from voxelgym.taskspec import Com, Orientation, Relative, Task, register_task


def balance_at(x_goal: float, y_goal: float):
    """Reward moving the COM towards ``(x_goal, y_goal)`` (EvoGym's ``get_reward``)."""

    def outcome(before, after, episode):
        reward = abs(x_goal - before["robot.x"]) - abs(x_goal - after["robot.x"])
        reward += abs(y_goal - before["robot.y"]) - abs(y_goal - after["robot.y"])
        return reward, False

    return outcome


register_task(
    Task(
        id="Balancer-v0",
        summary="balance on top of a thin pole",
        description="The robot starts on top of a thin pole; the reward pays for keeping "
        "its centre of mass near (1.7, 0.5), the top of the pole (moving away costs "
        "reward). It sees its orientation. There is no goal.",
        family="balance",
        world="Balancer-v0.json",
        robot_at=(15, 3),
        observation=(Orientation(), Relative()),
        measures=(Com(),),
        outcome=balance_at(17 * VOXEL, 5.0 * VOXEL),
        max_episode_steps=600,
        evogym_class="evogym.envs.balance:Balance",
    )
)

register_task(
    Task(
        id="Balancer-v1",
        summary="jump onto a thin pole and balance there",
        description="The robot starts on the ground beside a thin pole; the reward pays for "
        "bringing its centre of mass towards (1.75, 0.6), on top of the pole, and keeping "
        "it there. It sees its orientation. There is no goal.",
        family="balance",
        world="Balancer-v1.json",
        robot_at=(10, 1),
        observation=(Orientation(), Relative()),
        measures=(Com(),),
        outcome=balance_at(17.5 * VOXEL, 6 * VOXEL),
        max_episode_steps=600,
        evogym_class="evogym.envs.balance:BalanceJump",
    )
)
