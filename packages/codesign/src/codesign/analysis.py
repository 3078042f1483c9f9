"""The paper's analyses of run folders, as numbers (figures are drawn in :mod:`report`).

Terms: a body's *fitness* is what selection saw (best evaluation return up to its budget,
under the run's schedule); its *true potential* is its best evaluation return when retrained
from scratch with strong control (``codesign reevaluate``); *MI* is the fitted ``alpha`` of
``A tanh(alpha C / C*)``: from the strong-control curve when the body was re-evaluated, else
from its curve in the run, fitted and averaged under one MI rule (``adacontrol.mi``, the
one AdaControl's ratio uses; ``robust`` by default, ``paper`` on request). *Iterations*: a
body trained to budget C ran PPO iterations 0..C (EvoGym v1's loop), C + 1 updates with a
curve point after iterations 0, k, 2k, ..., C; compute (``iterations_trained``, cumulative
iterations) counts those updates, budgets count C. Every function says what it returns when
the data is missing instead of failing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats

import adacontrol as ac
import learncurve as lc
import morph_evolve as me
from codesign import schedules
from codesign.config import RunConfig
from codesign.schedules import parse_schedule
from codesign.searches import search_kind
from codesign.store import RunStore

DEFAULT_MI_RULE = "robust"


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
    ppo: dict[str, dict[int, list]] = field(default_factory=dict)  # kind -> body -> stat rows
    mi_rule: str = DEFAULT_MI_RULE  # how the report fits and averages MI (adacontrol.mi)
    _mi: dict[int, float] = field(default_factory=dict, repr=False)

    @property
    def group(self) -> tuple[str, str]:
        """(task, search and schedule label): AdaControl runs with another threshold than the
        paper's 1.1 form their own group (``adacontrol r_thr=1.04``), other searches than the
        GA are named first (``morphvae fixed:1000``)."""
        cfg = self.config
        label = schedules.label(cfg)
        if search_kind(cfg.search).in_label:
            label = f"{cfg.search} {label}"
        return (cfg.task, label)

    def true_potential(self, body: int) -> float:
        r = self.reeval.get(body)
        return r["fitness"] if r else math.nan

    def curve(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        """The body's strong-control curve when re-evaluated, else its curve in the run."""
        pts = self.reeval_curves.get(body) or self.curves.get(body) or []
        arr = np.array(pts, float).reshape(-1, 2)
        return arr[:, 0], arr[:, 1]

    def training_stats(self, body: int) -> list[dict]:
        """PPO's diagnostics per iteration for the training :meth:`curve` comes from."""
        if self.reeval_curves.get(body):
            return self.ppo.get("reeval", {}).get(body, [])
        return self.ppo.get("run", {}).get(body, [])

    def _fit_budget(self, body: int, iterations: np.ndarray) -> int:
        """The budget that seeds a ``gd`` fit of :meth:`curve`: the body's final budget in the
        run (so the report's alpha is the schedule's), or the re-evaluation's last point."""
        if not self.reeval_curves.get(body) and body in self.final:
            return int(self.final[body]["budget"])
        return int(iterations.max())

    def mi(self, body: int) -> float:
        """Alpha of :meth:`curve` under the report's MI rule (NaN when it determines none)."""
        if body not in self._mi:
            it, ret = self.curve(body)
            fits = (
                ac.mi.fit_mi(
                    [(it, ret)],
                    self.config.c_star,
                    self.mi_rule,
                    self.config.mi_estimator(),
                    [(body, self._fit_budget(body, it))],
                )
                if it.size
                else []
            )
            self._mi[body] = fits[0].alpha if fits else math.nan
        return self._mi[body]


def load(folder, mi_rule: str = DEFAULT_MI_RULE) -> RunData:
    with RunStore.open(folder, readonly=True) as s:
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
            mi_rule=ac.mi.check_rule(mi_rule),
        )
        for kind in ("run", "reeval"):
            for row in s.ppo_stats(kind):
                data.ppo.setdefault(kind, {}).setdefault(row["body_id"], []).append(row)
    for row in data.evaluations:
        data.final[row["body_id"]] = row
    return data


def pseudo_steps(folder) -> list[dict]:
    """Every stored pseudo step of an AdaControl run folder (none for another schedule), each
    with what replaying its decision needs: ``run``, ``cfg``, ``generation``, ``step``,
    ``budget``, ``stored_r`` (the ratio the run computed), ``ids`` (the generation's members
    in body-id order), ``survivors`` (their ids), ``mask`` (survivor or not, per member) and
    ``curves`` (each member's ``(iterations, returns)`` arrays up to the step's budget)."""
    with RunStore.open(folder, readonly=True) as store:
        cfg = store.config
        if cfg.schedule != "adacontrol":
            return []
        curves = store.curves("run")
        members: dict[int, list[int]] = {}
        for row in store.evaluations():  # ordered by generation, body id
            members.setdefault(row["generation"], []).append(row["body_id"])
        stored = [st for st in store.pseudo_steps() if st["generation"] in members]
    steps = []
    for st in stored:
        ids, budget = members[st["generation"]], st["budget"]
        survivors = [int(x) for x in st["survivors"]]
        prefixes = []
        for body in ids:
            points = [(it, value) for it, value in curves.get(body, []) if it <= budget]
            prefixes.append((np.array([p[0] for p in points]), np.array([p[1] for p in points])))
        steps.append({
            "run": Path(folder).name, "cfg": cfg, "generation": st["generation"],
            "step": st["step"], "budget": budget, "stored_r": st["ratio"], "ids": ids,
            "survivors": survivors, "mask": np.array([i in set(survivors) for i in ids]),
            "curves": prefixes,
        })  # fmt: skip
    return steps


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
    """Per generation: MI of the bodies first evaluated in it, and MI of the survivors with
    the spread of their alphas, each body fitted on its curve up to its budget in that
    generation, under the report's MI rule (means as the rule takes them)."""
    out = []
    rule = run.mi_rule
    for g in sorted(run.generations):
        rows = [r for r in run.evaluations if r["generation"] == g]
        curves = []
        for r in rows:
            pts = [p for p in run.curves.get(r["body_id"], []) if p[0] <= r["budget"]]
            curves.append(([p[0] for p in pts], [p[1] for p in pts]))
        keys = [(r["body_id"], int(r["budget"])) for r in rows]
        fits = ac.mi.fit_mi(curves, run.config.c_star, rule, run.config.mi_estimator(), keys)
        alpha = [f.alpha for f in fits]
        new = [a for a, r in zip(alpha, rows, strict=True)
               if run.bodies[r["body_id"]]["generation"] == g]  # fmt: skip
        surv = np.array([a for a, r in zip(alpha, rows, strict=True) if r["survived"]], float)
        surv = surv[np.isfinite(surv)]
        spread = np.log(surv) if rule == "robust" else surv  # geometric rule: spread of log
        out.append(
            {
                "generation": g,
                "evaluated_mi": ac.mi.mean_mi(new, rule),
                "survivor_mi": ac.mi.mean_mi(surv, rule),
                "survivor_mi_std": float(spread.std()) if surv.size else math.nan,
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
    """PPO iterations (updates) spent per evaluated body over the committed generations:
    C + 1 for a body trained to budget C. The bodies of a generation still training are in
    the store but neither their iterations nor they count."""
    if not run.generations:
        return math.nan
    last = run.generations[max(run.generations)]
    return last["cumulative_iterations"] / max(last["evaluations"], 1)


def total_iterations(run: RunData) -> float:
    """PPO iterations (updates) the run spent in all (NaN without a generation)."""
    if not run.generations:
        return math.nan
    return float(run.generations[max(run.generations)]["cumulative_iterations"])


def mean_budget(run: RunData) -> float:
    """Mean over bodies of the largest budget each was trained to (the schedule's C)."""
    budgets: dict[int, int] = {}
    for r in run.evaluations:
        budgets[r["body_id"]] = max(budgets.get(r["body_id"], 0), r["budget"])
    return float(np.mean(list(budgets.values()))) if budgets else math.nan


def compute_to_converge(run: RunData, tolerance: float = 0.05) -> float:
    """Cumulative PPO iterations when the run's best-so-far first came within ``tolerance``
    of its final peak (NaN without data). Not the paper's convergence iterations: see
    :func:`convergence_table`."""
    b = best_so_far(run)
    best = np.array(b["best"], float)
    if not np.isfinite(best).any():
        return math.nan
    peak = np.nanmax(best)
    reached = np.flatnonzero(best >= peak - tolerance * abs(peak))
    return float(b["iterations"][int(reached[0])])


def high_performers(runs: Sequence[RunData], top: float = 0.05) -> tuple[list, str]:
    """The top ``top`` fraction (at least one) of the bodies of ``runs`` as ``(run, body)``
    pairs, by true potential among re-evaluated bodies, or by fitness when none is; and
    the measure used."""
    use_true = any(r.reeval for r in runs)
    scored = []
    for r in runs:
        for b in r.bodies:
            v = r.true_potential(b) if use_true else r.final.get(b, {}).get("fitness", math.nan)
            if math.isfinite(v):
                scored.append((v, r, b))
    scored.sort(key=lambda t: -t[0])
    n = max(1, math.ceil(top * len(scored))) if scored else 0
    return [(r, b) for _, r, b in scored[:n]], "true potential" if use_true else "fitness"


def convergence_table(runs: Sequence[RunData], top: float = 0.05, tolerance: float = 0.05):
    """The paper's Table 1: per (task, schedule) group, the convergence iteration
    (``learncurve.convergence_iteration``: first iteration within ``tolerance`` of the
    curve's own peak) of each high performer's strong-control curve, or of its curve in the
    run when the group has no re-evaluation (``curves`` says which); mean, std and n."""
    out = {}
    for key, group in group_runs(runs).items():
        chosen, _ = high_performers(group, top)
        values, own = [], False
        for r, b in chosen:
            it, ret = r.curve(b)
            own = own or b not in r.reeval
            if it.size:
                values.append(lc.convergence_iteration(it, ret, tol=tolerance))
        m, sd = mean_std(values)
        out[key] = {"mean": m, "std": sd, "n": len(values), "values": values,
                    "curves": "run" if own else "strong control"}  # fmt: skip
    return out


def threshold_sweep(runs: Sequence[RunData], top: float = 0.05) -> list[dict]:
    """AdaControl groups of one task: r_thr, MI rule, mean total PPO iterations over seeds and
    the diversity of the group's top bodies (as :func:`high_performer_diversity`)."""
    div = high_performer_diversity(runs, top)["groups"]
    out = []
    for key, group in group_runs(runs).items():
        cfg = group[0].config
        if "r_thr" not in parse_schedule(cfg.schedule).entry.setting_fields:
            continue  # only schedules with a threshold form a sweep
        out.append({"group": key, "r_thr": cfg.r_thr, "mi_rule": cfg.mi_rule,
                    "iterations": float(np.mean([total_iterations(r) for r in group])),
                    "diversity": div[key]["diversity"], "bodies": div[key]["bodies"]})  # fmt: skip
    return sorted(out, key=lambda d: (d["mi_rule"], d["r_thr"]))


def high_performer_diversity(runs: Sequence[RunData], top: float = 0.05) -> dict:
    """The top ``top`` fraction of all bodies of all ``runs`` by true potential (fitness when
    no body has one), then per (task, schedule) group the diversity (mean pairwise edit
    distance) of its bodies among them, and its average PPO iterations per evaluation."""
    chosen, measure = high_performers(runs, top)
    out = {}
    for key, group in group_runs(runs).items():
        grids = [r.bodies[b]["grid"] for r, b in chosen if r.group == key]
        per_eval = [iterations_per_evaluation(r) for r in group]
        out[key] = {
            "bodies": len(grids),
            "diversity": me.diversity(grids) if len(grids) >= 2 else math.nan,
            "iterations_per_evaluation": float(np.mean(per_eval)),
            "fixed_budget": len(set(group[0].config.training_range())) == 1,
        }
    return {"measure": measure, "groups": out}


def cow_of(episode: dict, grid: np.ndarray) -> float:
    """Cost of work of one episode: actuation energy / (voxel count x return), NaN unless the
    return is positive (paper Eq. 2; every voxel has the same mass)."""
    ret = episode["episode_return"]
    return episode["energy"] / (int((grid > 0).sum()) * ret) if ret > 0 else math.nan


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
        out.append(
            {
                "body_id": b,
                "cow": cow_of(e, grid),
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
