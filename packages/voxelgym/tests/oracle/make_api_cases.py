"""Record EvoGym 2.0.0's answers through its public Python API, for voxelgym.evogym's tests.

Not part of the package or its tests: run it with the Python of an EvoGym 2.0.0 install
(``../shared/evogym-ref/setup.sh``) from the repository root:

    /tmp/evogym-ref-venv/bin/python packages/voxelgym/tests/oracle/make_api_cases.py \
        packages/voxelgym/tests/data/evogym_api.json

Records: ``sample_robot`` under seeded ``random`` (default and custom distributions), the
``utils`` checks on many grids, ``EvoWorld.from_json`` layouts of shipped worlds, and
``EvoSim`` runs (positions, velocities, orientations, actuator indices) on three worlds.
"""

from __future__ import annotations

import json
import random
import sys

import numpy as np
from evogym import (
    EvoSim,
    EvoWorld,
    get_full_connectivity,
    has_actuator,
    hashable,
    is_connected,
    sample_robot,
)
from evogym.envs import BenchmarkBase

DATA = BenchmarkBase.DATA_PATH
SIM_STEPS = 100
SIM_AT = (0, 1, 10, 50, 100)


def actions(t: int, n: int) -> np.ndarray:
    k = (t + 3 * np.arange(n)) % 20
    return 0.6 + np.abs(k - 10) / 10


def pairs(conn: np.ndarray) -> list:
    return sorted(sorted(int(v) for v in p) for p in np.asarray(conn).T.tolist())


def utils_cases() -> dict:
    out = {"sample": [], "grids": []}
    for seed in range(20):
        random.seed(seed)
        body, conn = sample_robot((5, 5))
        out["sample"].append(
            {
                "seed": seed,
                "pd": None,
                "body": body.tolist(),
                "connections": np.asarray(conn).tolist(),
            }
        )
    for seed in range(5):
        random.seed(seed)
        pd = np.array([0.2, 0.1, 0.1, 0.3, 0.3])
        body, conn = sample_robot((4, 6), pd)
        out["sample"].append(
            {
                "seed": seed,
                "pd": pd.tolist(),
                "shape": [4, 6],
                "body": body.tolist(),
                "connections": np.asarray(conn).tolist(),
            }
        )
    rng = np.random.default_rng(0)
    for _ in range(60):
        shape = tuple(int(v) for v in rng.integers(1, 6, 2))
        grid = rng.integers(0, 5, shape) * (rng.random(shape) < 0.7)
        out["grids"].append(
            {
                "grid": grid.tolist(),
                "connected": bool(is_connected(grid)),
                "actuator": bool(has_actuator(grid)),
                "hash": hashable(grid),
                "full": np.asarray(get_full_connectivity(grid)).tolist(),
            }
        )
    return out


def world_cases() -> list:
    out = []
    for name in (
        "Walker-v0",
        "BridgeWalker-v0",
        "Carrier-v1",
        "PlatformJumper-v0",
        "Lifter-v0",
        "BeamSlider-v0",
    ):
        world = EvoWorld.from_json(f"{DATA}/{name}.json")
        objects = {}
        for obj_name, obj in world.objects.items():
            objects[obj_name] = {
                "pos": list(obj.get_pos()),
                "size": [obj.grid_size.x, obj.grid_size.y],
                "structure": obj.get_structure().tolist(),
                "pairs": pairs(obj.get_connections()),
            }
        out.append(
            {
                "file": f"{name}.json",
                "size": [world.grid_size.x, world.grid_size.y],
                "grid_sum": int(world.grid.sum()),
                "objects": objects,
            }
        )
    return out


def sim_cases() -> list:
    random.seed(3)
    body_a, conn_a = sample_robot((5, 5))
    random.seed(4)
    body_b, _ = sample_robot((4, 4))
    worlds = []
    w = EvoWorld.from_json(f"{DATA}/Walker-v0.json")
    w.add_from_array("robot", body_a, 1, 1, connections=conn_a)
    worlds.append(("walker", w, {"robot": body_a.tolist()}))
    w = EvoWorld.from_json(f"{DATA}/Carrier-v0.json")
    w.add_from_array("robot", body_a, 1, 1)
    worlds.append(("carrier", w, {"robot": body_a.tolist()}))
    w = EvoWorld.from_json(f"{DATA}/Walker-v0.json")
    w.add_from_array("left", body_a, 2, 1)
    w.add_from_array("right", body_b, 12, 1)
    worlds.append(("two-robots", w, {"left": body_a.tolist(), "right": body_b.tolist()}))
    out = []
    for label, world, robots in worlds:
        sim = EvoSim(world)
        rec = {
            "label": label,
            "robots": robots,
            "unstable": [],
            "at": {},
            "indices": {},
            "dims": {},
        }
        for r in robots:
            rec["indices"][r] = sim.get_actuator_indices(r).tolist()
            rec["dims"][r] = int(sim.get_dim_action_space(r))
        for t in range(SIM_STEPS + 1):
            if t in SIM_AT:
                rec["at"][t] = {
                    "time": int(sim.get_time()),
                    "pos": sim.pos_at_time(sim.get_time()).tolist(),
                    "vel": sim.vel_at_time(sim.get_time()).tolist(),
                    "orientation": {
                        r: float(sim.object_orientation_at_time(sim.get_time(), r)) for r in robots
                    },
                }
            if t == SIM_STEPS:
                break
            for r in robots:
                sim.set_action(r, actions(t, sim.get_dim_action_space(r)))
            rec["unstable"].append(bool(sim.step()))
        sim.reset()
        rec["time_after_reset"] = int(sim.get_time())
        out.append(rec)
    return out


def main() -> None:
    result = {
        "utils": utils_cases(),
        "worlds": world_cases(),
        "sims": sim_cases(),
        "sim_at": list(SIM_AT),
    }
    with open(sys.argv[1], "w") as f:
        json.dump(result, f)
    print(f"wrote {sys.argv[1]}")


if __name__ == "__main__":
    main()
