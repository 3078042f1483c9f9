"""Several goals in a row (EvoGym ``envs/multi_goal.py``): BidirectionalWalker."""

from voxelgym.suite._common import VOXEL
from voxelgym.taskspec import (
    Com,
    EpisodeValue,
    GoalOffset,
    Relative,
    Task,
    Velocity,
    register_task,
)


class Goals:
    """BiWalk's episode state: goal x positions (voxels) and the index of the current one."""

    def __init__(self, xs: list[int]) -> None:
        self.xs, self.current = xs, 0

    def target(self) -> float:
        """The current goal's x in sim units (the last one once all are reached)."""
        return self.xs[min(self.current, len(self.xs) - 1)] * VOXEL


def draw_goals(rng, lower: int = 20, upper: int = 50, total: int = 100) -> Goals:
    """EvoGym's ``set_random_goals``: goal x drawn uniformly in [lower, upper) voxels from
    x = 35 until the legs between them add up to ``total`` voxels. EvoGym draws from Python's
    global ``random``; here the env's ``np_random`` draws, so a seeded reset is reproducible."""
    position, distance, xs = 35, 0, []
    while distance < total:
        nxt = int(rng.integers(lower, upper))
        distance += abs(position - nxt)
        position = nxt
        xs.append(nxt)
    return Goals(xs)


def biwalk(before, after, goals: Goals):
    """GoalBase.get_reward: the current goal pays the robot's approach to it in x and is
    reached within 2 voxels; then the next goal is evaluated in the same step (its reward
    replaces the reached goal's, EvoGym's quirk); all reached: a bonus of 1 and the end."""
    reward, reached = 0, True
    while reached and goals.current != len(goals.xs):
        x_goal = goals.xs[goals.current]
        dist_init = abs(x_goal * VOXEL - before["robot.x"])
        dist_final = abs(x_goal * VOXEL - after["robot.x"])
        reward = dist_init - dist_final
        reached = dist_final < 2 * VOXEL
        if reached:
            goals.current += 1
    done = goals.current == len(goals.xs)
    if done:
        reward += 1.0
    return reward, done


register_task(
    Task(
        id="BidirectionalWalker-v0",
        summary="walk to a sequence of goals, left and right",
        description="Goals appear one after the other at random x positions to the left and "
        "right of the robot; the reward is the robot's approach to the current goal, which "
        "counts as reached within 0.2; reaching all of them ends the episode with a bonus "
        "of 1. The robot sees the goal's index, its x and its distance.",
        family="multi-goal",
        world="BidirectionalWalker-v0.json",
        robot_at=(33, 1),
        observation=(Velocity(), Relative(), EpisodeValue(0), EpisodeValue(1), GoalOffset(1)),
        measures=(Com(),),
        outcome=biwalk,
        new_episode=draw_goals,
        values=lambda goals: (float(goals.current), goals.target()),
        n_values=2,
        max_episode_steps=1000,
        evogym_class="evogym.envs.multi_goal:BiWalk",
    )
)
