"""Pieces shared by the task modules: EvoGym's voxel size and its most common outcomes."""

from __future__ import annotations

import math

VOXEL = 0.1  # EvoGym's VOXEL_SIZE: goals are written as cells * VOXEL, as EvoGym writes them
PENALTY = 3.0  # an unstable step (EvoGym's "SIMULATION UNSTABLE")

# Measurement layout every task starts with: Com("robot") -> before[0], before[1]; the
# tasks that measure the robot's Heading next read it at HEADING
RX, RY, HEADING = 0, 1, 2


def upright(heading: float, margin: float = 0.0) -> bool:
    """False inside EvoGym's fallen-over window ``(pi/2 - margin, 3 pi/2 + margin)``."""
    return not (heading > (math.pi / 2 - margin) and heading < (3 * math.pi / 2 + margin))


def walk_to(goal_x: float, bonus: float = 1.0):
    """Reward the robot's COM x displacement; -3 if unstable; ``bonus`` and the end once
    its COM x passes ``goal_x`` (EvoGym's walking tasks)."""

    def outcome(before, after, unstable, episode):
        reward = after[RX] - before[RX]
        if unstable:
            reward -= PENALTY
        terminated = False
        if after[RX] > goal_x:
            terminated = True
            reward += bonus
        return reward, terminated

    return outcome
