"""The profiling build (VOXELSIM_PROFILE=1): same physics, every phase timed."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

import voxelsim as vs
from voxelsim._pack import PHASES

BODY = np.array([[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4]])
STEPS = 6
WORLDS = 5  # a lane group of four (voxelsim._lanes) and one world stepped alone

RUN = r"""
import json, sys
import numpy as np
import voxelsim as vs
body = np.array(json.loads(sys.argv[1]))
sim = vs.Simulator([vs.worlds.TASK_WORLDS["Carrier-v0"](body)] * {worlds})
acts = np.random.default_rng(3).uniform(0.6, 1.6, ({steps}, {worlds}, sim.max_actuators))
for a in acts:
    sim.step(a)
pos, vel = sim.snapshot()
print(json.dumps({{"pos": pos.tolist(), "vel": vel.tolist(),
                   "prof": sim._state.prof.tolist()}}))
"""


def _run(profile: bool) -> dict:
    env = dict(os.environ, VOXELSIM_PROFILE="1" if profile else "0")
    code = RUN.format(steps=STEPS, worlds=WORLDS)
    out = subprocess.run(
        [sys.executable, "-c", code, json.dumps(BODY.tolist())],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_profiling_build_times_every_phase_and_changes_no_number() -> None:
    normal, timed = _run(False), _run(True)
    # positions are printed with repr precision by json: equal floats give equal text
    assert timed["pos"] == normal["pos"]
    assert timed["vel"] == normal["vel"]
    assert np.all(np.array(normal["prof"]) == 0)
    prof = np.array(timed["prof"])
    assert prof.shape == (WORLDS, len(PHASES))
    assert np.all(prof > 0), dict(zip(PHASES, prof.min(axis=0), strict=True))


def test_normal_build_leaves_the_profile_untouched() -> None:
    sim = vs.Simulator([vs.worlds.TASK_WORLDS["Walker-v0"](BODY)])
    for _ in range(3):
        sim.step(np.ones((1, sim.max_actuators)))
    assert not sim._state.prof.any()
