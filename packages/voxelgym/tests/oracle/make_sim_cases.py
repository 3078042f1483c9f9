"""Record EvoGym 2.0.0's orientations to the bit and its ``revert``, for voxelgym's tests.

Not part of the package or its tests: run it with the Python of an EvoGym 2.0.0 install
(``../shared/evogym-ref/setup.sh``) from the repository root:

    /tmp/evogym-ref-venv/bin/python packages/voxelgym/tests/oracle/make_sim_cases.py \
        packages/voxelgym/tests/data/evogym_sim.json

Records, as hexadecimal floats: the reset orientation of sampled bodies of several shapes on
Walker-v0's world (``EvoSim.object_orientation_at_time(0, "robot")``), and for a few of them
the C++ engine's own point positions (``Sim.object_pos_at_time``, before ``EvoSim`` divides
them by the voxel size) at reset and after 100 steps of triangle-wave actions, with the
orientation EvoGym computes from them; and ``revert``: bodies stepped 60 times, reverted
to a time, stepped on with the same actions, their positions and velocities at step 60 then
(EvoGym's revert sets each point's finite-difference velocity to its RK4 velocity, so the
second pass may differ from the first where contacts read it).
"""

from __future__ import annotations

import json
import os
import random
import sys

import numpy as np
from evogym import EvoSim, EvoWorld, sample_robot
from evogym.envs import BenchmarkBase
from evogym.simulator_cpp import Sim

RESET_CASES = 60
TURNED_CASES = 8
STEPS = 100


def actions(t: int, n: int) -> np.ndarray:
    k = (t + 3 * np.arange(n)) % 20
    return 0.6 + np.abs(k - 10) / 10


def hexes(values) -> list:
    return [float(v).hex() for v in np.ravel(values)]


def main(out_path: str) -> None:
    resets, turned = [], []
    for seed in range(RESET_CASES):
        random.seed(seed)
        shape = (5, 5) if seed % 3 else (2 + seed % 5, 3 + seed % 4)
        body, connections = sample_robot(shape)
        world = EvoWorld.from_json(os.path.join(BenchmarkBase.DATA_PATH, "Walker-v0.json"))
        world.add_from_array("robot", body, 1, 1, connections=connections)
        sim = EvoSim(world)
        sim.reset()
        resets.append(
            {
                "body": body.astype(int).tolist(),
                "connections": np.asarray(connections).astype(int).tolist(),
                "orientation": float(sim.object_orientation_at_time(0, "robot")).hex(),
            }
        )
        if seed < TURNED_CASES:
            start = Sim.object_pos_at_time(sim, 0, "robot")
            n = sim.get_dim_action_space("robot")
            for t in range(STEPS):
                sim.set_action("robot", actions(t, n))
                sim.step()
            now = Sim.object_pos_at_time(sim, sim.get_time(), "robot")
            turned.append(
                {
                    "initial": hexes(start.T),
                    "points": hexes(now.T),
                    "orientation": float(
                        sim.object_orientation_at_time(sim.get_time(), "robot")
                    ).hex(),
                }
            )
    reverts = []
    bodies = [np.array([[3, 3, 3], [4, 1, 4], [3, 0, 3]]), np.array([[4, 4, 4], [3, 2, 3]])]
    for body in bodies:
        for back_to in (15, 30):
            world = EvoWorld.from_json(os.path.join(BenchmarkBase.DATA_PATH, "Walker-v0.json"))
            world.add_from_array("robot", body, 1, 1)
            sim = EvoSim(world)
            n = sim.get_dim_action_space("robot")
            acts = np.random.default_rng(0).uniform(0.6, 1.6, (60, n))
            for t in range(60):
                sim.set_action("robot", acts[t])
                sim.step()
            first = sim.pos_at_time(60).copy()
            sim.revert(back_to)
            for t in range(back_to, 60):
                sim.set_action("robot", acts[t])
                sim.step()
            reverts.append(
                {
                    "body": body.tolist(),
                    "back_to": back_to,
                    "actions": acts.tolist(),
                    "pos": sim.pos_at_time(60).tolist(),
                    "vel": sim.vel_at_time(60).tolist(),
                    "first_pass_moved": float(np.abs(sim.pos_at_time(60) - first).max()),
                }
            )
    with open(out_path, "w") as f:
        json.dump(
            {
                "evogym": "2.0.0",
                "reset": resets,
                "turned": turned,
                "revert": reverts,
                "env_methods": env_methods(),
            },
            f,
        )


def env_methods() -> list:
    """EvoGymBase's methods on a registered env's ``unwrapped``, at reset and after 20 steps
    of triangle-wave actions (BenchmarkBase's units)."""
    import evogym.envs  # noqa: F401  (registers the tasks)
    import gymnasium as gym

    out = []
    body = np.array([[3, 3, 3, 3, 3], [3, 4, 4, 4, 3], [3, 4, 0, 4, 3]])
    for task in ("BridgeWalker-v0", "Carrier-v0"):
        env = gym.make(task, body=body).unwrapped
        env.reset(seed=0)
        record = {
            "task": task,
            "body": body.tolist(),
            "indices": env.get_actuator_indices("robot").tolist(),
            "dims": int(env.get_dim_action_space("robot")),
            "at": {},
        }
        n = env.action_space.shape[0]
        for t in range(21):
            if t in (0, 20):
                record["at"][str(t)] = {
                    "time": int(env.get_time()),
                    "sim_time": int(env.sim.get_time()),
                    "robot_pos": env.object_pos_at_time(env.get_time(), "robot").tolist(),
                    "vel_com": env.get_vel_com_obs("robot").tolist(),
                    "pos_com": env.get_pos_com_obs("robot").tolist(),
                    "ort": env.get_ort_obs("robot").tolist(),
                    "relative": env.get_relative_pos_obs("robot").tolist(),
                }
            if t < 20:
                env.step(actions(t, n))
        out.append(record)
    return out


if __name__ == "__main__":
    main(sys.argv[1])
