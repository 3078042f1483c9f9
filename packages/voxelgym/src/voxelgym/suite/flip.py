"""Flipping (EvoGym ``envs/flip.py``): Flipper."""

import math

from voxelgym.suite._common import VOXEL
from voxelgym.taskspec import Com, Heading, Orientation, Relative, Task, register_task


class Flips:
    """Flipper's episode state: whole turns counted so far (EvoGym's ``num_flips``)."""

    def __init__(self) -> None:
        self.count = 0


def flipper(before, after, flips):
    """The change of the unwrapped orientation: a wrap from near 2 pi to near 0 (or back)
    counts a whole turn, as EvoGym counts ``num_flips``."""
    ort_1, ort_2 = before["robot.heading"], after["robot.heading"]
    flattened_1 = flips.count * 2 * math.pi + ort_1
    if ort_1 < math.pi / 3 and ort_2 > 5 * math.pi / 3:
        flips.count -= 1
    if ort_1 > 5 * math.pi / 3 and ort_2 < math.pi / 3:
        flips.count += 1
    flattened_2 = flips.count * 2 * math.pi + ort_2
    reward = flattened_2 - flattened_1
    return reward, after["robot.x"] < 1 * VOXEL


register_task(
    Task(
        id="Flipper-v0",
        summary="flip over and over counter-clockwise while moving left",
        description="The reward is the robot's counter-clockwise rotation (whole turns "
        "count, so it pays for flipping over and over); the episode ends if its centre of "
        "mass reaches the left edge (x < 0.1). The robot sees its orientation.",
        family="flip",
        world="Flipper-v0.json",
        robot_at=(60, 1),
        observation=(Orientation(), Relative()),
        measures=(Com(), Heading()),
        outcome=flipper,
        new_episode=lambda rng: Flips(),
        max_episode_steps=600,
        evogym_class="evogym.envs.flip:Flipping",
    )
)
