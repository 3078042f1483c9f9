"""EvoGym-style envs in the co-design loop: EvoGym's tutorial env (``SimpleWalkingEnv``, an
``EvoGymBase`` subclass, written as the tutorial writes it, on ``voxelgym.evogym``) is
co-designed from the command line through the general path, resumed after kill -9 to the
uninterrupted run's exports, and shown as such; a body trains the same alone and in a shard."""

import numpy as np
import pytest
from helpers import TINY, codesign, exports_from, kill_when

TUTORIAL = """
import os

import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import register

from voxelgym.evogym import EvoWorld
from voxelgym.evogym.envs import EvoGymBase

WORLD = os.path.join(os.path.dirname(__import__("voxelgym").__file__), "worlds", "Walker-v0.json")


class SimpleWalkerEnvClass(EvoGymBase):

    def __init__(self, body, connections=None):

        # make world
        self.world = EvoWorld.from_json(WORLD)
        self.world.add_from_array('robot', body, 1, 1, connections=connections)

        # init sim
        EvoGymBase.__init__(self, self.world)

        # set action space and observation space
        num_actuators = self.get_actuator_indices('robot').size
        obs_size = self.reset()[0].size

        self.action_space = spaces.Box(low= 0.6, high=1.6, shape=(num_actuators,), dtype=float)
        self.observation_space = spaces.Box(low=-100.0, high=100.0, shape=(obs_size,), dtype=float)

        # set viewer to track objects
        self.default_viewer.track_objects('robot')

    def step(self, action):

        # collect pre step information
        pos_1 = self.object_pos_at_time(self.get_time(), "robot")

        # step
        done = super().step({'robot': action})

        # collect post step information
        pos_2 = self.object_pos_at_time(self.get_time(), "robot")

        # compute reward
        com_1 = np.mean(pos_1, 1)
        com_2 = np.mean(pos_2, 1)
        reward = (com_2[0] - com_1[0])

        # error check unstable simulation
        if done:
            print("SIMULATION UNSTABLE... TERMINATING")
            reward -= 3.0

        # check termination condition
        if com_2[0] > 28:
            done = True
            reward += 1.0

        # observation
        obs = np.concatenate((
            self.get_vel_com_obs("robot"),
            self.get_relative_pos_obs("robot"),
            ))

        # observation, reward, has simulation met termination conditions, truncated, debugging info
        return obs, reward, done, False, {}

    def reset(self, seed=None, options=None):

        super().reset(seed=seed, options=options)

        # observation
        obs = np.concatenate((
            self.get_vel_com_obs("robot"),
            self.get_relative_pos_obs("robot"),
            ))

        return obs, {}


register(id='SimpleWalkingEnv-v0', entry_point=SimpleWalkerEnvClass, max_episode_steps=30)
"""
RUN = ["--task", "SimpleWalkingEnv-v0", *TINY, "--workers", "2"]


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    root = tmp_path_factory.mktemp("gymenv")
    (root / "simple_env.py").write_text(TUTORIAL)
    (root / "other").mkdir()
    codesign("run", "--task-module", "simple_env.py", *RUN, "--quiet", "--out", "whole", cwd=root)
    return root


def test_the_tutorial_env_is_co_designed_and_shown_as_the_general_path(place):
    shown = codesign("show", str(place / "whole"), cwd=place / "other").stdout
    assert "SimpleWalkingEnv-v0" in shown
    assert "finished" in shown
    assert "general path" in shown
    exported = exports_from(place / "whole", place / "other")
    assert exported["bodies"].count("\n") == 1 + 5
    steps = [line.split(",") for line in exported["steps"].splitlines()[1:]]
    assert steps
    rendered = codesign("render", str(place / "whole"), "--best", "--out", "best.gif",
                   cwd=place / "other")  # fmt: skip
    assert "steps" in rendered.stdout


def test_kill_9_and_resume_equals_the_uninterrupted_run(place):
    args = ["run", "--task-module", "simple_env.py", *RUN, "--log", "plain", "--out",
            "killed"]  # fmt: skip
    kill_when(args, "generation 0:", cwd=place, pause=0.3)
    codesign("resume", str(place / "killed"), "--workers", "1", "--quiet", cwd=place / "other")
    assert exports_from(place / "killed", place) == exports_from(place / "whole", place)


def test_a_body_trains_the_same_alone_and_in_a_shard(place, monkeypatch):
    import sys

    monkeypatch.syspath_prepend(str(place))
    sys.modules.pop("simple_env", None)
    import gymnasium as gym

    from codesign.training import SegmentJob, member_seed, run_segment

    try:
        __import__("simple_env")
        bodies = [np.array([[3, 3, 3], [3, 0, 3], [4, 0, 4]]), np.array([[4, 4, 4], [1, 2, 1],
                  [3, 0, 3]])]  # fmt: skip

        def job(ids):
            return SegmentJob(task="SimpleWalkingEnv-v0", ids=ids,
                              bodies=[bodies[i] for i in ids],
                              seeds=[member_seed(0, "run", i) for i in ids],
                              keys=[f"run-{i}" for i in ids], states=[None] * len(ids),
                              start=-1, target=2, ppo={"eval_interval": 1})  # fmt: skip

        together = run_segment(job([0, 1]))
        for i in (0, 1):
            (alone,) = run_segment(job([i]))
            assert alone["curve"] == together[i]["curve"]
            assert alone["state"] == together[i]["state"]
            assert alone["episode"] == together[i]["episode"]
    finally:
        gym.registry.pop("SimpleWalkingEnv-v0", None)
        sys.modules.pop("simple_env", None)


def test_an_env_without_a_body_or_a_step_limit_is_one_line(tmp_path):
    (tmp_path / "bad_env.py").write_text(
        TUTORIAL.replace("max_episode_steps=30", "max_episode_steps=None")
    )
    done = codesign("run", "--task-module", "bad_env.py", *RUN, "--out", "run", cwd=tmp_path,
               check=False)  # fmt: skip
    assert done.returncode == 1
    assert "without max_episode_steps" in done.stderr.strip().splitlines()[-1]
    assert len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()
    nobody = codesign("run", *RUN[:1], "CartPole-v1", *RUN[2:], "--out", "run", cwd=tmp_path,
                 check=False)  # fmt: skip
    assert nobody.returncode == 1
    assert "unknown task 'CartPole-v1'" in nobody.stderr
