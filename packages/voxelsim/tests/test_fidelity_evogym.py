"""Agreement with Evolution Gym 2.0.0 itself (physics §12 and our own oracle runs).

``data/evogym_cases.json`` holds trajectories measured on EvoGym 2.0.0 through its public API
(see the file's "source" and ``oracle/make_evogym_cases.py``): 7 bodies x 4 task worlds x
neutral and sine actions, robot COM after 1, 10, 100 (and 500) steps and where the episode
ended. The issue's bar is 1e-6 after 10 steps and 1e-3 after 100; the engine follows EvoGym's
operation order and measures ~1e-15, so 1e-9 is asserted to catch rule errors that a 1e-6
check would hide. After 500 steps EvoGym's own trajectories are chaotic (physics §11) and only the
instability step is compared.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import voxelsim as vs

DATA = json.loads((Path(__file__).parent / "data" / "evogym_cases.json").read_text())
BODIES = {k: np.array(v) for k, v in DATA["bodies"].items()}
CASES = DATA["cases"]

# physics §12 table: robot COM after 100 steps (6 decimals) for bodies A and B
SPEC_TABLE = {
    ("A", "Walker-v0", "neutral"): (0.359718, 0.348005),
    ("A", "Walker-v0", "sine"): (0.114963, 0.351119),
    ("A", "BridgeWalker-v0", "neutral"): (0.448010, 0.742794),
    ("A", "BridgeWalker-v0", "sine"): (0.301386, 0.754498),
    ("A", "Carrier-v0", "neutral"): (0.353813, 0.346860),
    ("A", "Carrier-v0", "sine"): (0.220069, 0.349182),
    ("A", "Pusher-v0", "neutral"): (0.359718, 0.348005),
    ("A", "Pusher-v0", "sine"): (0.114963, 0.351119),
    ("B", "Walker-v0", "neutral"): (0.359117, 0.359346),
    ("B", "Walker-v0", "sine"): (0.294169, 0.367360),
    ("B", "BridgeWalker-v0", "neutral"): (0.524297, 0.747449),
    ("B", "BridgeWalker-v0", "sine"): (0.565329, 0.741377),
    ("B", "Carrier-v0", "neutral"): (0.356184, 0.356693),
    ("B", "Carrier-v0", "sine"): (0.345094, 0.364780),
    ("B", "Pusher-v0", "neutral"): (0.359117, 0.359346),
    ("B", "Pusher-v0", "sine"): (0.294169, 0.367360),
}


def action(mode, t, n):
    return np.ones(n) if mode == "neutral" else 1 + 0.5 * np.sin(0.2 * t + np.arange(n))


def run_all(cases, steps):
    """Step all cases as one batch; return per-case COM at checkpoints and end step."""
    sim = vs.Simulator([vs.worlds.TASK_WORLDS[c["task"]](BODIES[c["body"]]) for c in cases])
    n = sim.n_actuators
    coms = {k: np.full((len(cases), 2), np.nan) for k in ("t1", "t10", "t100", "t500")}
    ended = np.zeros(len(cases), dtype=np.int64)
    alive = np.ones(len(cases), dtype=bool)
    acts = np.zeros((len(cases), sim.max_actuators))
    for t in range(steps):
        for i, c in enumerate(cases):
            acts[i, : n[i]] = action(c["mode"], t, n[i])
        unstable = sim.step(acts, active=alive)
        ended[unstable] = t + 1
        alive &= ~unstable
        if f"t{t + 1}" in coms:
            for i in range(len(cases)):
                coms[f"t{t + 1}"][i] = sim.com(i, "robot")
    return coms, ended


@pytest.fixture(scope="module")
def runs():
    return run_all(CASES, 100)


@pytest.mark.parametrize("checkpoint", ["t1", "t10", "t100"])
def test_robot_com_matches_evogym(runs, checkpoint):
    coms, _ = runs
    ref = np.array([c[checkpoint]["com"] for c in CASES])
    err = np.abs(coms[checkpoint] - ref).max(axis=1)
    worst = int(np.argmax(err))
    assert err.max() < 1e-9, f"{CASES[worst]['body']} {CASES[worst]['task']}: {err.max():.2e}"


def test_spec_table(runs):
    coms, _ = runs
    for i, c in enumerate(CASES):
        key = (c["body"], c["task"], c["mode"])
        if key in SPEC_TABLE:
            np.testing.assert_allclose(coms["t100"][i], SPEC_TABLE[key], atol=5e-7)


def test_instability_ends_the_episode_at_the_same_step():
    cases = [c for c in CASES if c["body"] == "B" and c["mode"] == "sine"]
    _, ended = run_all(cases, 310)
    for c, e in zip(cases, ended, strict=True):
        expected = c["end"]["t"] if c["end"]["terminated"] else 0
        assert e == expected, (c["task"], e, expected)  # Walker/Pusher: 303 (physics §12)
