"""Pieces shared by the task modules: EvoGym's voxel size and its most common outcomes."""

from __future__ import annotations

import math

from voxelsim.constants import CELL

VOXEL = CELL  # EvoGym's VOXEL_SIZE: goals are written as cells * VOXEL, as EvoGym writes them


def upright(heading: float, margin: float = 0.0) -> bool:
    """False inside EvoGym's fallen-over window ``(pi/2 - margin, 3 pi/2 + margin)``."""
    return not (heading > (math.pi / 2 - margin) and heading < (3 * math.pi / 2 + margin))


def walk_to(goal_x: float, bonus: float = 1.0):
    """Reward the robot's COM x displacement; ``bonus`` and the end once
    its COM x passes ``goal_x`` (EvoGym's walking tasks)."""

    def outcome(before, after, episode):
        reward = after["robot.x"] - before["robot.x"]
        terminated = False
        if after["robot.x"] > goal_x:
            terminated = True
            reward += bonus
        return reward, terminated

    return outcome
