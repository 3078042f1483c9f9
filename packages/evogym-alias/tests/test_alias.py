"""EvoGym 2.0.0 scripts, unchanged, on voxelgym through the ``evogym`` alias."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

# EvoGym's own tutorial shape: a random body, its world, its sim and viewer, then a
# registered env stepped to the end and an env of its own written against EvoGymBase
SCRIPT = textwrap.dedent("""
    import json
    import os
    import random

    import gymnasium as gym
    import numpy as np
    import evogym.envs
    from evogym import EvoSim, EvoViewer, EvoWorld, sample_robot
    from evogym.envs import BenchmarkBase, WalkingFlat
    from evogym.utils import get_full_connectivity

    random.seed(0)
    body, connections = sample_robot((5, 5))
    world = EvoWorld.from_json(os.path.join(BenchmarkBase.DATA_PATH, "Walker-v0.json"))
    world.add_from_array("robot", body, 1, 1, connections=connections)
    sim = EvoSim(world)
    viewer = EvoViewer(sim)
    viewer.track_objects("robot")
    for _ in range(20):
        sim.set_action("robot", np.ones(sim.get_dim_action_space("robot")))
        sim.step()
    image = viewer.render("img")

    env = gym.make("Walker-v0", body=body, render_mode="rgb_array")
    assert type(env.unwrapped) is WalkingFlat
    env.reset(seed=0)
    steps = 0
    while True:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        steps += 1
        if terminated or truncated:
            break
    print(json.dumps({"frame": image.shape, "steps": steps,
                      "connections": get_full_connectivity(body).shape[0]}))
""")


def test_an_evogym_script_runs_unchanged(tmp_path):
    script = tmp_path / "tutorial.py"
    script.write_text(SCRIPT)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=600, cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["frame"] == [600, 1200, 3]  # EvoGym's frame size
    assert result["steps"] == 500  # Walker-v0's registered length
    assert result["connections"] == 2


def test_every_submodule_is_voxelgym_s_own_module():
    import evogym
    import evogym.envs
    import evogym.envs.walk
    import evogym.utils

    import voxelgym.evogym
    import voxelgym.evogym.envs.walk

    assert evogym.envs is voxelgym.evogym.envs
    assert evogym.envs.walk is voxelgym.evogym.envs.walk
    assert evogym.utils is voxelgym.evogym.utils
    assert evogym.EvoSim is voxelgym.evogym.EvoSim
    assert set(evogym.__all__) == set(voxelgym.evogym.__all__)
    assert voxelgym.evogym.envs.__spec__.name == "voxelgym.evogym.envs"  # its own spec kept
    from evogym.envs.walk import WalkingFlat

    assert WalkingFlat.__module__ == "voxelgym.evogym.envs.walk"
    body = np.array([[3, 3], [4, 4]])
    assert evogym.is_connected(body)
    assert evogym.has_actuator(body)


def test_a_module_evogym_lacks_is_the_usual_import_error():
    with pytest.raises(ModuleNotFoundError, match=r"evogym\.simulator_cpp"):
        import evogym.simulator_cpp  # noqa: F401  (EvoGym's C++ module: voxelgym has none)
