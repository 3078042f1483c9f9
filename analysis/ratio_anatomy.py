"""Why AdaControl's ratio r is where it is: which bodies pull the population's mean MI and
which the survivors', generation by generation, and what their curves look like.

For every AdaControl run (run folders, or study folders for their runs) and every generation,
from the stored fits of the generation's last selection (the run's own estimator and rule):
how many members and survivors have each fit status, what share of the population's summed
alpha each status holds, the survivors' and the population's mean fitness, the stored r, and
r under ``learners`` (this toolkit's rule: only curves that rose count). The figure draws,
for the first and the last generation of each run, every member's curve up to its budget,
coloured by its fit status, survivors thick.

    python analysis/ratio_anatomy.py /work/studies/paper-scale --csv a.csv --figure a.png
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

import adacontrol as ac
from codesign.report import expand_studies
from codesign.store import RunStore

STATUSES = ("ok", "linear", "saturated", "declining", "flat", "insufficient")
RISING = tuple(status.value for status in ac.mi.RISING)
COLOURS = {"ok": "tab:green", "linear": "tab:blue", "saturated": "tab:red",
           "declining": "tab:orange", "flat": "0.5", "insufficient": "0.7"}  # fmt: skip


def generations(folder: Path) -> tuple[object, list[dict]]:
    """The run's config and one row per generation (its members' stored fits)."""
    with RunStore.open(folder, readonly=True) as store:
        cfg = store.config
        steps = store.pseudo_steps()
        evaluations = store.evaluations()
    stored_r = {}
    for step in steps:  # the last pseudo step of a generation is its selection
        stored_r[step["generation"]] = step["ratio"]
    by_generation: dict[int, list[dict]] = {}
    for row in evaluations:
        by_generation.setdefault(row["generation"], []).append(row)
    rows = []
    for generation, members in sorted(by_generation.items()):
        alphas = np.array([m["alpha"] for m in members], float)
        survived = np.array([bool(m["survived"]) for m in members])
        status = [m["status"] for m in members]
        total = float(np.nansum(alphas))
        rising = np.array([s in RISING for s in status])
        row = {
            "run": folder.name,
            "generation": generation,
            "budget": max(m["budget"] for m in members),
            "members": len(members),
            "survivors": int(survived.sum()),
            "r_stored": stored_r.get(generation, math.nan),
            "r_learners": ac.mi.mi_ratio(alphas[survived & rising], alphas[rising], "learners"),
            "fitness_survivors": float(np.mean([m["fitness"] for m in members if m["survived"]])),
            "fitness_population": float(np.mean([m["fitness"] for m in members])),
        }
        for name in STATUSES:
            mine = np.array([s == name for s in status])
            row[f"{name}_members"] = int(mine.sum())
            row[f"{name}_survivors"] = int((mine & survived).sum())
            row[f"{name}_alpha_share"] = (
                float(np.nansum(alphas[mine])) / total if total > 0 else math.nan
            )
        rows.append(row)
    return cfg, rows


def print_rows(rows: list[dict]) -> None:
    print(f"{'run':<40} gen  C     r  r_lrn  surv: " + " ".join(f"{s[:4]:>4}" for s in STATUSES)
          + "  | pop: " + " ".join(f"{s[:4]:>4}" for s in STATUSES)
          + "  | share of pop alpha: sat  lin  ok")  # fmt: skip
    for r in rows:
        surv = " ".join(f"{r[f'{s}_survivors']:>4d}" for s in STATUSES)
        pop = " ".join(f"{r[f'{s}_members']:>4d}" for s in STATUSES)
        share = " ".join(f"{r[f'{s}_alpha_share']:.3f}" for s in ("saturated", "linear", "ok"))
        print(f"{r['run']:<40} {r['generation']:>3} {r['budget']:>4} {r['r_stored']:5.3g} "
              f"{r['r_learners']:6.3g}  {surv}  | {pop}  | {share}")  # fmt: skip


def draw(folders: list[Path], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(folders), 2, figsize=(11, 3.6 * len(folders)), squeeze=False)
    for row_axes, folder in zip(axes, folders, strict=True):
        with RunStore.open(folder, readonly=True) as store:
            curves = store.curves("run")
            evaluations = store.evaluations()
        gens = sorted({e["generation"] for e in evaluations})
        for ax, generation in zip(row_axes, (gens[0], gens[-1]), strict=True):
            for e in (e for e in evaluations if e["generation"] == generation):
                pts = np.array([p for p in curves.get(e["body_id"], []) if p[0] <= e["budget"]])
                if not len(pts):
                    continue
                thick = bool(e["survived"])
                ax.plot(pts[:, 0], pts[:, 1], color=COLOURS.get(e["status"], "k"),
                        lw=2.6 if thick else 0.9, alpha=1.0 if thick else 0.6)  # fmt: skip
            ax.set(title=f"{folder.name}, generation {generation} (thick: survivors)",
                   xlabel="PPO iteration", ylabel="evaluation return")  # fmt: skip
            ax.title.set_fontsize(9)
    handles = [plt.Line2D([], [], color=c, label=s) for s, c in COLOURS.items()]
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=110)
    print(f"figure: {path}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="run or study folders")
    ap.add_argument("--csv")
    ap.add_argument("--figure")
    args = ap.parse_args(argv)
    runs, rows = [], []
    for folder in map(Path, expand_studies(args.folders)):
        cfg, mine = generations(folder)
        if cfg.schedule != "adacontrol" or not mine:
            continue
        runs.append(folder)
        rows += mine
    if not rows:
        raise SystemExit("no AdaControl run with a committed generation in these folders")
    print_rows(rows)
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        print(f"table: {args.csv}")
    if args.figure:
        draw(runs, args.figure)


if __name__ == "__main__":
    main()
