"""Changing shape (EvoGym ``envs/change_shape.py``): the area and span tasks, on flat
ground, observing only the robot's relative point positions."""

from voxelgym.taskspec import Com, HullArea, Relative, Span, Task, register_task


def change(sign: float, scale: float):
    """``scale`` x the change of the hull area, ``sign`` +1 to grow it, -1 to shrink."""

    def outcome(before, after, episode):
        if sign > 0:
            reward = (after["robot.hull_area"] - before["robot.hull_area"]) * scale
        else:
            reward = (before["robot.hull_area"] - after["robot.hull_area"]) * scale
        return reward, False

    return outcome


def span_change(axis: int):
    """The growth of the robot's span along ``axis`` (0 = x, 1 = y)."""
    label = f"robot.span_{'xy'[axis]}"

    def outcome(before, after, episode):
        return after[label] - before[label], False

    return outcome


def _shape(id, summary, description, measure, outcome, steps, evogym_class):
    return register_task(
        Task(
            id=id,
            summary=summary,
            description=description,
            family="shape",
            world="ShapeChange.json",
            robot_at=(7, 1),
            observation=(Relative(),),
            measures=(Com(), measure),
            outcome=outcome,
            max_episode_steps=steps,
            evogym_class=evogym_class,
        )
    )


_shape(
    "AreaMaximizer-v0",
    "grow the area the body covers",
    "The reward is 10 times the growth of the area of the convex hull of the robot's "
    "points. There is no goal.",
    HullArea(),
    change(+1.0, 10),
    600,
    "evogym.envs.change_shape:MaximizeShape",
)
_shape(
    "AreaMinimizer-v0",
    "shrink the area the body covers",
    "The reward is 10 times the shrinking of the area of the convex hull of the robot's "
    "points. There is no goal.",
    HullArea(),
    change(-1.0, 10),
    600,
    "evogym.envs.change_shape:MinimizeShape",
)
_shape(
    "WingspanMazimizer-v0",
    "spread the body as wide as possible",
    "The reward is the growth of the robot's width (the span of its points in x). There is "
    "no goal. (EvoGym's id is misspelled; WingspanMaximizer-v0 is an alias.)",
    Span(0),
    span_change(0),
    600,
    "evogym.envs.change_shape:MaximizeXShape",
)
_shape(
    "HeightMaximizer-v0",
    "stretch the body as tall as possible",
    "The reward is the growth of the robot's height (the span of its points in y). There "
    "is no goal.",
    Span(1),
    span_change(1),
    500,
    "evogym.envs.change_shape:MaximizeYShape",
)
