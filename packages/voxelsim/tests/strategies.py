"""Hypothesis strategies and small worlds shared by the voxelsim tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

import voxelsim as vs
from voxelsim import constants as K

WEIGHTS = np.array([3, 1, 1, 1, 1]) / 7  # EvoGym's sampling weights (physics §8.1)


def random_body(seed: int, shape=(5, 5)) -> np.ndarray:
    """A connected body with an actuator, drawn with EvoGym's material weights."""
    rng = np.random.default_rng(seed)
    while True:
        grid = rng.choice(5, size=shape, p=WEIGHTS)
        if vs.is_connected(grid) and np.isin(grid, (K.H_ACT, K.V_ACT)).any():
            return grid


def small_world(kind: str, body: np.ndarray) -> list[vs.WorldObject]:
    """Small worlds that exercise every mechanism but are cheap for the reference stepper."""
    h, w = body.shape
    robot = vs.WorldObject("robot", body, 1, 1)
    ground = vs.WorldObject("ground", np.full((1, w + 4), K.FIXED), 0, 0)
    if kind == "flat":
        return [robot, ground]
    if kind == "box":  # a soft box resting on (or falling onto) the robot
        return [robot, ground, vs.WorldObject("package", np.full((2, 2), K.SOFT), 2, 1 + h)]
    if kind == "drop":  # falls onto the ground from one cell up, then bounces
        return [vs.WorldObject("robot", body, 1, 2), ground]
    if kind == "bridge":  # a soft span clamped by fixed pillars, with fixed anchors
        span = np.zeros((3, w + 4), dtype=np.int64)
        span[2, :] = K.FIXED
        span[0, :] = K.SOFT
        span[:, [0, w + 3]] = K.FIXED
        return [vs.WorldObject("robot", body, 2, 3), vs.WorldObject("terrain", span, 0, 0)]
    if kind == "plane":  # walks off the terrain onto the y < 0 plane
        return [vs.WorldObject("robot", body, 0, 1), vs.WorldObject("ground", [[K.FIXED]], 0, 0)]
    raise ValueError(kind)


KINDS = ("flat", "box", "drop", "bridge", "plane")
seeds = st.integers(0, 2**31 - 1)
shapes = st.tuples(st.integers(1, 4), st.integers(2, 4))


def actions(seed: int, steps: int, n: int, lo: float = 0.5, hi: float = 1.7) -> np.ndarray:
    """Uniform actions (partly outside the clip range on purpose), shape (steps, n)."""
    return np.random.default_rng(seed).uniform(lo, hi, (steps, n))
