"""Reading run folders for people and tools: the ``show`` summary and the ``export`` CSVs."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from codesign.gymenvs import engine_path
from codesign.store import PPO_STATS, RunStore, best_evaluation

MATERIAL_CHARS = {0: ".", 1: "R", 2: "S", 3: "H", 4: "V", 5: "F"}
MATERIAL_STYLES = {
    1: "black on grey70",
    2: "black on grey50",
    3: "black on dark_orange",
    4: "black on dodger_blue2",
    5: "black on grey30",
}


def summary(store: RunStore) -> dict:
    """The numbers ``codesign show`` prints."""
    cfg = store.config
    gens = store.generations()
    evals = store.evaluations()
    bodies = store.bodies()
    last = max(gens) if gens else None
    best = best_evaluation(evals)
    steps = store.pseudo_steps()
    in_progress = {b: lvl for b, (lvl, _) in store.controllers("run").items()}
    return {
        "config": cfg,
        "finished": store.meta("finished") == "1",
        "generations": len(gens),
        "evaluations": len(bodies),
        "evaluated": gens[last]["evaluations"] if last is not None else 0,
        "cumulative_iterations": gens[last]["cumulative_iterations"] if last is not None else 0,
        "best": best,
        "best_grid": bodies[best["body_id"]]["grid"] if best else None,
        "last_steps": [s for s in steps if s["generation"] == last],
        "trained_bodies": len(in_progress),
        "reevaluated": len(store.reevaluations()),
        "best_ppo": _last_stats(store, best["body_id"]) if best else None,
    }


def _last_stats(store: RunStore, body: int) -> dict | None:
    rows = [r for r in store.ppo_stats("run") if r["body_id"] == body]
    return rows[-1] if rows else None


def _estimator(cfg) -> str:
    """The MI estimator in words, with the descent's settings when it is ``gd``."""
    if cfg.mi_fit != "gd":
        return "exact fit"
    return (
        f"gd fit: {cfg.mi_gd_steps} Adam steps, lr {cfg.mi_gd_learning_rate:g}, start "
        f"N(0, {cfg.mi_gd_init_scale:g}^2)"
    )


def show(store: RunStore, console) -> None:
    """Print the summary table and the best body to a rich console."""
    from rich.table import Table
    from rich.text import Text

    s = summary(store)
    cfg = s["config"]
    table = Table(title=f"{store.folder}", show_header=False)
    table.add_column("what", style="bold")
    table.add_column("value")
    state = "finished" if s["finished"] else "in progress (resume with `codesign resume`)"
    rows = [
        (
            "task / search / schedule",
            f"{cfg.task} / {cfg.search} / {cfg.schedule} (seed {cfg.seed})",
        ),
        ("state", state),
        ("training", engine_path(cfg.task)),
        ("MI", f"{_estimator(cfg)}, {cfg.mi_rule} rule"),
        ("generations committed", str(s["generations"])),
        ("bodies evaluated", f"{s['evaluated']} of {cfg.budget} (population {cfg.population})"),
        ("PPO iterations spent", f"{s['cumulative_iterations']} (C + 1 per body at budget C)"),
        ("bodies with a controller", str(s["trained_bodies"])),
        ("re-evaluated bodies", str(s["reevaluated"])),
    ]
    if s["best"] is not None:
        b = s["best"]
        rows.append(
            (
                "best fitness",
                f"{b['fitness']:.4f} (body {b['body_id']}, generation "
                f"{b['generation']}, budget {b['budget']}, alpha {b['alpha']:.3g} "
                f"({b['status']} fit, {_estimator(cfg)}, {cfg.mi_rule} MI rule), A "
                f"{b['potential']:.3g})",
            )
        )
    if s["best_ppo"]:
        st = s["best_ppo"]
        rows.append(
            (
                "best body's PPO",
                f"iteration {st['iteration']}: approx KL {st['approx_kl']:.2g}, clip fraction "
                f"{st['clip_fraction']:.2f}, entropy {st['entropy']:.3g}, explained variance "
                f"{st['explained_variance']:.2f} (all: `export --table ppo`)",
            )
        )
    if s["last_steps"]:
        last = s["last_steps"]
        rows.append(
            (
                "schedule, last generation",
                ", ".join(f"C={p['budget']} r={p['ratio']:.3f}" for p in last),
            )
        )
    for k, v in rows:
        table.add_row(k, v)
    console.print(table)
    if s["best_grid"] is not None:
        text = Text()
        for row in s["best_grid"]:
            for v in row:
                v = int(v)
                text.append(f" {MATERIAL_CHARS[v]} ", style=MATERIAL_STYLES.get(v, ""))
            text.append("\n")
        console.print("best body (R rigid, S soft, H/V actuators):")
        console.print(text)


def _fmt(x) -> str:
    if isinstance(x, float):
        return "" if math.isnan(x) else repr(x)
    return "" if x is None else str(x)


Rows = tuple[list[str], list[list]]  # a CSV header and its rows


def _bodies(store: RunStore) -> Rows:
    last = {r["body_id"]: r for r in store.evaluations()}
    reev = store.reevaluations()
    ctrl = {b: lvl for b, (lvl, _) in store.controllers("run").items()}
    header = ["body_id", "hash", "parent_id", "generation", "voxels", "actuators", "fitness",
              "budget", "alpha", "potential", "fit_status", "iterations_trained",
              "true_fitness", "true_potential", "true_alpha"]  # fmt: skip
    rows = []
    for b, info in store.bodies().items():
        e, r = last.get(b, {}), reev.get(b, {})
        values = (b, info["hash"], info["parent_id"], info["generation"], info["voxels"],
                  info["actuators"], e.get("fitness"), e.get("budget"), e.get("alpha"),
                  e.get("potential"), e.get("status"), ctrl.get(b, -1) + 1, r.get("fitness"),
                  r.get("potential"), r.get("alpha"))  # fmt: skip
        rows.append([_fmt(v) for v in values])
    return header, rows


def _curves(store: RunStore) -> Rows:
    rows = [
        [b, kind, it, _fmt(v)]
        for kind in ("run", "reeval")
        for b, pts in sorted(store.curves(kind).items())
        for it, v in pts
    ]
    return ["body_id", "kind", "iteration", "return"], rows


def _ppo(store: RunStore) -> Rows:
    rows = [
        [r["body_id"], kind, r["iteration"], *(_fmt(r[n]) for n in PPO_STATS)]
        for kind in ("run", "reeval")
        for r in store.ppo_stats(kind)
    ]
    return ["body_id", "kind", "iteration", *PPO_STATS], rows


def _steps(store: RunStore) -> Rows:
    numbers = ["generation", "step", "budget", "ratio", "mean_alpha_survivors",
               "mean_alpha_population"]  # fmt: skip
    rows = [
        [_fmt(p[n]) for n in numbers] + [" ".join(map(str, p["survivors"]))]
        for p in store.pseudo_steps()
    ]
    return [*numbers, "survivors"], rows


def _generations(store: RunStore) -> Rows:
    numbers = ["generation", "evaluations", "iterations_trained", "cumulative_iterations"]
    rows = [
        [g[n] for n in numbers] + [" ".join(map(str, g["survivors"]))]
        for g in store.generations().values()
    ]
    return [*numbers, "survivors"], rows


def _llm(store: RunStore) -> Rows:
    given, answered = ["call", "generation", "messages", "params"], ["answer", "error"]
    rows = [[r[n] for n in given] + [_fmt(r[n]) for n in answered] for r in store.llm_calls()]
    return given + answered, rows


# ``codesign export --table NAME``: each table's header and rows
EXPORTS = {
    "bodies": _bodies,
    "curves": _curves,
    "ppo": _ppo,
    "steps": _steps,
    "generations": _generations,
    "llm": _llm,
}
EXPORT_TABLES = tuple(EXPORTS)


def export(store: RunStore, table: str) -> str:
    """One table of the run as CSV text; rows sorted by ids, so equal runs diff equal."""
    if table not in EXPORTS:
        raise ValueError(f"unknown table {table!r}; choose one of {', '.join(EXPORT_TABLES)}")
    header, rows = EXPORTS[table](store)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return out.getvalue()


def show_study(folder, console) -> None:
    """Print a study's runs (state, bodies, PPO iterations, best fitness, remaining time) and
    its total progress, from the run stores alone (read only)."""
    import os

    from rich.table import Table

    from codesign import study as studies
    from codesign import throughput as tp
    from codesign.study_progress import hours

    runs = studies.statuses(folder)
    table = Table(title=f"study {folder}")
    for col in ("run", "state", "bodies", "generations", "PPO iterations", "best fitness",
                "body-iterations", "eta (1 core)"):  # fmt: skip
        table.add_column(col, justify="left" if col in ("run", "state") else "right")
    remaining_seconds = 0.0
    unknown = False
    for r in runs:
        cost = tp.known(r.config.task)
        left = max(r.expected() - r.body_iterations, 0.0)
        if cost is None:
            eta, unknown = "?", unknown or left > 0
        else:
            seconds = cost.core_seconds(r.config, left)
            remaining_seconds += seconds
            eta = "" if left == 0 else ("<= " if not r.work.exact else "") + hours(seconds)
        best = f"{r.best_fitness:.4f}" if math.isfinite(r.best_fitness) else ""
        expected = f"{'~' if not r.work.exact and not r.finished else ''}{r.expected():,.0f}"
        table.add_row(
            r.name,
            r.state,
            f"{r.evaluations}/{r.config.budget}",
            str(r.generations),
            f"{r.cumulative_iterations:,}",
            best,
            f"{r.body_iterations:,} / {expected}",
            eta,
        )
    console.print(table)
    done = sum(r.body_iterations for r in runs)
    expected = sum(r.expected() for r in runs)
    workers = os.cpu_count() or 1
    eta = "unknown (no speed measured here yet)" if unknown else hours(remaining_seconds / workers)
    console.print(
        f"{sum(r.finished for r in runs)}/{len(runs)} runs finished; {done:,} of ~{expected:,.0f}"
        f" PPO body-iterations ({done / max(expected, 1):.0%}); eta on {workers} cores: {eta}"
    )
    from codesign.study import lock_held

    waiting = [r for r in runs if r.state in ("stopped", "failed", "pending", "trained")]
    if lock_held(Path(folder)):
        console.print("a study process is working on it now")
    elif waiting:
        console.print(f"no study process is working on it: continue with `codesign study "
                      f"resume {folder}`")  # fmt: skip
    for r in runs:
        if r.state == "failed":
            console.print(f"{r.name} failed: {r.failure} (its errors.log has the traceback)")
