"""Generate reference trajectories from the real EvoGym 2.0.0 (run in its own venv).

Not part of the package or its tests: EvoGym is only an oracle. Usage, with the venv made by
shared/evogym-ref/setup.sh: ``python make_evogym_cases.py bodies.json cases.json``; the test
data in ../data/evogym_cases.json keeps the COM/return fields of its output.
"""

import json
import sys

import gymnasium as gym
import numpy as np

with open(sys.argv[1]) as f:
    bodies = json.load(f)
out = []
for name, body in bodies.items():
    body = np.array(body)
    for task in ["Walker-v0", "Carrier-v0", "Pusher-v0", "BridgeWalker-v0"]:
        for mode in ["neutral", "sine"]:
            env = gym.make(task, body=body)
            obs0, _ = env.reset(seed=0)
            u = env.unwrapped
            n = env.action_space.shape[0]
            R = 0.0
            rec = {
                "body": name,
                "task": task,
                "mode": mode,
                "obs_dim": int(obs0.shape[0]),
                "obs0": [float(v) for v in obs0],
            }
            steps = 500 if mode == "sine" else 100
            for t in range(steps):
                a = np.ones(n) if mode == "neutral" else 1 + 0.5 * np.sin(0.2 * t + np.arange(n))
                obs, r, term, trunc, info = env.step(a)
                R += r
                if t + 1 in (1, 10, 100, 500) or term:
                    pos = u.object_pos_at_time(u.get_time(), "robot")
                    rec[f"t{t + 1}"] = {
                        "R": R,
                        "com": [float(pos[0].mean()), float(pos[1].mean())],
                        "obs": [float(v) for v in obs],
                        "r": float(r),
                    }
                if term or trunc:
                    rec["end"] = {
                        "t": t + 1,
                        "R": R,
                        "terminated": bool(term),
                        "truncated": bool(trunc),
                    }
                    break
            out.append(rec)
            print(name, task, mode, rec.get("end"), R, file=sys.stderr)
with open(sys.argv[2], "w") as f:
    json.dump(out, f)
