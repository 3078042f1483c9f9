"""Learning curves of a run trained at the paper's scale: convergence and shape per body.

For every body of a run folder (e.g. ``codesign run --task Carrier-v0 --schedule fixed:3000
--population 8 --budget 8 --eval-interval 25``) prints its best return, the iteration where
its curve first came within 5 % of its peak (``learncurve.convergence_iteration``), and its
fit ``A tanh(alpha C / C*)`` under both MI rules with learncurve's status; draws every curve
with its fit into ``--out`` (PNG) and writes the table as CSV next to it.

    python analysis/long_curves.py studies/carrier3000 --out docs/reproduction/carrier3000
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

import adacontrol as ac
import learncurve as lc
from codesign.store import RunStore


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--out", required=True, help="path without extension for .png and .csv")
    args = ap.parse_args(argv)
    with RunStore.open(args.run, readonly=True) as store:
        cfg = store.config
        curves = store.curves("run")
    rows = []
    for body, pts in sorted(curves.items()):
        it = np.array([p[0] for p in pts], float)
        ret = np.array([p[1] for p in pts], float)
        paper = ac.mi.fit_mi([(it, ret)], cfg.c_star, "paper")[0]
        robust = ac.mi.fit_mi([(it, ret)], cfg.c_star, "robust")[0]
        rows.append({
            "body_id": body, "points": len(it), "last_iteration": int(it.max()),
            "best": float(ret.max()), "convergence_iteration": lc.convergence_iteration(it, ret),
            "paper_status": paper.status.value, "paper_A": paper.A, "paper_alpha": paper.alpha,
            "robust_status": robust.status.value, "robust_A": robust.A,
            "robust_alpha": robust.alpha, "rmse": paper.rmse,
        })  # fmt: skip
    print(f"{cfg.task}, {cfg.schedule}, C* {cfg.c_star:g}, a point every {cfg.eval_interval}")
    print(f"{'body':>4s} {'best':>7s} {'conv. it':>8s}  {'paper fit':28s} {'robust fit':28s}")
    for r in rows:
        fits = "  ".join(f"{r[f'{k}_status']:9s} A {r[f'{k}_A']:8.3g} a {r[f'{k}_alpha']:7.3g}"
                         for k in ("paper", "robust"))  # fmt: skip
        print(f"{r['body_id']:4d} {r['best']:7.3f} {r['convergence_iteration']:8.0f}  {fits}")
    conv = [r["convergence_iteration"] for r in rows]
    print(f"convergence iteration: mean {np.mean(conv):.0f}, std {np.std(conv, ddof=1):.0f}, "
          f"median {np.median(conv):.0f}, min {min(conv):.0f}, max {max(conv):.0f} "
          f"(n = {len(conv)})")  # fmt: skip
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(rows)
    cols = min(4, n)
    fig, axes = plt.subplots(-(-n // cols), cols, figsize=(3.6 * cols, 2.8 * -(-n // cols)),
                             squeeze=False, sharex=True)  # fmt: skip
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax, r in zip(axes.flat, rows, strict=False):
        pts = np.array(curves[r["body_id"]], float)
        ax.plot(pts[:, 0], pts[:, 1], color="0.4", lw=1)
        grid = np.linspace(0, pts[:, 0].max(), 200)
        for rule, color in (("paper", "C0"), ("robust", "C1")):
            A, alpha = r[f"{rule}_A"], r[f"{rule}_alpha"]
            if math.isfinite(A) and math.isfinite(alpha):
                ax.plot(grid, A * np.tanh(alpha * grid / cfg.c_star), color=color, lw=1.5,
                        label=f"{rule}: {r[f'{rule}_status']} a={alpha:.3g}")  # fmt: skip
        ax.axvline(r["convergence_iteration"], color="C3", ls=":", lw=1)
        ax.set_title(f"body {r['body_id']}", fontsize=9)
        if ax.get_legend_handles_labels()[0]:  # a flat curve has no fit to label
            ax.legend(fontsize=6)
    for ax in axes[-1]:
        ax.set_xlabel("PPO iteration")
    fig.tight_layout()
    fig.savefig(out.with_suffix(".png"))
    print(f"wrote {out.with_suffix('.png')} and {out.with_suffix('.csv')}")


if __name__ == "__main__":
    main()
