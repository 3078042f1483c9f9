"""Synthetic run folders with planted numbers, written through the RunStore API.

Every planted alpha lives in a real learning curve: a member's curve in the run is
``peak * tanh(alpha C / C*) / tanh(alpha B / C*)`` at every iteration up to its budget B
(so its best return, the fitness, is ``peak``), and a re-evaluated body's strong-control
curve has the same shape up to ``REEVAL_BUDGET``; the report refits them."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from codesign.config import RunConfig
from codesign.store import RunStore
from morph_evolve import body_hash


def grid(code: int) -> np.ndarray:
    """A distinct valid-looking 5x5 body per code (bottom row actuated, code in base 3 above)."""
    g = np.zeros((5, 5), dtype=np.int64)
    g[4] = 3
    digits = np.base_repr(code, 3).zfill(20)[-20:]
    g[:4] = np.array([int(d) for d in digits]).reshape(4, 5)
    return g


C_STAR = 20.0  # small, so that short synthetic curves identify alphas in [0.3, 30]
BUDGET = 10  # a member's budget in generation g is BUDGET + g
REEVAL_BUDGET = 30


def planted_curve(peak: float, alpha: float, budget: int) -> list[tuple[int, float]]:
    """Points at every iteration 0..budget of a curve with MI ``alpha`` whose best is ``peak``."""
    scale = peak / np.tanh(alpha * budget / C_STAR)
    return [(c, float(scale * np.tanh(alpha * c / C_STAR))) for c in range(budget + 1)]


def planted_stats(body: int, budget: int) -> list[dict]:
    """PPO diagnostics of iterations 0..budget whose largest approx KL is ``kl_of(body)``."""
    return [
        {"iteration": it, "policy_loss": -0.01, "value_loss": 1.0 / (it + 1), "entropy": 5.0,
         "approx_kl": kl_of(body) * (it + 1) / (budget + 1), "clip_fraction": 0.1,
         "explained_variance": it / budget}
        for it in range(budget + 1)
    ]  # fmt: skip


def kl_of(body: int) -> float:
    return 0.001 * (1 + body % 7)


def member(body_id: int, generation: int, body: np.ndarray | None = None) -> SimpleNamespace:
    """A morph-evolve member as ``RunStore.add_bodies`` reads it (``grid(body_id + 1)`` unless
    ``body`` is given)."""
    body = grid(body_id + 1) if body is None else body
    return SimpleNamespace(id=body_id, body=body, hash=body_hash(body), parent_id=None,
                           generation=generation)  # fmt: skip


def make_run(
    folder: Path,
    generations: list[dict],
    schedule: str = "fixed:10",
    seed: int = 0,
    reeval: dict[int, float] | None = None,
    reeval_alpha: dict[int, float] | None = None,
    grids: dict[int, np.ndarray] | None = None,
    episodes: dict[int, tuple[float, float]] | None = None,
    task: str = "Walker-v0",
    curves: dict[int, list] | None = None,
) -> Path:
    """``generations``: dicts with ``members`` (ids), ``fitness``, ``alpha`` (dicts by id),
    ``survivors`` (ids) and ``iterations`` (PPO iterations trained in the generation).
    ``curves`` replaces a body's planted run curve (its last generation's) by the points
    given."""
    cfg = RunConfig.from_mapping(
        {
            "task": task,
            "schedule": schedule,
            "c_star": C_STAR,
            "seed": seed,
            "budget": 100,
            "population": 4,
            "eval_interval": 1,
        }
    )
    store = RunStore.create(folder, cfg, "test")
    grids = grids or {}
    seen: set[int] = set()
    cumulative = 0
    for g, gen in enumerate(generations):
        store.add_bodies([member(m, g, grids.get(m)) for m in gen["members"]])
        seen |= set(gen["members"])
        cumulative += gen["iterations"]
        rec = SimpleNamespace(
            budgets=dict.fromkeys(gen["members"], BUDGET + g),
            fitness=gen["fitness"],
            alpha=gen["alpha"],
            potential=dict.fromkeys(gen["members"], 1.0),
            status={m: gen.get("status", {}).get(m, "ok") for m in gen["members"]},
            steps=[],
            survivors=tuple(gen["survivors"]),
            iterations_trained=gen["iterations"],
        )
        store.commit_generation(g, rec, gen["members"], len(seen), cumulative)
        results = []
        for m in gen["members"]:
            path = store.controller_path(m, "run", BUDGET + g)
            path.write_bytes(b"x")
            energy, ret = (episodes or {}).get(m, (5.0, 1.0))
            curve = planted_curve(gen["fitness"][m], gen["alpha"][m], BUDGET + g)
            results.append(
                {
                    "body_id": m,
                    "budget": BUDGET + g,
                    "file": path,
                    "curve": (curves or {}).get(m, curve),
                    "episode": {"return": ret, "energy": energy, "steps": 500},
                }
            )
        store.commit_training("run", results)
    if reeval:
        strong = []
        for b, v in reeval.items():
            path = store.controller_path(b, "reeval", REEVAL_BUDGET)
            path.write_bytes(b"x")
            alpha = (reeval_alpha or {}).get(b, 1.0)
            strong.append({"body_id": b, "budget": REEVAL_BUDGET, "file": path,
                           "curve": planted_curve(v, alpha, REEVAL_BUDGET),
                           "stats": planted_stats(b, REEVAL_BUDGET),
                           "episode": {"return": v, "energy": 5.0, "steps": 500}})  # fmt: skip
        store.commit_training("reeval", strong)
        store.commit_reevaluations(
            [
                {
                    "body_id": b,
                    "iterations": REEVAL_BUDGET,
                    "fitness": v,
                    "potential": v,
                    "alpha": (reeval_alpha or {}).get(b, np.nan),
                    "status": "ok",
                }
                for b, v in reeval.items()
            ]
        )
    store.set_meta("finished", "1")
    store.close()
    return folder
