"""ppo-lite against Stable-Baselines3's PPO with EvoGym v1's settings, same body, same task.

Each (learner, task, seed) trains one body for ``--iterations`` PPO iterations (v1's loop:
iterations 0..C, 512 transitions each) and records a deterministic evaluation episode (raw
rewards, frozen observation statistics) after every ``--eval-interval``-th update. SB3 is
set up as v1: 4 envs x 128 steps, batch 128, 4 epochs, lr 2.5e-4 with v1's linear decay over
19531 updates, clip 0.1 for ratio and value, entropy 0.01, value 0.5, grad norm 0.5, GAE
0.95, gamma 0.99, separate 64-64 tanh actor and critic, VecNormalize of observations and
rewards with clip 10. What SB3 does differently from v1 (and ppo-lite) is listed in
``SB3_DIFFERENCES``; ``--variant name=value`` (repeatable) adds ppo-lite runs with one of
ppo-lite's SB3 switches (``advantage_norm=minibatch``, ``time_limit_bootstrap=True``,
``actor_head_gain=0.01``, ``critic_head_gain=1.0``, ``value_loss=sb3``) to measure it.

Jobs run in ``--workers`` one-thread processes; each finished job is saved under ``--out``,
so an interrupted comparison resumes where it stopped. Prints per (task, learner) the mean
and std over seeds of the best return and of the return at the last iteration, and Welch's
t-test between the learners; writes ``curves.csv`` and ``sb3_vs_ppo_lite.png`` to ``--out``.

SB3 is a benchmark-only dependency (``pip install stable-baselines3==2.9.2``).

    python analysis/sb3_comparison.py --out docs/reproduction/sb3 --seeds 8
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import multiprocessing as mp
import os
import time
from pathlib import Path

import numpy as np

# a body that walks and carries (ppo-lite's README body)
BODY = [[1, 1, 2, 2, 1], [4, 3, 3, 4, 2], [3, 0, 1, 0, 3], [4, 0, 2, 0, 4], [3, 0, 0, 0, 3]]
V1_DECAY_UPDATES = 19531  # 1e7 env steps / (4 envs x 128 steps)
SB3_DIFFERENCES = {
    "advantage normalisation": "SB3 per minibatch; v1 and ppo-lite per batch (512 samples)",
    "time-limit bootstrapping": "SB3 adds gamma V(s_T) at a truncation; v1 (use_proper_time_"
    "limits off) and ppo-lite treat the time limit as a terminal state",
    "initial scales": "SB3 actor head gain 0.01, value head 1; v1 and ppo-lite 1 and sqrt(2)",
    "value loss": "SB3 (V_clipped - R)^2; v1 and ppo-lite 0.5 max((V - R)^2, (V_clipped - R)^2)",
    "evaluation start": "v1 and ppo-lite evaluate only once two training episodes ended "
    "(from iteration 3 on with 500-step episodes); SB3 here from iteration 0",
}


def one_thread() -> None:
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ[var] = "1"


def parse_variant(text: str) -> dict:
    """``name=value`` of a PPOConfig switch (``advantage_norm=minibatch``, ...)."""
    if not text:
        return {}
    name, _, value = text.partition("=")
    if value in ("True", "False"):
        return {name: value == "True"}
    try:
        return {name: float(value)}
    except ValueError:
        return {name: value}


def run_ppo_lite(task: str, seed: int, iterations: int, every: int, variant: str = "") -> list:
    import torch

    import ppo_lite as pl
    import voxelgym

    torch.set_num_threads(1)
    body = np.array(BODY)
    cfg = pl.PPOConfig(eval_interval=every, seed=seed, **parse_variant(variant))
    env = voxelgym.VoxelVectorEnv([body] * cfg.num_envs, task, action_shift=True)
    trainer = pl.Trainer(env, voxelgym.VoxelVectorEnv([body], task, action_shift=True), cfg)
    trainer.train_to(iterations)
    return [(int(it), float(ret)) for it, ret in trainer.curve]


def run_sb3(task: str, seed: int, iterations: int, every: int) -> list:
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import voxelgym  # registers the envs

    torch.set_num_threads(1)
    body = np.array(BODY)
    make = lambda: gym.make(voxelgym.env_id(task), body=body, action_shift=True)  # noqa: E731
    venv = VecNormalize(DummyVecEnv([make] * 4), norm_obs=True, norm_reward=True,
                        clip_obs=10.0, clip_reward=10.0, gamma=0.99)  # fmt: skip
    eval_env = make()
    updates = iterations + 1  # iterations 0..C
    total = updates * 512

    def lr(progress_remaining: float) -> float:
        j = round((1.0 - progress_remaining) * total / 512)  # updates done so far
        return 2.5e-4 * (1.0 - j / V1_DECAY_UPDATES)

    model = PPO(
        "MlpPolicy", venv, learning_rate=lr, n_steps=128, batch_size=128, n_epochs=4,
        gamma=0.99, gae_lambda=0.95, clip_range=0.1, clip_range_vf=0.1, ent_coef=0.01,
        vf_coef=0.5, max_grad_norm=0.5, seed=seed, device="cpu",
        policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]},
                       "activation_fn": torch.nn.Tanh},
    )  # fmt: skip
    curve: list = []

    def evaluate(iteration: int) -> None:
        obs, _ = eval_env.reset(seed=seed)
        total_return, done = 0.0, False
        while not done:
            norm = venv.normalize_obs(obs[None].astype(np.float32))  # frozen statistics
            action, _ = model.predict(norm, deterministic=True)
            obs, reward, terminated, truncated, _ = eval_env.step(action[0])
            total_return += float(reward)
            done = terminated or truncated
        curve.append((iteration, total_return))

    class AfterUpdate(BaseCallback):
        """Rollout n starts right after update n - 1: evaluate that update's policy."""

        def __init__(self) -> None:
            super().__init__()
            self.updates = 0

        def _on_rollout_start(self) -> None:
            if self.updates and (self.updates - 1) % every == 0:
                evaluate(self.updates - 1)
            self.updates += 1

        def _on_step(self) -> bool:
            return True

    model.learn(total_timesteps=total, callback=AfterUpdate())
    if iterations % every == 0:
        evaluate(iterations)
    return curve


def job(spec: tuple) -> tuple:
    learner, task, seed, iterations, every, out = spec
    path = Path(out) / f"{learner}-{task}-seed{seed}-{iterations}.json"
    if path.exists():
        return spec, json.loads(path.read_text())
    one_thread()
    t0 = time.perf_counter()
    if learner == "sb3":
        curve = run_sb3(task, seed, iterations, every)
    else:  # "ppo-lite" or "ppo-lite+<name>=<value>"
        curve = run_ppo_lite(task, seed, iterations, every, learner.partition("+")[2])
    result = {"curve": curve, "seconds": time.perf_counter() - t0}
    path.write_text(json.dumps(result))
    return spec, result


def welch(a, b) -> float:
    from scipy import stats

    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size < 2 or b.size < 2:
        return math.nan
    return float(stats.ttest_ind(a, b, equal_var=False).pvalue)


def summarise(results: dict, tasks, iterations: int, out: Path, learners) -> None:
    print(f"\n{'task':12s} {'learner':9s} {'best (mean ± std)':>20s} {'at C (mean ± std)':>20s}"
          f" {'s/job':>6s}  seeds")  # fmt: skip
    rows = []
    for task in tasks:
        best, last = {}, {}
        for learner in learners:
            runs = [r for (lr, t, _), r in results.items() if lr == learner and t == task]
            best[learner] = [max(v for it, v in r["curve"] if it >= 10) for r in runs]
            last[learner] = [dict(map(tuple, r["curve"])).get(iterations, math.nan) for r in runs]
            secs = np.mean([r["seconds"] for r in runs])
            print(f"{task:12s} {learner:9s} {np.mean(best[learner]):10.3f} ± "
                  f"{np.std(best[learner], ddof=1):7.3f} {np.nanmean(last[learner]):10.3f} ± "
                  f"{np.nanstd(last[learner], ddof=1):7.3f} {secs:6.0f}  {len(runs)}")  # fmt: skip
        for other in learners[1:]:
            p_best = welch(best["ppo-lite"], best[other])
            p_last = welch(last["ppo-lite"], last[other])
            print(f"{task:12s} Welch p (ppo-lite vs {other}): best {p_best:.3g}, "
                  f"at C {p_last:.3g}")  # fmt: skip
            rows.append((task, other, p_best, p_last))
    with open(out / "curves.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["learner", "task", "seed", "iteration", "return"])
        for (learner, task, seed), r in sorted(results.items()):
            for it, v in r["curve"]:
                w.writerow([learner, task, seed, it, f"{v:.6g}"])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tasks), figsize=(5.5 * len(tasks), 3.8), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        for learner, color in zip(learners, ("C0", "C1", "C2", "C3", "C4"), strict=False):
            curves = [dict(map(tuple, r["curve"])) for (lr, t, _), r in results.items()
                      if lr == learner and t == task]  # fmt: skip
            grid = sorted({it for c in curves for it in c if it >= 10})
            vals = np.array([[c.get(it, np.nan) for it in grid] for c in curves])
            m, s = np.nanmean(vals, axis=0), np.nanstd(vals, axis=0)
            ax.plot(grid, m, color=color, marker="o", ms=3, label=f"{learner} (n={len(curves)})")
            ax.fill_between(grid, m - s, m + s, color=color, alpha=0.2)
        ax.set(title=task, xlabel="PPO iteration", ylabel="evaluation return (mean ± std)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "sb3_vs_ppo_lite.png")
    print(f"wrote {out / 'curves.csv'} and {out / 'sb3_vs_ppo_lite.png'}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="sb3_comparison")
    ap.add_argument("--tasks", nargs="+", default=["Walker-v0", "Carrier-v0"])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--iterations", type=int, default=200)
    ap.add_argument("--eval-interval", type=int, default=10)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--variant", action="append", default=[],
                    help="ppo-lite with one SB3 setting too, e.g. value_loss=sb3")  # fmt: skip
    args = ap.parse_args(argv)
    learners = ["ppo-lite", "sb3", *(f"ppo-lite+{v}" for v in args.variant)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    specs = [(learner, task, seed, args.iterations, args.eval_interval, str(out))
             for seed in range(args.seeds) for task in args.tasks
             for learner in learners]  # fmt: skip
    results = {}
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        for k, (spec, result) in enumerate(pool.imap_unordered(job, specs), 1):
            results[spec[:3]] = result
            best = max(v for _, v in result["curve"])
            print(f"[{time.perf_counter() - t0:7.0f}s] {k}/{len(specs)} {spec[0]} {spec[1]} "
                  f"seed {spec[2]}: best {best:.3f}", flush=True)  # fmt: skip
    summarise(results, args.tasks, args.iterations, out, learners)
    print("\nwhere SB3 differs from v1 / ppo-lite:")
    for name, text in SB3_DIFFERENCES.items():
        print(f"- {name}: {text}")


if __name__ == "__main__":
    main()
