"""How much AdaControl's decision depends on the MI estimator: every stored pseudo step of
every AdaControl run replayed under every estimator x rule.

For each step (the members' curves up to the step's budget, its stored survivors), r is
recomputed with the exact fit and with the paper's gradient descent (``adacontrol.MIFit("gd")``)
for several step counts and step sizes, each over many initialisation seeds, under every MI
rule (``adacontrol.mi.MI_RULES``). Prints one row per step (exact r; per descent setting the
median, range and the share of seeds that would train on, r > r_thr), a summary of how often
the decision flips against the exact fit's, and checks that each run's own estimator
reproduces its stored r. Writes the rows to ``--csv`` and a figure to ``--figure`` if given.

    python analysis/mi_estimators.py /work/studies/paper-scale --figure mi.png --csv mi.csv
"""

from __future__ import annotations

import argparse
import csv
import math

import numpy as np

import adacontrol as ac
import learncurve as lc
from codesign import analysis as an
from codesign.report import expand_studies

RULES = ac.mi.MI_RULES  # every rule adacontrol knows, the toolkit's own included


def ratio(alphas: np.ndarray, mask: np.ndarray, rule: str) -> float:
    return ac.mi.mi_ratio(alphas[mask], alphas, rule)


def descent_ratios(step: dict, descent: lc.DescentSettings, seeds: range) -> dict[str, list]:
    """r under each rule for every run seed in ``seeds`` (one batched descent for all)."""
    cfg, ids, budget = step["cfg"], step["ids"], step["budget"]
    curves = step["curves"] * len(seeds)
    curve_seeds = [ac.mi.curve_seed(s, m, budget) for s in seeds for m in ids]
    out: dict[str, list] = {}
    for rule in RULES:
        fits = ac.mi.descent_fits(curves, cfg.c_star, rule, descent, curve_seeds)
        alphas = np.array([f.alpha for f in fits]).reshape(len(seeds), len(ids))
        out[rule] = [ratio(a, step["mask"], rule) for a in alphas]
    return out


def analyse(step: dict, settings: list[tuple[int, float]], seeds: range) -> dict:
    cfg = step["cfg"]
    row = {k: step[k] for k in ("run", "generation", "step", "budget", "stored_r")}
    row["r_thr"] = cfg.r_thr
    row["members"] = len(step["ids"])
    exact = {}
    for rule in RULES:
        fits = ac.mi.fit_mi(step["curves"], cfg.c_star, rule)
        exact[rule] = ratio(np.array([f.alpha for f in fits]), step["mask"], rule)
        row[f"exact_{rule}"] = exact[rule]
    status = [f.status.value for f in ac.mi.fit_mi(step["curves"], cfg.c_star, "paper")]
    row["at_bound"] = sum(s in ("linear", "saturated") for s in status)
    own = ac.mi.fit_mi(
        step["curves"],
        cfg.c_star,
        cfg.mi_rule,
        cfg.mi_estimator(),
        [(m, step["budget"]) for m in step["ids"]],
    )
    own_r = ratio(np.array([f.alpha for f in own]), step["mask"], cfg.mi_rule)
    row["stored_r_reproduced"] = bool(
        math.isclose(own_r, step["stored_r"], rel_tol=1e-9)
        or (math.isnan(own_r) and math.isnan(step["stored_r"]))
    )
    row["gd"] = {}
    for steps, lr in settings:
        descent = lc.DescentSettings(steps=steps, learning_rate=lr)
        rs = descent_ratios(step, descent, seeds)
        for rule in RULES:
            values = np.array(rs[rule], float)
            on = values > cfg.r_thr
            finite = values[np.isfinite(values)]
            row["gd"][(steps, lr, rule)] = {
                "r": values,
                "median": float(np.median(finite)) if finite.size else math.nan,
                "min": float(finite.min()) if finite.size else math.nan,
                "max": float(finite.max()) if finite.size else math.nan,
                "share_on": float(on.mean()),
                "flips": int((on != (exact[rule] > cfg.r_thr)).sum()),
            }
    return row


def print_table(rows: list[dict], settings: list[tuple[int, float]], n_seeds: int) -> None:
    for rule in RULES:
        print(
            f"\n== {rule} MI rule: r per pseudo step; gd = median [min, max] over {n_seeds} "
            f"seeds, share of seeds with r > r_thr =="
        )
        head = f"{'run':40s} gen   C  bnd  exact  " + "  ".join(
            f"gd {s} steps lr {lr:g}".ljust(28) for s, lr in settings
        )
        print(head)
        for r in rows:
            cells = []
            for s, lr in settings:
                g = r["gd"][(s, lr, rule)]
                cells.append(
                    f"{g['median']:.3g} [{g['min']:.3g}, {g['max']:.3g}] "
                    f"{100 * g['share_on']:3.0f}%".ljust(28)
                )
            print(
                f"{r['run'][:40]:40s} {r['generation']:3d} {r['budget']:4d} "
                f"{r['at_bound']:3d} {r[f'exact_{rule}']:6.3g}  " + "  ".join(cells)
            )
    n = len(rows)
    print(
        f"\n{n} pseudo steps; decisions (r > r_thr) per estimator, and how many (step, seed) "
        f"decisions differ from the exact fit's under the same rule:"
    )
    for rule in RULES:
        on = sum(r[f"exact_{rule}"] > r["r_thr"] for r in rows)
        print(f"  exact, {rule:6s}: train on in {on}/{n} steps")
        for s, lr in settings:
            g = [r["gd"][(s, lr, rule)] for r in rows]
            total_on = sum(x["share_on"] * n_seeds for x in g)
            flips = sum(x["flips"] for x in g)
            some = sum(0 < x["share_on"] < 1 for x in g)
            print(
                f"  gd {s:5d} steps lr {lr:<5g} {rule:6s}: train on in {total_on:.0f}/"
                f"{n * n_seeds} (step, seed) pairs; {flips} differ from exact; {some} steps "
                f"where the seed decides"
            )
    ok = all(r["stored_r_reproduced"] for r in rows)
    print(f"each run's own estimator reproduces its stored r: {ok}")


def short_name(run: str, rows: list[dict]) -> str:
    """A run's name without the leading words every replayed run shares
    (``Walker-v0-adacontrol-``), so the figure's labels keep what tells them apart."""
    names = sorted({r["run"] for r in rows})
    words = [name.split("-") for name in names]
    shared = 0
    while len(names) > 1 and all(
        len(w) > shared + 1 and w[shared] == words[0][shared] for w in words
    ):
        shared += 1
    return "-".join(run.split("-")[shared:])


def draw(rows: list[dict], settings: list[tuple[int, float]], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        len(RULES), 1, figsize=(max(6, 0.5 * len(rows) + 3), 7), sharex=True, squeeze=False
    )
    x = np.arange(len(rows))
    width = 0.7 / max(len(settings), 1)
    for ax, rule in zip(axes[:, 0], RULES, strict=True):
        for k, (s, lr) in enumerate(settings):
            for i, r in enumerate(rows):
                values = r["gd"][(s, lr, rule)]["r"]
                jitter = np.linspace(-width / 3, width / 3, values.size)
                ax.scatter(
                    x[i] - 0.35 + (k + 0.5) * width + jitter,
                    values,
                    s=6,
                    alpha=0.5,
                    color=f"C{k}",
                    label=f"gd {s} steps, lr {lr:g}" if i == 0 else None,
                )
        ax.scatter(
            x,
            [r[f"exact_{rule}"] for r in rows],
            marker="_",
            s=300,
            color="black",
            label="exact fit",
            zorder=3,
        )
        ax.axhline(rows[0]["r_thr"], color="red", lw=1, ls="--", label="r_thr")
        ax.set_yscale("log")
        ax.set_ylabel(f"r ({rule} rule)")
    axes[0, 0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    labels = [f"{short_name(r['run'], rows)} g{r['generation']} C{r['budget']}" for r in rows]
    axes[-1, 0].set_xticks(x, labels, rotation=90, fontsize=6)
    fig.suptitle("AdaControl's r at every stored pseudo step, by MI estimator")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


def write_csv(rows: list[dict], settings: list[tuple[int, float]], path: str) -> None:
    keys = [
        "run",
        "generation",
        "step",
        "budget",
        "members",
        "at_bound",
        "r_thr",
        "stored_r",
        "stored_r_reproduced",
        *(f"exact_{rule}" for rule in RULES),
    ]
    extra = [
        f"gd_{s}_{lr:g}_{rule}_{stat}"
        for s, lr in settings
        for rule in RULES
        for stat in ("median", "min", "max", "share_on")
    ]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys + extra)
        for r in rows:
            gd = [
                r["gd"][(s, lr, rule)][stat]
                for s, lr in settings
                for rule in RULES
                for stat in ("median", "min", "max", "share_on")
            ]
            w.writerow([r[k] for k in keys] + gd)
    print(f"wrote {path}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="run or study folders")
    ap.add_argument("--seeds", type=int, default=20, help="initialisation seeds per setting")
    ap.add_argument("--steps", type=int, nargs="+", default=[500, 2000, 10000])
    ap.add_argument("--lr", type=float, nargs="+", default=[0.01, 0.05])
    ap.add_argument("--csv")
    ap.add_argument("--figure")
    args = ap.parse_args(argv)
    settings = [(s, lr) for s in args.steps for lr in args.lr]
    seeds = range(args.seeds)
    rows = []
    for folder in expand_studies(args.folders):
        for step in an.pseudo_steps(folder):
            rows.append(analyse(step, settings, seeds))
            print(
                f"replayed {folder.name} generation {step['generation']} C {step['budget']}",
                flush=True,
            )
    if not rows:
        raise SystemExit("no pseudo steps of AdaControl runs in those folders")
    print_table(rows, settings, args.seeds)
    if args.csv:
        write_csv(rows, settings, args.csv)
    if args.figure:
        draw(rows, settings, args.figure)


if __name__ == "__main__":
    main()
