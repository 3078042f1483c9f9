"""The general path's cost: PPO body-iterations per second of an EvoGym-style env (single
envs stepped one by one in Python, each body in a trainer of its own) against voxelgym's
batched engine on the same physics (Walker-v0's world and observation), in alternating
rounds on one worker thread, as a study's worker trains.

    python benchmarks/general_path.py [--bodies 8] [--iterations 3] [--rounds 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ENV = """
import numpy as np
import voxelgym
from gymnasium.envs.registration import register
from voxelgym.evogym.envs import EvoGymBase
from voxelgym.evogym import EvoWorld
from gymnasium import spaces
import os
WORLD = os.path.join(os.path.dirname(voxelgym.__file__), "worlds", "Walker-v0.json")

class Walk(EvoGymBase):
    def __init__(self, body, connections=None):
        world = EvoWorld.from_json(WORLD)
        world.add_from_array("robot", body, 1, 1, connections=connections)
        EvoGymBase.__init__(self, world)
        n = self.get_actuator_indices("robot").size
        self.action_space = spaces.Box(0.6, 1.6, (n,), dtype=float)
        size = self.reset()[0].size
        self.observation_space = spaces.Box(-100.0, 100.0, (size,), dtype=float)

    def step(self, action):
        before = np.mean(self.object_pos_at_time(self.get_time(), "robot"), 1)
        done = super().step({"robot": action})
        after = np.mean(self.object_pos_at_time(self.get_time(), "robot"), 1)
        obs = np.concatenate((self.get_vel_com_obs("robot"), self.get_relative_pos_obs("robot")))
        return obs, after[0] - before[0] - (3.0 if done else 0.0), done, False, {}

    def reset(self, seed=None, options=None):
        super().reset(seed=seed, options=options)
        return np.concatenate((self.get_vel_com_obs("robot"),
                               self.get_relative_pos_obs("robot"))), {}

register(id="BenchWalk-v0", entry_point=Walk, max_episode_steps=500)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bodies", type=int, default=8)
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    if args.iterations < 2:
        parser.error("--iterations must be at least 2 (the first one is not timed)")
    folder = Path(tempfile.mkdtemp())
    (folder / "bench_walk.py").write_text(ENV)
    sys.path.insert(0, str(folder))
    __import__("bench_walk")
    import morph_evolve as me
    from codesign.training import SegmentJob, member_seed, run_segment

    rng = np.random.default_rng(0)
    bodies = [me.sample_body((5, 5), rng) for _ in range(args.bodies)]

    def job(task: str) -> SegmentJob:
        n = len(bodies)
        return SegmentJob(task=task, ids=list(range(n)), bodies=bodies,
                          seeds=[member_seed(0, "run", k) for k in range(n)],
                          keys=[f"run-{k}" for k in range(n)], states=[None] * n, start=-1,
                          target=args.iterations - 1, ppo={"eval_interval": 10**9})  # fmt: skip

    def rate(task: str) -> float:
        start = time.perf_counter()
        marks = []
        run_segment(job(task), lambda done: marks.append(time.perf_counter()))
        # body-iterations per second of training (the evaluation episode excluded)
        return args.bodies * (args.iterations - 1) / (marks[-1] - marks[0]) if len(marks) > 1 \
            else args.bodies * args.iterations / (time.perf_counter() - start)  # fmt: skip

    rate("Walker-v0"), rate("BenchWalk-v0")  # compile and warm up both
    batched, general = [], []
    for _ in range(args.rounds):
        batched.append(rate("Walker-v0"))
        general.append(rate("BenchWalk-v0"))
    b, g = statistics.median(batched), statistics.median(general)
    print(f"{args.bodies} bodies, {args.iterations} PPO iterations, {args.rounds} rounds")
    print(f"batched engine (Walker-v0):      {b:8.2f} body-iterations/s  {batched}")
    print(f"general path (EvoGym-style env): {g:8.2f} body-iterations/s  {general}")
    print(f"general path costs {b / g:.1f}x the batched engine's time per body-iteration")


if __name__ == "__main__":
    main()
