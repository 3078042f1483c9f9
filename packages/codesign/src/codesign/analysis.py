"""The paper's analyses of run folders, as numbers (figures are drawn in :mod:`report`).

Terms: a body's *fitness* is what selection saw (best evaluation return up to its budget,
under the run's schedule); its *true potential* is its best evaluation return when retrained
from scratch with strong control (``codesign reevaluate``); *MI* is the fitted ``alpha`` of
``A tanh(alpha C / C*)``: from the strong-control curve when the body was re-evaluated, else
from its curve in the run, and only where the fit identifies alpha (learncurve status ``ok``
or ``declining``; a curve that is flat, linear or saturated from its first point puts alpha at
a bound, which would swamp any mean). Every function says what it returns when the data is
missing instead of failing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

import morph_evolve as me
from codesign.config import RunConfig
from codesign.store import RunStore

IDENTIFIED = ("ok", "declining")  # learncurve statuses that determine alpha


@dataclass
class RunData:
    """Everything the analyses read from one run folder."""

    folder: str
    config: RunConfig
    bodies: dict[int, dict]
    evaluations: list[dict]
    generations: dict[int, dict]
    curves: dict[int, list]
    reeval_curves: dict[int, list]
    episodes: list[dict]
    reeval: dict[int, dict]
    final: dict[int, dict] = field(default_factory=dict)  # last evaluation row per body

    @property
    def group(self) -> tuple[str, str]:
        """(task, search and schedule label): AdaControl runs with another threshold than the
        paper's 1.1 form their own group (``adacontrol r_thr=1.04``), other searches than the
        GA are named first (``morphvae fixed:1000``)."""
        cfg = self.config
        label = cfg.schedule
        if cfg.schedule == "adacontrol" and cfg.r_thr != RunConfig.r_thr:
            label = f"adacontrol r_thr={cfg.r_thr:g}"
        if cfg.search != "ga":
            label = f"{cfg.search} {label}"
        return (cfg.task, label)

    def true_potential(self, body: int) -> float:
        r = self.reeval.get(body)
        return r["fitness"] if r else math.nan

    def mi(self, body: int) -> float:
        """Strong-control alpha when re-evaluated, else the alpha of the run's last fit;
        NaN where that fit does not identify alpha."""
        r = self.reeval.get(body)
        if r is not None:
            return r["alpha"] if r["status"] in IDENTIFIED else math.nan
        f = self.final.get(body)
        return f["alpha"] if f is not None and f["status"] in IDENTIFIED else math.nan


def load(folder) -> RunData:
    with RunStore.open(folder) as s:
        data = RunData(
            folder=str(folder),
            config=s.config,
            bodies=s.bodies(),
            evaluations=s.evaluations(),
            generations=s.generations(),
            curves=s.curves("run"),
            reeval_curves=s.curves("reeval"),
            episodes=s.episodes("run"),
            reeval=s.reevaluations(),
        )
    for row in data.evaluations:
        data.final[row["body_id"]] = row
    return data


def group_runs(runs: Sequence[RunData]) -> dict[tuple[str, str], list[RunData]]:
    """Runs by (task, schedule), in first-seen order; seeds of one setting are one group."""
    out: dict[tuple[str, str], list[RunData]] = {}
    for r in runs:
        out.setdefault(r.group, []).append(r)
    return out


def spearman(x: Sequence[float], y: Sequence[float]) -> tuple[float, float, int]:
    """Spearman's rho, its two-sided p-value and n over finite pairs (NaN when n < 3)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    n = int(ok.sum())
    if n < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return math.nan, math.nan, n
    res = stats.spearmanr(x[ok], y[ok])
    return float(res.statistic), float(res.pvalue), n


def mi_vs_potential(run: RunData) -> dict:
    """MI and true potential of the re-evaluated (high-performing) bodies, with Spearman."""
    ids = sorted(run.reeval)
    x = [run.mi(b) for b in ids]
    y = [run.true_potential(b) for b in ids]
    rho, p, n = spearman(x, y)
    return {"ids": ids, "mi": x, "potential": y, "rho": rho, "p": p, "n": n}


def weak_vs_true(run: RunData) -> dict:
    """Fitness under the run's schedule against true potential for re-evaluated bodies, with
    a two-tailed paired t-test (does weak control misjudge the bodies?)."""
    ids = [b for b in sorted(run.reeval) if b in run.final]
    weak = [run.final[b]["fitness"] for b in ids]
    true = [run.true_potential(b) for b in ids]
    t, p, _ = paired_t(weak, true)
    return {"ids": ids, "weak": weak, "true": true, "t": t, "p": p}


def paired_t(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, int]:
    """Two-tailed paired t statistic, p-value and n over finite pairs (NaN when n < 2 or the
    differences are constant)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    n = int(ok.sum())
    if n < 2 or np.ptp(a[ok] - b[ok]) == 0:
        return math.nan, math.nan, n
    res = stats.ttest_rel(a[ok], b[ok])
    return float(res.statistic), float(res.pvalue), n


def survivor_ranks(run: RunData) -> list[dict]:
    """Per generation: the members ranked by true potential (1 = best) and the mean rank of
    the generation's survivors; ``ideal`` is the mean rank if selection had been perfect.
    Generations where not every member has a true potential are left out."""
    out = []
    for g in sorted(run.generations):
        rows = [r for r in run.evaluations if r["generation"] == g]
        tp = np.array([run.true_potential(r["body_id"]) for r in rows], float)
        if not rows or not np.isfinite(tp).all():
            continue
        order = np.argsort(-tp, kind="stable")
        rank = np.empty(len(rows))
        rank[order] = np.arange(1, len(rows) + 1)
        surv = np.array([r["survived"] for r in rows], bool)
        k = int(surv.sum())
        out.append(
            {
                "generation": g,
                "mean_rank": float(rank[surv].mean()),
                "ideal": (k + 1) / 2,
                "survivors": k,
                "members": len(rows),
            }
        )
    return out


def mi_per_generation(run: RunData) -> list[dict]:
    """Per generation: mean MI of the bodies first evaluated in it, and mean and std of the
    survivors' MI (from the generation's own fits; identified alphas only)."""
    out = []
    for g in sorted(run.generations):
        rows = [r for r in run.evaluations if r["generation"] == g]
        alpha = [r["alpha"] if r["status"] in IDENTIFIED else math.nan for r in rows]
        new = [a for a, r in zip(alpha, rows, strict=True)
               if run.bodies[r["body_id"]]["generation"] == g]  # fmt: skip
        surv = np.array([a for a, r in zip(alpha, rows, strict=True) if r["survived"]], float)
        surv = surv[np.isfinite(surv)]
        new = np.array(new, float)
        new = new[np.isfinite(new)]
        out.append(
            {
                "generation": g,
                "evaluated_mi": float(new.mean()) if new.size else math.nan,
                "survivor_mi": float(surv.mean()) if surv.size else math.nan,
                "survivor_mi_std": float(surv.std()) if surv.size else math.nan,
            }
        )
    return out


def best_so_far(run: RunData, use_true: bool | None = None) -> dict:
    """After each generation: evaluations, cumulative PPO iterations and the best true
    potential among the re-evaluated bodies evaluated so far (``measure`` "true potential"),
    or the best fitness (``measure`` "fitness"). ``use_true`` defaults to whether the run has
    re-evaluations; ``False`` asks for fitness (to compare runs of which some lack them)."""
    use_true = bool(run.reeval) if use_true is None else use_true
    evals, iters, best = [], [], []
    value = -math.inf
    for g in sorted(run.generations):
        for r in (r for r in run.evaluations if r["generation"] == g):
            v = run.true_potential(r["body_id"]) if use_true else r["fitness"]
            if math.isfinite(v):
                value = max(value, v)
        evals.append(run.generations[g]["evaluations"])
        iters.append(run.generations[g]["cumulative_iterations"])
        best.append(value if math.isfinite(value) else math.nan)
    return {
        "evaluations": evals,
        "iterations": iters,
        "best": best,
        "measure": "true potential" if use_true else "fitness",
    }


def iterations_per_evaluation(run: RunData) -> float:
    """Average PPO iterations spent per evaluated body over the whole run."""
    if not run.generations:
        return math.nan
    last = run.generations[max(run.generations)]
    return last["cumulative_iterations"] / max(len(run.bodies), 1)


def convergence_iterations(run: RunData, tolerance: float = 0.05) -> float:
    """Cumulative PPO iterations when the best-so-far first came within ``tolerance`` of its
    final peak (NaN without data)."""
    b = best_so_far(run)
    best = np.array(b["best"], float)
    if not np.isfinite(best).any():
        return math.nan
    peak = np.nanmax(best)
    reached = np.flatnonzero(best >= peak - tolerance * abs(peak))
    return float(b["iterations"][int(reached[0])])


def high_performer_diversity(runs: Sequence[RunData], top: float = 0.05) -> dict:
    """The top ``top`` fraction of all bodies of all ``runs`` by true potential (fitness when
    no body has one), then per (task, schedule) group the diversity (mean pairwise edit
    distance) of its bodies among them, and its average PPO iterations per evaluation."""
    scored = []
    use_true = any(r.reeval for r in runs)
    for r in runs:
        for b in r.bodies:
            v = r.true_potential(b) if use_true else r.final.get(b, {}).get("fitness", math.nan)
            if math.isfinite(v):
                scored.append((v, r.group, r.bodies[b]["grid"]))
    n = max(1, math.ceil(top * len(scored))) if scored else 0
    scored.sort(key=lambda t: -t[0])
    chosen = scored[:n]
    out = {}
    for key, group in group_runs(runs).items():
        grids = [g for _, k, g in chosen if k == key]
        per_eval = [iterations_per_evaluation(r) for r in group]
        out[key] = {
            "bodies": len(grids),
            "diversity": me.diversity(grids) if len(grids) >= 2 else math.nan,
            "iterations_per_evaluation": float(np.mean(per_eval)),
        }
    return {"measure": "true potential" if use_true else "fitness", "groups": out}


def cost_of_work(run: RunData) -> list[dict]:
    """Per body (last evaluation episode): COW = actuation energy / (mass x return), mass as
    the voxel count (every voxel has the same mass), for episodes with positive return;
    with its MI and its numbers of empty and soft voxels."""
    last: dict[int, dict] = {}
    for e in run.episodes:
        last[e["body_id"]] = e  # ordered by budget: the latest wins
    out = []
    for b, e in sorted(last.items()):
        grid = run.bodies[b]["grid"]
        ret = e["episode_return"]
        mass = int((grid > 0).sum())
        cow = e["energy"] / (mass * ret) if ret > 0 else math.nan
        out.append(
            {
                "body_id": b,
                "cow": cow,
                "mi": run.mi(b),
                "empty": int((grid == 0).sum()),
                "soft": int((grid == 2).sum()),
            }
        )
    return out


def mean_std(values: Sequence[float]) -> tuple[float, float]:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if not v.size:
        return math.nan, math.nan
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0
