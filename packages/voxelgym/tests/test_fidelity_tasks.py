"""Every task against EvoGym 2.0.0's own episodes (tests/data/evogym_tasks.npz, recorded by
tests/oracle/make_task_cases.py): observations to float32 precision and returns to 1e-9
(measured: about 1e-12 and below) over the first 100 steps, then returns within what a 1e-9
perturbation of the actions moves EvoGym itself: the largest deviation of our return from
EvoGym's over the episode is at most 10 times the largest deviation of EvoGym's perturbed
run from its own (issue 29).

At reset every entry is compared: the positions are exact there, and the orientation and the
sight's centre of mass are computed in EvoGym's order of operations (physics §6), so the reset
orientation (acos of dot products at their 0.99999 clamp) and a terrain point on a sight
column's edge come out as EvoGym's; Flipper's first reward, a difference of orientations,
agrees to 1e-15. After the first step two things are not compared, by what EvoGym's formulas
do with rounding of positions that agree to 1e-15 but not to the bit: an orientation of an
object that has not turned (rounding noise within 5e-3 of 0 or of 2 pi, on either side), and a
sight column whose edge a terrain point sits on (the robot's COM's last bit decides)."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import voxelgym
from voxelgym.suite.multi_goal import Goals

DATA = Path(__file__).parent / "data" / "evogym_tasks.npz"
EXACT_STEPS = 100  # until here the trajectories agree to rounding
SAFETY = 10.0  # afterwards: 10 x how far EvoGym moves under the 1e-9 perturbation
NOISE = 5e-3  # an orientation this close to 0 (mod 2 pi) is rounding noise


@cache
def oracle() -> dict:
    with np.load(DATA) as f:
        return json.loads(f["data"].tobytes().decode())


def actions(program: int, t: int, n: int) -> np.ndarray:
    """The oracle's triangle waves (integer arithmetic, exactly reproducible)."""
    period, phase = ((20, 3), (12, 5))[program]
    half = period // 2
    k = (t + phase * np.arange(n)) % period
    return 0.6 + np.abs(k - half) / half


def _unturned(theta: float) -> bool:
    return min(theta, 2 * np.pi - theta) < NOISE


def compared(env, step: int) -> np.ndarray:
    """Which observation entries are compared at ``step``: all at reset; afterwards not an
    unturned object's orientation (acos of rounding noise near 1, physics §6) nor a sight
    column whose edge a terrain point sits on within 1e-9 voxels (its inclusion is decided by
    the last bit of the robot's COM, which then differs from EvoGym's by rounding)."""
    spec, sim = env.task, env.simulator
    points = {n: len(sim.positions(0, n)) for n in spec.named_objects()}
    keep, k = [], 0
    for piece in spec.observation:
        if piece.sensitive_to == "turn":
            keep.append(step == 0 or not _unturned(sim.orientation(0, piece.name)))
        elif piece.sensitive_to == "edge":
            c = sim.positions(0, piece.name).mean(axis=0) / 0.1
            terrain = np.concatenate([sim.positions(0, t) for t in piece.terrain]) / 0.1
            for col in range(-piece.reach, piece.reach + 1):
                edges = (c[0] + col - 0.5, c[0] + col + 0.5)
                tie = any(np.isclose(terrain[:, 0], e, rtol=0, atol=1e-9).any() for e in edges)
                tie |= bool(np.isclose(terrain[:, 1], c[1], rtol=0, atol=1e-9).any())
                keep.append(step == 0 or not tie)
        else:
            assert piece.sensitive_to is None, piece
            keep += [True] * piece.size(points)
        k = len(keep)
    assert k == env.observation_space.shape[0]
    return np.array(keep)


def replay(case: dict) -> dict:
    env = gym.make(voxelgym.env_id(case["task"]), body=np.array(case["body"])).unwrapped
    options = {}
    if "layout" in case:
        dx, dy = case["layout"]
        options["layout"] = {"package": (21 + dx, 41 + dy), "peg1": (17 + dx, 39 + dy),
                             "peg2": (19 + dx, 25 + dy)}  # fmt: skip
    if "goals" in case:
        options["episode"] = Goals(list(case["goals"]))
    obs, _ = env.reset(seed=case["seed"], options=options)
    out = {"obs": {0: obs}, "compared": {0: compared(env, 0)}, "rewards": [], "end": None}
    n = env.action_space.shape[0]
    for t in range(len(case["rewards"])):
        obs, r, term, _trunc, _ = env.step(actions(case["program"], t, n))
        out["rewards"].append(r)
        out["obs"][t + 1] = obs
        if t + 1 <= EXACT_STEPS:
            out["compared"][t + 1] = compared(env, t + 1)
        if term:
            out["end"] = t + 1
            break
    return out


def cases_of(task: str) -> list[dict]:
    return [c for c in oracle()["cases"] if c["task"] == task]


def test_the_oracle_covers_every_task():
    recorded = {c["task"] for c in oracle()["cases"]}
    assert recorded | set(oracle()["crashed"]) == set(voxelgym.TASKS)


@pytest.mark.parametrize("task", sorted(voxelgym.TASKS))
def test_task_agrees_with_evogym(task):
    cases = cases_of(task)
    if not cases:
        pytest.skip(f"EvoGym produced no episode of {task}: {oracle()['crashed'].get(task)}")
    for case in cases:
        ours = replay(case)
        label = f"{task} body {case['body']} program {case['program']}"
        for step, theirs in case["obs"].items():
            step = int(step)
            if step > EXACT_STEPS or step not in ours["obs"]:
                continue
            keep = ours["compared"][step]
            np.testing.assert_allclose(
                ours["obs"][step][keep], np.float32(theirs)[keep], rtol=1e-6, atol=1e-6,
                err_msg=f"{label}: observation at step {step}",
            )  # fmt: skip
        R = np.cumsum(case["rewards"])
        R_ours = np.cumsum(ours["rewards"])
        R_moved = np.cumsum(case["perturbed_rewards"])
        k = min(len(R), len(R_ours))
        exact = min(k, EXACT_STEPS)
        np.testing.assert_allclose(R_ours[:exact], R[:exact], rtol=0, atol=1e-9,
                                   err_msg=f"{label}: returns")  # fmt: skip
        m = min(k, len(R_moved))
        if m:
            ours_off = np.abs(R_ours[:m] - R[:m]).max()
            moved_off = np.abs(R_moved[:m] - R[:m]).max()
            assert ours_off <= SAFETY * moved_off + 1e-9, (
                f"{label}: our return is {ours_off:.3g} from EvoGym's, its own perturbed run "
                f"{moved_off:.3g}"
            )
        theirs_end = case["end"]["step"] if case["end"] and case["end"]["terminated"] else None
        if theirs_end is not None and theirs_end <= EXACT_STEPS:
            assert ours["end"] == theirs_end, f"{label}: episode end"
