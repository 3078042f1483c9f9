"""Synthetic run folders with planted numbers, written through the RunStore API."""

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


def make_run(
    folder: Path,
    generations: list[dict],
    schedule: str = "fixed:10",
    seed: int = 0,
    reeval: dict[int, float] | None = None,
    reeval_alpha: dict[int, float] | None = None,
    grids: dict[int, np.ndarray] | None = None,
    episodes: dict[int, tuple[float, float]] | None = None,
) -> Path:
    """``generations``: dicts with ``members`` (ids), ``fitness``, ``alpha`` (dicts by id),
    ``survivors`` (ids) and ``iterations`` (PPO iterations trained in the generation)."""
    cfg = RunConfig.from_mapping(
        {
            "task": "Walker-v0",
            "schedule": schedule,
            "seed": seed,
            "budget": 100,
            "population": 4,
            "eval_interval": 5,
        }
    )
    store = RunStore.create(folder, cfg, "test")
    grids = grids or {}
    seen: set[int] = set()
    cumulative = 0
    for g, gen in enumerate(generations):
        members = []
        for m in gen["members"]:
            body = grids.get(m, grid(m + 1))
            members.append(
                SimpleNamespace(
                    id=m, body=body, hash=body_hash(body), parent_id=None, generation=g
                )
            )
        store.add_bodies(members)
        seen |= set(gen["members"])
        cumulative += gen["iterations"]
        rec = SimpleNamespace(
            budgets=dict.fromkeys(gen["members"], 10),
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
            path = store.controller_path(m, "run", 10 + g)
            path.write_bytes(b"x")
            energy, ret = (episodes or {}).get(m, (5.0, 1.0))
            results.append(
                {
                    "body_id": m,
                    "budget": 10 + g,
                    "file": path,
                    "curve": [(5, gen["fitness"][m] / 2), (10, gen["fitness"][m])],
                    "episode": {"return": ret, "energy": energy, "steps": 500},
                }
            )
        store.commit_training("run", results)
    if reeval:
        store.commit_reevaluations(
            [
                {
                    "body_id": b,
                    "iterations": 30,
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
