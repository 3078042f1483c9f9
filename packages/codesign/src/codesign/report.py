"""``codesign report``: the paper's figures and tables for a set of run folders.

Returns of different tasks are not comparable, so the report has one part per task, and
every figure and table in it compares schedules, searches and thresholds within that task;
only the convergence table (the paper's Table 1: rows tasks, columns control levels) spans
tasks. Each section draws one PNG (matplotlib, headless) and writes its caption and the
numbers behind it into ``report.md``; a section whose data is missing (say, no
re-evaluation yet) says so instead of failing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adacontrol import mi as ac_mi
from codesign import analysis as an
from codesign.store import StoreError


@dataclass(frozen=True)
class Place:
    """Where a task's figures go: ``folder/<prefix><name>.png``."""

    folder: Path
    prefix: str = ""


@dataclass
class Section:
    title: str
    caption: str
    image: str | None = None
    body: str = ""
    missing: str | None = None


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3})
    return plt


def _label(key: tuple[str, str]) -> str:
    return f"{key[1]} ({key[0]})"


MARKERS = "osD^vP*X<>"


def _colors(groups) -> dict:
    cmap = _plt().get_cmap("tab10" if len(groups) <= 10 else "tab20")
    return {k: cmap(i % cmap.N) for i, k in enumerate(groups)}


FEW_POINTS = 30  # series with at most this many points get a marker at each point


def _points(n: int) -> dict:
    """Line style keywords that keep a short series visible (one point is a marker)."""
    return {"marker": "o", "markersize": 4} if n <= FEW_POINTS else {}


def _legend(ax, n_groups: int) -> None:
    """Inside the axes for a few groups, beside them for a study's many."""
    if n_groups <= 6:
        ax.legend(fontsize=8)
    else:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)


def _marker(colors: dict, key) -> str:
    """One marker per group: runs of different schedules share bodies (same seed, same first
    generation), so their points coincide and colour alone would hide one of them."""
    return MARKERS[list(colors).index(key) % len(MARKERS)]


def _fmt(x: float, digits: int = 3) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"


def _pm(values) -> str:
    m, s = an.mean_std(values)
    return f"{_fmt(m, 4)} ± {_fmt(s, 2)}"


NO_GENERATION = "no run has committed a generation yet"


def _integer_x(*axes) -> None:
    from matplotlib.ticker import MaxNLocator

    for ax in axes:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def _save(fig, out: Place, name: str) -> str:
    fig.tight_layout()
    name = f"{out.prefix}{name}"
    fig.savefig(out.folder / name, bbox_inches="tight")
    _plt().close(fig)
    return name


def _table(header: Sequence[str], rows: Sequence[Sequence]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _missing(sec: Section, fig, why: str, body: str = "") -> Section:
    """The frame's end when a section has no data: its figure closed, the reason shown."""
    if fig is not None:
        _plt().close(fig)
    sec.missing, sec.body = why, body
    return sec


def _done(sec: Section, fig, out: Place, name: str, header, rows, legend=None) -> Section:
    """The frame's end every figure section shares: the legend (on ``legend``'s axes), the
    PNG saved under ``name`` and the table of ``rows`` under ``header``."""
    if legend is not None:
        _legend(legend, len(rows))
    sec.image = _save(fig, out, name)
    sec.body = _table(header, rows)
    return sec


# ---------------------------------------------------------------------------- sections
def mi_vs_potential(runs, groups, colors, out) -> Section:
    sec = Section(
        "MI vs true potential",
        "MI (alpha of the strong-control learning curve) against true potential of the "
        "re-evaluated bodies (by default the top 5 % by fitness), per schedule, with "
        "Spearman's rho. MI under the report's MI rule (see the top of the report).",
    )
    rows, plt = [], _plt()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for key, rs in groups.items():
        res = [an.mi_vs_potential(r) for r in rs]
        x = [v for d in res for v in d["mi"]]
        y = [v for d in res for v in d["potential"]]
        if not x:
            continue
        rho, p, n = an.spearman(x, y)
        ax.scatter(x, y, color=colors[key], marker=_marker(colors, key), s=28, alpha=0.75,
                   facecolors="none" if list(colors).index(key) % 2 else None,
                   label=f"{_label(key)}: rho={_fmt(rho)}")  # fmt: skip
        rows.append([_label(key), n, _fmt(rho), _fmt(p)])
    if not rows:
        return _missing(
            sec, fig, "no run has re-evaluated bodies yet (run `codesign reevaluate RUN`)."
        )
    ax.set(xlabel="MI (alpha)", ylabel="true potential (strong-control return)")
    return _done(
        sec,
        fig,
        out,
        "mi_vs_potential.png",
        ["schedule", "bodies", "Spearman rho", "p"],
        rows,
        legend=ax,
    )


def weak_vs_true(runs, groups, colors, out) -> Section:
    sec = Section(
        "Weak-control fitness vs true potential",
        "Fitness each body was selected with (under its run's schedule) against its true "
        "potential; the diagonal is perfect judgement. p: two-tailed paired t-test.",
    )
    rows, plt = [], _plt()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    lo, hi = math.inf, -math.inf
    for key, rs in groups.items():
        res = [an.weak_vs_true(r) for r in rs]
        wa = np.array([v for d in res for v in d["weak"]], float)
        ta = np.array([v for d in res for v in d["true"]], float)
        if not wa.size:
            continue
        ok = np.isfinite(wa) & np.isfinite(ta)
        _, p, _ = an.paired_t(wa, ta)
        ax.scatter(wa, ta, color=colors[key], marker=_marker(colors, key), s=28, alpha=0.75,
                   label=f"{_label(key)}: p={_fmt(p)}")  # fmt: skip
        lo, hi = min(lo, wa[ok].min(), ta[ok].min()), max(hi, wa[ok].max(), ta[ok].max())
        rows.append([_label(key), int(ok.sum()), _fmt(float(np.mean(ta[ok] - wa[ok]))), _fmt(p)])
    if not rows:
        return _missing(
            sec, fig, "no run has re-evaluated bodies yet (run `codesign reevaluate RUN`)."
        )
    ax.plot([lo, hi], [lo, hi], "k--", lw=1)
    ax.set(xlabel="fitness under the run's schedule", ylabel="true potential")
    return _done(
        sec,
        fig,
        out,
        "weak_vs_true.png",
        ["schedule", "bodies", "mean(true - weak)", "p (paired t)"],
        rows,
        legend=ax,
    )


def survivor_ranking(runs, groups, colors, out) -> Section:
    sec = Section(
        "Survivor ranking",
        "Mean rank (1 = best) of each generation's survivors when the generation is re-sorted "
        "by true potential; the dashed line is perfect selection. Needs every member "
        "re-evaluated (`codesign reevaluate RUN --all`).",
    )
    plt, rows = _plt(), []
    fig, ax = plt.subplots(figsize=(6, 4))
    for key, rs in groups.items():
        per = [an.survivor_ranks(r) for r in rs]
        gens = sorted({d["generation"] for p in per for d in p})
        if not gens:
            continue
        mean = [np.mean([d["mean_rank"] for p in per for d in p if d["generation"] == g])
                for g in gens]  # fmt: skip
        ideal = [np.mean([d["ideal"] for p in per for d in p if d["generation"] == g])
                 for g in gens]  # fmt: skip
        ax.plot(gens, mean, "o-", color=colors[key], label=_label(key))
        ax.plot(gens, ideal, "--", color=colors[key], alpha=0.6)
        rows.append([_label(key), len(gens), _fmt(float(np.mean(mean))),
                     _fmt(float(np.mean(ideal)))])  # fmt: skip
    if not rows:
        return _missing(sec, fig, "no generation has a true potential for every member yet.")
    ax.set(xlabel="generation", ylabel="mean survivor rank by true potential")
    _integer_x(ax)
    return _done(
        sec,
        fig,
        out,
        "survivor_ranking.png",
        ["schedule", "generations", "mean survivor rank", "ideal"],
        rows,
        legend=ax,
    )


def learning_curves(runs, groups, colors, out) -> Section:
    sec = Section(
        "Learning curves of high performers",
        "Curves of each schedule's top 5 % bodies by fitness (strong-control curves where "
        "re-evaluated, else the run's own); grey: individual bodies, colour: their mean.",
    )
    if not any(r.evaluations for r in runs):
        return _missing(sec, None, NO_GENERATION)
    plt = _plt()
    n = len(groups)
    cols = min(n, 4)
    nrows = -(-n // cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.4 * nrows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    rows = []
    for ax, (key, rs) in zip(axes.flat, groups.items(), strict=False):
        curves = []
        for r in rs:
            ids = sorted(r.final, key=lambda b: -r.final[b]["fitness"])
            for b in ids[: max(1, math.ceil(0.05 * len(ids)))]:
                pts = r.reeval_curves.get(b) or r.curves.get(b) or []
                if pts:
                    curves.append(np.array(pts, float))
        for c in curves:
            ax.plot(c[:, 0], c[:, 1], color="0.6", lw=1, **_points(len(c)))
        if curves:
            grid = np.unique(np.concatenate([c[:, 0] for c in curves]))
            vals = np.array([np.interp(grid, c[:, 0], c[:, 1], right=np.nan) for c in curves])
            with np.errstate(all="ignore"):
                ax.plot(grid, np.nanmean(vals, axis=0), color=colors[key], lw=2.5,
                        **_points(len(grid)))  # fmt: skip
        ax.set(title=_label(key), xlabel="PPO iteration", ylabel="evaluation return")
        rows.append([_label(key), len(curves)])
    return _done(sec, fig, out, "learning_curves.png", ["schedule", "curves"], rows)


def mi_generations(runs, groups, colors, out) -> Section:
    sec = Section(
        "MI per generation",
        "Left: average MI of the bodies first evaluated in each generation. Right: "
        "MI of the survivors, mean over seeds with a ± std band over seeds. Each body is "
        "fitted on its curve up to its budget in that generation, under the report's MI "
        "rule.",
    )
    if not any(r.evaluations for r in runs):
        return _missing(sec, None, NO_GENERATION)
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    rows = []
    for key, rs in groups.items():
        per = [an.mi_per_generation(r) for r in rs]
        gens = sorted({d["generation"] for p in per for d in p})
        ev = np.array([[next((d["evaluated_mi"] for d in p if d["generation"] == g), np.nan)
                        for g in gens] for p in per])  # fmt: skip
        sv = np.array([[next((d["survivor_mi"] for d in p if d["generation"] == g), np.nan)
                        for g in gens] for p in per])  # fmt: skip
        ev_m, sv_m = np.nanmean(ev, axis=0), np.nanmean(sv, axis=0)  # empty: NaN, shown n/a
        sv_s = np.nanstd(sv, axis=0)
        a1.plot(gens, ev_m, "o-", color=colors[key], label=_label(key))
        a2.plot(gens, sv_m, "o-", color=colors[key], label=_label(key))
        a2.fill_between(gens, sv_m - sv_s, sv_m + sv_s, color=colors[key], alpha=0.2)
        rows.append([_label(key), len(gens), _fmt(float(np.nanmean(ev_m))),
                     _fmt(float(np.nanmean(sv_m)))])  # fmt: skip
    a1.set(xlabel="generation", ylabel="MI of evaluated bodies")
    a2.set(xlabel="generation", ylabel="MI of survivors")
    _integer_x(a1, a2)
    return _done(
        sec,
        fig,
        out,
        "mi_generations.png",
        ["schedule", "generations", "mean MI (evaluated)", "mean MI (survivors)"],
        rows,
        legend=a2,
    )


def _steps(xs, ys, grid):
    """Best-so-far step function sampled on ``grid`` (NaN before the first point)."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    if not xs.size:  # a run that has not finished a generation yet
        return np.full(len(grid), np.nan)
    idx = np.searchsorted(xs, grid, side="right") - 1
    return np.where(idx >= 0, ys[np.clip(idx, 0, None)], np.nan)


def best_curves(runs, groups, colors, out) -> Section:
    use_true = all(r.reeval for r in runs)  # mixed reports compare fitness throughout
    label = "true potential" if use_true else "fitness (no re-evaluation)"
    sec = Section(
        f"Best {label} against evaluations and PPO iterations",
        f"Best {label} among the bodies evaluated so far, mean over seeds with a ± std band, "
        "against the number of evaluations (left) and cumulative PPO iterations (right, log).",
    )
    if not any(r.evaluations for r in runs):
        return _missing(sec, None, NO_GENERATION)
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    rows = []
    for key, rs in groups.items():
        bs = [an.best_so_far(r, use_true) for r in rs]
        for ax, axis in ((a1, "evaluations"), (a2, "iterations")):
            grid = np.unique(np.concatenate([b[axis] for b in bs]).astype(float))
            vals = np.array([_steps(b[axis], b["best"], grid) for b in bs])
            m, s = np.nanmean(vals, axis=0), np.nanstd(vals, axis=0)
            ax.plot(grid, m, drawstyle="steps-post", color=colors[key], label=_label(key),
                    **_points(len(grid)))  # fmt: skip
            ax.fill_between(grid, m - s, m + s, step="post", color=colors[key], alpha=0.2)
        rows.append([_label(key), len(rs), _pm([b["best"][-1] for b in bs if b["best"]])])
    a1.set(xlabel="evaluations", ylabel=f"best {label}")
    a2.set(xlabel="cumulative PPO iterations", ylabel=f"best {label}", xscale="log")
    return _done(
        sec,
        fig,
        out,
        "best_vs_compute.png",
        ["schedule", "seeds", f"final best {label} (mean ± std)"],
        rows,
        legend=a2,
    )


PPO_PANELS = (
    ("approx_kl", "approx KL"),
    ("clip_fraction", "clip fraction"),
    ("entropy", "entropy"),
    ("explained_variance", "explained variance"),
)


def training_diagnostics(runs, out, n_best: int = 5) -> Section:
    """PPO's diagnostics over the training of the best bodies (their strong-control training
    when re-evaluated): a PPO that stopped learning shows here before it shows in returns."""
    chosen, measure = an.high_performers(runs, top=1.0)
    chosen = [(r, b) for r, b in chosen if r.training_stats(b)][:n_best]
    sec = Section(
        "PPO diagnostics of the best bodies",
        f"The {len(chosen)} best bodies by {measure}: approximate KL of each iteration's "
        "updates, share of clipped ratios, policy entropy and explained variance of the "
        "value function, against PPO iteration (strong-control training when re-evaluated).",
    )
    if not chosen:
        return _missing(
            sec, None, "no PPO diagnostics stored (runs made before codesign stored them)"
        )
    plt = _plt()
    fig, axes = plt.subplots(1, len(PPO_PANELS), figsize=(13, 3.2))
    cmap = plt.get_cmap("tab10")
    rows = []
    for i, (r, b) in enumerate(chosen):
        stats = r.training_stats(b)
        it = np.array([s["iteration"] for s in stats], float)
        label = f"body {b} ({r.config.schedule}, seed {r.config.seed})"
        for ax, (name, title) in zip(axes, PPO_PANELS, strict=True):
            ax.plot(it, [s[name] for s in stats], color=cmap(i % 10), label=label, lw=1)
            ax.set(title=title, xlabel="PPO iteration")
        last = stats[-1]
        rows.append([label, len(stats), _fmt(max(s["approx_kl"] for s in stats)),
                     *(_fmt(last[name]) for name, _ in PPO_PANELS)])  # fmt: skip
    header = ["body", "iterations", "max approx KL", *(f"last {t}" for _, t in PPO_PANELS)]
    return _done(sec, fig, out, "ppo_diagnostics.png", header, rows, legend=axes[-1])


def diversity(runs, groups, colors, out) -> Section:
    d = an.high_performer_diversity(runs)
    sec = Section(
        "Morphological diversity of high performers",
        f"Mean pairwise edit distance of the top 5 % bodies by {d['measure']} over all runs in "
        "this report, per schedule, against average PPO iterations per evaluation; the line is "
        "a least-squares fit over the fixed schedules.",
    )
    if not any(r.evaluations for r in runs):
        return _missing(sec, None, NO_GENERATION)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    rows, fx, fy = [], [], []
    for key, g in d["groups"].items():
        rows.append([_label(key), g["bodies"], _fmt(g["diversity"]),
                     _fmt(g["iterations_per_evaluation"], 4)])  # fmt: skip
        if math.isfinite(g["diversity"]):
            ax.scatter([g["iterations_per_evaluation"]], [g["diversity"]], color=colors[key],
                       s=40, label=_label(key))  # fmt: skip
            if g["fixed_budget"]:
                fx.append(g["iterations_per_evaluation"])
                fy.append(g["diversity"])
    if len(fx) >= 2 and np.ptp(fx) > 0:
        k, c = np.polyfit(fx, fy, 1)
        xs = np.linspace(min(fx), max(fx), 20)
        ax.plot(xs, k * xs + c, "k--", lw=1, label="fit over fixed budgets")
    header = ["schedule", "top bodies", "diversity", "iterations/evaluation"]
    if not any(math.isfinite(g["diversity"]) for g in d["groups"].values()):
        return _missing(
            sec,
            fig,
            "no schedule has two or more bodies among the top 5 % yet.",
            _table(header, rows),
        )
    ax.set(xlabel="average PPO iterations per evaluation", ylabel="diversity (edit distance)")
    return _done(sec, fig, out, "diversity.png", header, rows, legend=ax)


def cost_tables(runs, groups) -> Section:
    rows = []
    for key, rs in groups.items():
        rows.append([_label(key), len(rs), _pm([an.mean_budget(r) for r in rs]),
                     _pm([an.iterations_per_evaluation(r) for r in rs]),
                     _pm([an.total_iterations(r) for r in rs]),
                     _pm([an.compute_to_converge(r) for r in rs])])  # fmt: skip
    return Section(
        "Compute per schedule",
        "Budget per body: the mean over bodies of the budget C each was trained to. PPO "
        "iterations per body: updates spent per evaluated body (a body trained to C runs "
        "iterations 0..C, C + 1 updates). Compute to converge: cumulative PPO iterations when "
        "the run's best-so-far first came within 5 % of its final peak (a run-level measure, "
        "not the paper's convergence iterations, which are in the convergence table). "
        "Mean ± std over seeds.",
        body=_table(COST_HEADER, rows),
    )


COST_HEADER = ["schedule", "seeds", "budget per body", "PPO iterations per body",
               "PPO iterations in all", "compute to converge"]  # fmt: skip


def convergence(runs, tasks: Sequence[str]) -> Section:
    """The paper's Table 1 over every task of the report."""
    per_task = {t: an.convergence_table([r for r in runs if r.config.task == t]) for t in tasks}
    labels: list[str] = []
    for table in per_task.values():
        labels += [k[1] for k in table if k[1] not in labels]
    rows, own = [], False
    for t, table in per_task.items():
        cells = {k[1]: v for k, v in table.items()}
        row = [t]
        for label in labels:
            v = cells.get(label)
            if v is None or not v["n"]:
                row.append("")
                continue
            own = own or v["curves"] == "run"
            mark = "*" if v["curves"] == "run" else ""
            row.append(f"{_fmt(v['mean'], 4)} ± {_fmt(v['std'], 3)} (n={v['n']}){mark}")
        rows.append(row)
    note = (" *: no body of that group was re-evaluated, so the run's own curves were used."
            if own else "")  # fmt: skip
    return Section(
        "Convergence iterations (the paper's Table 1)",
        "Per task and control level: for each high performer (top 5 % by true potential of "
        "the level's runs), the first iteration of its strong-control learning curve whose "
        "return is within 5 % of that curve's peak (`learncurve.convergence_iteration`); "
        "mean ± std over the high performers." + note,
        body=_table(["task", *labels], rows),
    )


def threshold_sweep(runs, groups, colors, out) -> Section:
    sec = Section(
        "Threshold sweep",
        "AdaControl at each r_thr (and MI rule): diversity of its top 5 % bodies against the "
        "PPO iterations the run spent in all (mean over seeds); each point is labelled with "
        "its r_thr.",
    )
    sweep = an.threshold_sweep(runs)
    if not sweep:
        return _missing(sec, None, "no AdaControl run for this task.")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for rule, marker in zip(ac_mi.MI_RULES, "os^v", strict=False):
        pts = [d for d in sweep if d["mi_rule"] == rule]
        if not pts:
            continue
        x = [d["iterations"] for d in pts]
        y = [d["diversity"] for d in pts]
        ax.plot(x, y, marker=marker, ls=":", label=f"MI rule {rule}")
        for d in pts:
            ax.annotate(f"{d['r_thr']:g}", (d["iterations"], d["diversity"]), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")  # fmt: skip
    ax.set(xlabel="PPO iterations in all (mean over seeds)", ylabel="diversity (edit distance)")
    ax.legend(fontsize=8)
    rows = [[d["mi_rule"], f"{d['r_thr']:g}", _fmt(d["iterations"], 5), d["bodies"],
             _fmt(d["diversity"])] for d in sweep]  # fmt: skip
    return _done(
        sec,
        fig,
        out,
        "threshold_sweep.png",
        ["MI rule", "r_thr", "PPO iterations in all", "top bodies", "diversity"],
        rows,
    )


def cow(runs, groups, colors, out) -> Section:
    sec = Section(
        "MI against cost of work and body composition",
        "MI against cost of work (COW = actuation energy / (mass x return), paper Eq. 2; "
        "energy = sum over steps and actuators of |a - 1|, mass = voxel count, bodies with "
        "positive return) and against the numbers of empty and soft voxels; Spearman's rho.",
    )
    if not any(r.evaluations for r in runs):
        return _missing(sec, None, NO_GENERATION)
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    rows = []
    for key, rs in groups.items():
        pts = [row for r in rs for row in an.cost_of_work(r)]
        if not pts:
            continue
        mi = np.array([p["mi"] for p in pts], float)
        for ax, name in zip(axes, ("cow", "empty", "soft"), strict=True):
            x = np.array([p[name] for p in pts], float)
            ax.scatter(x, mi, color=colors[key], marker=_marker(colors, key), s=18, alpha=0.7,
                       label=_label(key))  # fmt: skip
        cells = []
        for name in ("cow", "empty", "soft"):
            rho, _, n = an.spearman([p[name] for p in pts], mi)
            cells.append(f"{_fmt(rho)} (n={n})")
        rows.append([_label(key), len(pts), *cells])
    if not rows:
        return _missing(sec, fig, "no evaluation episodes stored.")
    axes[0].set(xlabel="cost of work", ylabel="MI (alpha)", xscale="log")
    axes[1].set(xlabel="empty voxels", ylabel="MI (alpha)")
    axes[2].set(xlabel="soft voxels", ylabel="MI (alpha)")
    return _done(
        sec,
        fig,
        out,
        "mi_vs_cow.png",
        ["schedule", "bodies", "rho(MI, COW)", "rho(MI, empty)", "rho(MI, soft)"],
        rows,
        legend=axes[2],
    )


def expand_studies(folders: Sequence) -> list[Path]:
    """Run folders, with every study folder replaced by its run folders (in plan order); a
    folder given twice (or a run also given through its study) counts once."""
    from codesign import study

    out: list[Path] = []
    for folder in folders:
        if study.is_study(folder):
            runs = study.run_folders(folder)
            if not runs:
                raise StoreError(f"study {folder} has no run with results yet")
            out.extend(runs)
        else:
            out.append(Path(folder))
    unique = {path.resolve(): path for path in reversed(out)}  # first mention wins
    return [unique[p] for p in dict.fromkeys(path.resolve() for path in out)]


def cells_without_results(folders: Sequence) -> list[str]:
    """``study/cell`` of every cell of the studies among ``folders`` that has no results yet
    (not started, failed, or killed before its first commit)."""
    from codesign import study

    out = []
    for folder in folders:
        if study.is_study(folder):
            have = {p.name for p in study.run_folders(folder)}
            out += [
                f"{folder}: {c.name}" for c in study.load(folder).cells() if c.name not in have
            ]
    return out


def _slug(task: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in task).strip("-").lower()


def task_sections(runs, out: Place) -> list[Section]:
    """Every section for the runs of one task."""
    groups = an.group_runs(runs)
    colors = _colors(groups)
    return [
        best_curves(runs, groups, colors, out),
        learning_curves(runs, groups, colors, out),
        mi_generations(runs, groups, colors, out),
        mi_vs_potential(runs, groups, colors, out),
        weak_vs_true(runs, groups, colors, out),
        survivor_ranking(runs, groups, colors, out),
        diversity(runs, groups, colors, out),
        threshold_sweep(runs, groups, colors, out),
        cost_tables(runs, groups),
        cow(runs, groups, colors, out),
        training_diagnostics(runs, out),
    ]


def _section_lines(s: Section, level: str) -> list[str]:
    lines = ["", f"{level} {s.title}", "", s.caption, ""]
    if s.missing:
        lines += [f"*Not available: {s.missing}*", ""]
    if s.image:
        lines += [f"![{s.title}]({s.image})", ""]
    if s.body:
        lines += [s.body, ""]
    return lines


def build(folders: Sequence, out: str | Path, mi_rule: str = an.DEFAULT_MI_RULE) -> Path:
    """Write the figures and ``report.md`` for ``folders`` into ``out``; returns the md path."""
    out = Path(out)
    runs = [an.load(f, mi_rule) for f in expand_studies(folders)]
    out.mkdir(parents=True, exist_ok=True)  # after every run read: a failure leaves no folder
    tasks = list(dict.fromkeys(r.config.task for r in runs))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # log axes with few points
        warnings.simplefilter("ignore", RuntimeWarning)  # means of empty groups: shown as n/a
        table = convergence(runs, tasks)
        parts = {
            t: task_sections([r for r in runs if r.config.task == t],
                             Place(out, f"{_slug(t)}-" if len(tasks) > 1 else ""))
            for t in tasks
        }  # fmt: skip
    lines = ["# Co-design report", "", "Runs:", ""]
    for r in runs:
        c = r.config
        lines.append(
            f"- `{r.folder}`: {c.schedule} on {c.task}, seed {c.seed}, {len(r.bodies)} bodies, "
            f"{len(r.generations)} generations, {len(r.reeval)} re-evaluated"
        )
    waiting = cells_without_results(folders)
    if waiting:
        lines += [
            "",
            "Runs of the plan without results yet (not started, failed, or killed "
            "before their first commit; `codesign study show` says which):",
            "",
        ]
        lines += [f"- {name}" for name in waiting]  # fmt: skip
    lines += [
        "",
        f"MI (alpha) statistics use the `{mi_rule}` MI rule of `adacontrol.mi` (fits and means"
        " as AdaControl's ratio takes them under that rule). AdaControl runs decide with their "
        "own rule: `adacontrol` is the paper's, `adacontrol mi=robust` the robust one, "
        "`adacontrol mi=learners` this toolkit's (only curves that rose count). "
        "Iterations: a body trained to budget C runs PPO iterations 0..C (C + 1 updates); "
        "compute counts updates, budgets count C.",
    ]
    lines += _section_lines(table, "##")
    for t, sections in parts.items():
        lines += ["", f"## {t}"]
        for s in sections:
            lines += _section_lines(s, "###")
    md = out / "report.md"
    md.write_text("\n".join(lines))
    return md
