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


def _start(profile: bool) -> subprocess.Popen:
    env = dict(os.environ, VOXELSIM_PROFILE="1" if profile else "0")
    code = RUN.format(steps=STEPS, worlds=WORLDS)
    return subprocess.Popen(
        [sys.executable, "-c", code, json.dumps(BODY.tolist())],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _result(proc: subprocess.Popen) -> dict:
    out, err = proc.communicate()
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


# The profiling build is never cached, so its run compiles every kernel (about two minutes).
# conftest.py starts it when this test is collected, and it compiles on the second core while
# the other tests run; the normal build runs inside the test, from the cache they filled.
_early: list[subprocess.Popen] = []


def start_profiling_run() -> None:
    """Start the profiling build's run now (conftest.py, at the end of collection)."""
    if not _early:
        _early.append(_start(True))


def stop_profiling_run() -> None:
    """Kill the early run if the session ends without the test collecting it."""
    for proc in _early:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def test_profiling_build_times_every_phase_and_changes_no_number() -> None:
    start_profiling_run()  # no-op when conftest.py started it
    normal, timed = _result(_start(False)), _result(_early[0])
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
