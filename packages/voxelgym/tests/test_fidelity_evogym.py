"""Returns and observations through gymnasium.make agree with EvoGym 2.0.0 itself.

``data/evogym_returns.json`` was measured on EvoGym 2.0.0 (see its "source" field): 7 bodies x
4 tasks x neutral and sine actions. The issue's bar is 1e-6 after 10 steps and 1e-3 after 100;
we measure ~1e-13 and assert 1e-9 so that a wrong rule cannot hide under the bar.
"""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import voxelgym

DATA = json.loads((Path(__file__).parent / "data" / "evogym_returns.json").read_text())
BODIES = {k: np.array(v) for k, v in DATA["bodies"].items()}
IDS = [f"{c['body']}-{c['task']}-{c['mode']}" for c in DATA["cases"]]


@pytest.mark.parametrize("case", DATA["cases"], ids=IDS)
def test_returns_and_observations_match_evogym(case):
    env = gym.make(voxelgym.env_id(case["task"]), body=BODIES[case["body"]])
    obs, _ = env.reset(seed=0)
    assert obs.shape == (case["obs_dim"],)
    n = env.action_space.shape[0]
    total = 0.0
    for t in range(100):
        a = np.ones(n) if case["mode"] == "neutral" else 1 + 0.5 * np.sin(0.2 * t + np.arange(n))
        obs, r, terminated, truncated, _ = env.step(a)  # float64 actions, passed unrounded
        total += r
        if t + 1 in (1, 10, 100):
            assert total == pytest.approx(case[f"t{t + 1}"]["R"], abs=1e-9)
        if t + 1 == 10:
            np.testing.assert_allclose(obs, case["t10"]["obs"], atol=1e-6)
        assert not terminated
        assert not truncated
