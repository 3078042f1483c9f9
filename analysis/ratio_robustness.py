"""AdaControl's MI ratio on real learning curves: how often r, and the decision to train on,
hinges on fits at a bound, and what the robust rule (adacontrol.mi) changes.

For every pseudo step of every AdaControl run in the given run or study folders, refits the
members' curves up to the step's budget under both rules and prints, per step: how many fits
sit at a bound (linear or saturated), r under the paper's rule, r with the bound fits left
out, r under the robust rule, and whether each would train on (r > r_thr). Writes the rows to
``--csv`` if given.

    python analysis/ratio_robustness.py /work/studies/reduced --csv ratio.csv
"""

from __future__ import annotations

import argparse
import csv
import math

import numpy as np

import adacontrol as ac
from codesign import analysis as an
from codesign.report import expand_studies
from codesign.store import RunStore


def leave_one_out_swing(alphas: np.ndarray, survivors: np.ndarray, rule: str) -> float:
    """The largest factor by which r changes when one member leaves the step (from the
    population, and from the survivors if it is one)."""
    r = ac.mi.mi_ratio(alphas[survivors], alphas, rule)
    worst = 1.0
    for i in range(alphas.size):
        keep = np.arange(alphas.size) != i
        r_i = ac.mi.mi_ratio(alphas[keep & survivors], alphas[keep], rule)
        if math.isfinite(r) and math.isfinite(r_i) and r > 0 and r_i > 0:
            worst = max(worst, r_i / r, r / r_i)
    return worst


def analyse(step: dict) -> dict:
    cfg, ids, surv = step["cfg"], step["ids"], set(step["survivors"])
    in_surv = [i in surv for i in ids]
    row = {k: step[k] for k in ("run", "generation", "step", "budget")}
    paper = ac.mi.fit_mi(step["curves"], cfg.c_star, "paper")
    robust = ac.mi.fit_mi(step["curves"], cfg.c_star, "robust")
    status = [f.status.value for f in paper]
    at_bound = [s in ("linear", "saturated") for s in status]
    a_paper = np.array([f.alpha for f in paper])
    a_id = np.where(at_bound, math.nan, a_paper)
    a_rob = np.array([f.alpha for f in robust])
    mask = np.array(in_surv)
    row.update(
        members=len(ids),
        linear=status.count("linear"),
        saturated=status.count("saturated"),
        survivors_at_bound=int(np.sum(np.array(at_bound) & mask)),
        r_paper=ac.mi.mi_ratio(a_paper[mask], a_paper, "paper"),
        r_identified=ac.mi.mi_ratio(a_id[mask], a_id, "paper"),
        r_robust=ac.mi.mi_ratio(a_rob[mask], a_rob, "robust"),
        r_thr=cfg.r_thr,
    )
    for rule, alphas in (("paper", a_paper), ("robust", a_rob)):
        row[f"swing_{rule}"] = leave_one_out_swing(alphas, mask, rule)
    row["stored_r_matches"] = bool(
        math.isclose(row["r_paper"], step["stored_r"], rel_tol=1e-9)
        or (math.isnan(row["r_paper"]) and math.isnan(step["stored_r"]))
    )
    for rule in ("paper", "identified", "robust"):
        row[f"on_{rule}"] = bool(row[f"r_{rule}"] > cfg.r_thr)
    return row


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--csv")
    args = ap.parse_args(argv)
    rows = []
    for folder in expand_studies(args.folders):
        with RunStore.open(folder, readonly=True) as store:
            if store.config.mi_rule != "paper":
                continue  # the comparison replays the paper rule's own steps
        rows += [analyse(s) for s in an.pseudo_steps(folder)]
    if not rows:
        raise SystemExit("no pseudo steps of paper-rule AdaControl runs in those folders")
    print(f"{'run':44s} gen step  C  lin sat sv@b  r_paper r_ident r_robust  on(p/i/r)")
    for r in rows:
        flags = "".join("y" if r[f"on_{k}"] else "." for k in ("paper", "identified", "robust"))
        counts = f"{r['linear']:4d} {r['saturated']:3d} {r['survivors_at_bound']:4d}"
        ratios = f"{r['r_paper']:8.3g} {r['r_identified']:7.3g} {r['r_robust']:8.3g}"
        print(f"{r['run']:44s} {r['generation']:3d} {r['step']:4d} {r['budget']:3d} "
              f"{counts} {ratios}  {flags}")  # fmt: skip
    n = len(rows)
    bound = sum(r["linear"] + r["saturated"] for r in rows)
    members = sum(r["members"] for r in rows)
    print(f"\n{n} pseudo steps, {members} member fits, {bound} at a bound "
          f"({100 * bound / members:.0f} %); steps with a survivor at a bound: "
          f"{sum(r['survivors_at_bound'] > 0 for r in rows)}")  # fmt: skip
    for rule in ("paper", "identified", "robust"):
        on = sum(r[f"on_{rule}"] for r in rows)
        print(f"train on (r > r_thr) under the {rule:10s} rule: {on}/{n} steps")
    for rule in ("paper", "robust"):
        swings = [r[f"swing_{rule}"] for r in rows]
        print(f"one member leaving moves r by a factor up to (median over steps, max) under the "
              f"{rule} rule: {np.median(swings):.3g}, {max(swings):.3g}")  # fmt: skip
    flips = sum(r["on_paper"] != r["on_identified"] for r in rows)
    print(f"steps whose decision changes when the bound fits are left out: {flips}/{n}")
    print(f"stored r reproduced by the paper rule: {all(r['stored_r_matches'] for r in rows)}")
    if args.csv:
        keys = [k for k in rows[0] if k not in ("cfg",)]
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
        print(f"wrote {args.csv}")


if __name__ == "__main__":
    main()
