"""Rendering: frames show the voxels, follow the robot, and episodes save as GIF."""

import gymnasium as gym
import numpy as np
from PIL import Image

import voxelgym
from voxelgym.render import COLORS

BODY = np.array([[3, 3, 3], [4, 2, 4], [1, 0, 1]])


def count(frame, color):
    return int((frame == np.array(color)).all(axis=-1).sum())


def test_frame_shows_robot_box_and_ground():
    env = gym.make("voxelgym/Carrier-v0", body=BODY, render_mode="rgb_array")
    env.reset()
    frame = env.render()
    assert frame.shape == (320, 640, 3)
    assert frame.dtype == np.uint8
    assert count(frame, COLORS[3]) > 500  # H actuators
    assert count(frame, COLORS[4]) > 300  # V actuators
    assert count(frame, voxelgym.render.BOX_COLOR) > 1000  # the package
    assert count(frame, COLORS[5]) > 5000  # the ground row
    # the ground is below the robot: fixed colour only in the lower part of the frame
    rows = np.flatnonzero((frame == np.array(COLORS[5])).all(axis=-1).any(axis=1))
    assert rows.min() > 320 // 2


def robot_column(frame):
    mask = np.zeros(frame.shape[:2], dtype=bool)
    for m in (1, 2, 3, 4):
        mask |= (frame == np.array(COLORS[m])).all(axis=-1)
    mask[frame.shape[0] * 3 // 4 :] = False  # ignore the terrain rows
    return np.flatnonzero(mask.any(axis=0)).mean()


def test_camera_follows_the_robot():
    env = gym.make("voxelgym/Walker-v0", body=BODY, render_mode="rgb_array").unwrapped
    env.reset()
    start_x = env.sim.com(0, "robot")[0]
    assert abs(robot_column(env.render()) - 320) < 40
    for t in range(200):
        env.step(1 + 0.5 * np.sin(0.2 * t + np.arange(env.n_actuators)))
    assert abs(env.sim.com(0, "robot")[0] - start_x) > 0.05  # it moved in the world...
    assert abs(robot_column(env.render()) - 320) < 40  # ...and stays in the middle of the view


def test_save_gif(tmp_path):
    env = gym.make("voxelgym/Walker-v0", body=BODY, render_mode="rgb_array")
    env.reset()
    frames = [env.render()]
    for _ in range(5):
        env.step(env.action_space.sample())
        frames.append(env.render())
    path = voxelgym.save_animation(frames, tmp_path / "walker.gif")
    with Image.open(path) as gif:
        assert gif.n_frames == 6
        assert gif.size == (640, 320)
