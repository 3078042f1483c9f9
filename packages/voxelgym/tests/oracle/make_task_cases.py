"""Record EvoGym 2.0.0's own episodes of every task, for voxelgym's fidelity tests.

Not part of the package or its tests: EvoGym is only an oracle. Run it with the Python of
an EvoGym 2.0.0 install (``../shared/evogym-ref/setup.sh``) from the repository root:

    /tmp/evogym-ref-venv/bin/python packages/voxelgym/tests/oracle/make_task_cases.py \
        packages/voxelgym/tests/data/evogym_tasks.npz

Per task: 3 bodies x 2 action programs, one episode each of up to 300 steps (or to
termination), recorded as the observations at a few steps, every step's reward, where the
episode ended, and the returns of the same episode with the actions moved by 1e-9 (how far
EvoGym itself moves under a perturbation that small: the tolerance once the trajectories
are chaotic). Each task runs in a subprocess, since EvoGym can crash the interpreter (a
segmentation fault in its simulator); a task that crashes is recorded as such with the
initial observation if it got that far. Catcher-v0 and BidirectionalWalker-v0 draw their
layout and goals from Python's ``random``: it is seeded per case, and the drawn layout
(``offsetx``, ``offsety``) and goals are recorded so that the test can set them.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import random
import sys

import numpy as np


def evogym_tasks() -> list[str]:
    """EvoGym's own list of its tasks (the test checks it equals voxelgym's registry)."""
    from evogym.utils import BASELINE_ENV_NAMES

    return list(BASELINE_ENV_NAMES)


BODIES = [
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]],
    [[4, 4, 4, 4, 4], [4, 2, 2, 2, 4], [3, 3, 1, 3, 3], [4, 0, 0, 0, 4], [3, 0, 0, 0, 3]],
    [[0, 0, 2, 0, 0], [1, 3, 3, 3, 1], [2, 4, 0, 4, 2], [3, 3, 0, 3, 3], [4, 0, 0, 0, 4]],
]
STEPS = 300
OBS_AT = (0, 1, 2, 5, 10, 25, 50, 100)
PERTURB = 1e-9


def actions(program: int, t: int, n: int) -> np.ndarray:
    """Triangle waves in [0.6, 1.6] from integer arithmetic only (exactly reproducible):
    program 0 has period 20 and phase 3 per actuator, program 1 period 12 and phase 5."""
    period, phase = ((20, 3), (12, 5))[program]
    half = period // 2
    k = (t + phase * np.arange(n)) % period
    return 0.6 + np.abs(k - half) / half


def perturbation(t: int, n: int) -> np.ndarray:
    return PERTURB * np.where((t + np.arange(n)) % 2 == 0, 1.0, -1.0)


def episode(task: str, body, program: int, seed: int, perturbed: bool, queue=None) -> dict:
    import evogym.envs  # noqa: F401  (registers the tasks)
    import gymnasium as gym

    random.seed(seed)
    env = gym.make(task, body=np.array(body))
    u = env.unwrapped
    random.seed(seed)
    obs, _ = env.reset(seed=seed)
    rec = {"obs": {0: [float(v) for v in obs]}, "rewards": [], "end": None}
    if task == "Catcher-v0":
        rec["layout"] = [int(u.offsetx), int(u.offsety)]
    if task == "BidirectionalWalker-v0":
        rec["goals"] = [int(g.x_goal) for g in u.goals]
    if queue is not None:  # what survives if the simulator crashes in the first step
        queue.put(("start", {"obs": {0: rec["obs"][0]}}))
    n = env.action_space.shape[0]
    for t in range(STEPS):
        a = actions(program, t, n) + (perturbation(t, n) if perturbed else 0.0)
        obs, r, term, trunc, _ = env.step(a)
        rec["rewards"].append(float(r))
        if t + 1 in OBS_AT:
            rec["obs"][t + 1] = [float(v) for v in obs]
        if term or trunc:
            rec["end"] = {"step": t + 1, "terminated": bool(term), "truncated": bool(trunc)}
            break
    return rec


def task_cases(task: str, queue) -> None:
    out = []
    for b, body in enumerate(BODIES):
        for program in (0, 1):
            seed = 100 * b + program
            case = {"task": task, "body": body, "program": program, "seed": seed}
            case.update(episode(task, body, program, seed, perturbed=False, queue=queue))
            case["perturbed_rewards"] = episode(task, body, program, seed, True)["rewards"]
            out.append(case)
            queue.put(("case", case))
    queue.put(("done", task))


def run_task(task: str) -> tuple[list[dict], str | None]:
    """The task's cases from a subprocess; if it dies, what it reported before (the start
    of the episode it was in) and its exit code."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=task_cases, args=(task, queue))
    proc.start()
    cases, started = [], None
    while True:
        try:
            kind, payload = queue.get(timeout=5)
        except Exception:
            if proc.is_alive():
                continue
            break
        if kind == "done":
            break
        if kind == "start":
            started = payload
        else:
            cases.append(payload)
            started = None
    proc.join(timeout=60)
    crashed = None if proc.exitcode == 0 else f"exit code {proc.exitcode}"
    if crashed and started is not None:
        b, program = divmod(len(cases), 2)
        cases.append({"task": task, "body": BODIES[b], "program": program,
                      "seed": 100 * b + program, "obs": started["obs"], "rewards": [],
                      "perturbed_rewards": [], "end": None, "partial": True})  # fmt: skip
    return cases, crashed


def main() -> None:
    out_path = sys.argv[1]
    only = sys.argv[2:] or evogym_tasks()
    result = {"cases": [], "crashed": {}, "obs_at": list(OBS_AT), "steps": STEPS,
              "perturbation": PERTURB}  # fmt: skip
    for task in only:
        cases, crashed = run_task(task)
        result["cases"] += cases
        if crashed:
            result["crashed"][task] = crashed
        print(f"{task}: {len(cases)} cases{', CRASHED ' + crashed if crashed else ''}",
              file=sys.stderr, flush=True)  # fmt: skip
    text = json.dumps(result)
    np.savez_compressed(out_path, data=np.frombuffer(text.encode(), dtype=np.uint8))


if __name__ == "__main__":
    main()
