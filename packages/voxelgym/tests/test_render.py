"""Rendering: frames show the voxels, follow the robot, and episodes save as GIF."""

import gymnasium as gym
import numpy as np
import pytest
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
    start_x = env.simulator.com(0, "robot")[0]
    assert abs(robot_column(env.render()) - 320) < 40
    for t in range(200):
        env.step(1 + 0.5 * np.sin(0.2 * t + np.arange(env.n_actuators)))
    assert abs(env.simulator.com(0, "robot")[0] - start_x) > 0.05  # it moved in the world...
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


def test_evogym_s_plain_ids_render_evogym_s_1200_by_600_frames_of_the_same_view():
    import voxelgym.evogym.envs  # noqa: F401  (EvoGym's plain ids)

    body = np.full((5, 5), 3)
    plain = gym.make("Walker-v0", body=body, render_mode="rgb_array")
    ours = gym.make("voxelgym/Walker-v0", body=body, render_mode="rgb_array")
    plain.reset(seed=0)
    ours.reset(seed=0)
    big, small = plain.render(), ours.render()
    assert big.shape == (600, 1200, 3)
    assert small.shape == (320, 640, 3)
    # one view at two resolutions: the big frame scaled down is the small one, nearly
    shrunk = np.asarray(Image.fromarray(big).resize((640, 320), Image.BILINEAR), dtype=float)
    assert np.mean(np.abs(shrunk - small)) < 12.0
    sized = gym.make("voxelgym/Walker-v0", body=body, render_mode="rgb_array",
                     resolution=(300, 300))  # fmt: skip
    sized.reset(seed=0)
    assert sized.render().shape == (300, 300, 3)


def test_evogym_s_render_options_are_taken_and_unknown_ones_refused():
    import voxelgym.evogym.envs  # noqa: F401

    body = np.full((5, 5), 3)

    def frame(**options):
        env = gym.make("Walker-v0", body=body, render_mode="rgb_array", render_options=options)
        env.reset(seed=0)
        return env.render()

    plain = frame()
    assert (frame(hide_voxels=True) == 255).all()  # the white background alone
    no_edges = frame(hide_edges=True)
    assert no_edges.shape == plain.shape
    dark = (plain.sum(axis=2) < 100).sum()  # the cells' outlines are near-black
    assert (no_edges.sum(axis=2) < 100).sum() < dark / 4
    for flag in ("verbose", "hide_grid", "hide_background"):  # nothing of theirs is drawn
        assert np.array_equal(frame(**{flag: True}), plain), flag
    with pytest.raises(ValueError, match=r"unknown render option\(s\) \['shadows'\]; known: "):
        gym.make("Walker-v0", body=body, render_options={"shadows": True})
    with pytest.raises(ValueError, match="resolution must be"):
        gym.make("voxelgym/Walker-v0", body=body, resolution=(0, 10))
