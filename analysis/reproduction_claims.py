"""The paper's nine claims measured on a study folder (docs/reproduction.md's numbers).

Reads the run folders of a study (``codesign study --plan reduced``) with codesign's analysis
and prints one block per claim; ``--json`` also writes the numbers. Groups are codesign's
report groups (task, search, schedule, MI rule, r_thr); seeds of a group are pooled where a
claim pools bodies and averaged where it compares runs. MI is fitted under the robust rule
(``adacontrol.mi``) unless ``--mi-rule paper``.

    python analysis/reproduction_claims.py /work/studies/reduced --json claims.json
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

import morph_evolve as me
from codesign import analysis as an
from codesign.report import expand_studies
from codesign.store import RunStore


def finite_mean(values) -> float:
    """The mean of the finite values, NaN when there are none (a claim without its data)."""
    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if finite.size else math.nan


def fmt(x: float, digits: int = 3) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def slope(gens: list[int], values: list[float]) -> float:
    """Least-squares slope of ``values`` over generations (NaN with fewer than 2 points)."""
    g = np.array(gens, float)
    v = np.array(values, float)
    ok = np.isfinite(v)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(g[ok], v[ok], 1)[0])


def survivor_true_mi(run: an.RunData) -> dict[int, float]:
    """Per generation: the MI rule's mean of the survivors' strong-control MI (survivors that
    were re-evaluated only)."""
    import adacontrol as ac

    out = {}
    for g in sorted(run.generations):
        rows = [r for r in run.evaluations if r["generation"] == g and r["survived"]]
        alphas = [run.mi(r["body_id"]) for r in rows if r["body_id"] in run.reeval]
        out[g] = ac.mi.mean_mi(alphas, run.mi_rule) if alphas else math.nan
    return out


def plan_view(run: an.RunData, top: float) -> an.RunData:
    """The run as the plan re-evaluated it: true potentials of its top ``top`` by final
    fitness only (extra ``reevaluate --all`` bodies serve the survivor ranking alone)."""
    from dataclasses import replace

    from codesign.run import choose_bodies

    with RunStore.open(run.folder, readonly=True) as store:
        chosen = set(choose_bodies(store, top, None))
    return replace(run, reeval={b: v for b, v in run.reeval.items() if b in chosen})


def claims(all_runs: list[an.RunData], top: float) -> dict:
    """Claims 2 and 3 read every re-evaluated body; the others the plan's top ``top``."""
    runs = [plan_view(r, top) for r in all_runs]
    groups = an.group_runs(runs)
    every = an.group_runs(all_runs)
    out: dict = {}
    # 1: weak control under-rates true potential
    out["1"] = {}
    for key, rs in groups.items():
        weak = [v for r in rs for v in an.weak_vs_true(r)["weak"]]
        true = [v for r in rs for v in an.weak_vs_true(r)["true"]]
        _, p, n = an.paired_t(weak, true)
        diff = float(finite_mean(np.array(true) - np.array(weak))) if n else math.nan
        out["1"][key[1]] = {"n": n, "true_minus_weak": diff, "p": p}
    # 2: survivor ranking against perfect selection
    out["2"] = {}
    for key, rs in every.items():
        per = [d for r in rs for d in an.survivor_ranks(r)]
        if per:
            out["2"][key[1]] = {
                "generations": len(per),
                "mean_rank": float(np.mean([d["mean_rank"] for d in per])),
                "ideal": float(np.mean([d["ideal"] for d in per])),
                "members": float(np.mean([d["members"] for d in per])),
            }
    # 3: survivors' MI over generations (run curves up to the budget; strong-control curves)
    out["3"] = {}
    for key, rs in every.items():
        per = [an.mi_per_generation(r) for r in rs]
        gens = sorted({d["generation"] for p in per for d in p})
        mean_run = [float(finite_mean([d["survivor_mi"] for p in per for d in p
                                      if d["generation"] == g])) for g in gens]  # fmt: skip
        strong = [survivor_true_mi(r) for r in rs]
        mean_strong = [float(finite_mean([s.get(g, math.nan) for s in strong])) for g in gens]
        out["3"][key[1]] = {
            "generations": gens,
            "survivor_mi_run_curves": mean_run,
            "slope_run_curves": slope(gens, mean_run),
            "survivor_mi_strong_curves": mean_strong,
            "slope_strong_curves": slope(gens, mean_strong),
        }
    # 4: MI vs true potential among high performers (re-evaluated bodies)
    xs = [(r.mi(b), r.true_potential(b)) for r in runs for b in r.reeval]
    rho, p, n = an.spearman([x for x, _ in xs], [y for _, y in xs])
    out["4"] = {"all": {"rho": rho, "p": p, "n": n}}
    for key, rs in groups.items():
        pts = [(r.mi(b), r.true_potential(b)) for r in rs for b in r.reeval]
        rho, p, n = an.spearman([x for x, _ in pts], [y for _, y in pts])
        out["4"][key[1]] = {"rho": rho, "p": p, "n": n}
    # 5: best true potential and compute
    out["5"] = {}
    for key, rs in groups.items():
        best = [max((r.true_potential(b) for b in r.reeval), default=math.nan) for r in rs]
        iters = [an.total_iterations(r) for r in rs]
        m, s = an.mean_std(best)
        out["5"][key[1]] = {"best_true_mean": m, "best_true_std": s, "seeds": len(rs),
                            "iterations": float(finite_mean(iters))}  # fmt: skip
    # 6: diversity of the top 5 % (over all runs of the study)
    div = an.high_performer_diversity(runs)
    out["6"] = {k[1]: v for k, v in div["groups"].items()}
    for top in (0.10, 0.25):
        d = an.high_performer_diversity(runs, top=top)
        for k, v in d["groups"].items():
            out["6"][k[1]][f"diversity_top{int(top * 100)}"] = v["diversity"]
            out["6"][k[1]][f"bodies_top{int(top * 100)}"] = v["bodies"]
    # 7: threshold sweep
    out["7"] = [{k: (v if k != "group" else v[1]) for k, v in d.items()}
                for d in an.threshold_sweep(runs)]  # fmt: skip
    # 8: convergence iterations (Table 1)
    out["8"] = {k[1]: {x: v[x] for x in ("mean", "std", "n", "curves")}
                for k, v in an.convergence_table(runs).items()}  # fmt: skip
    # 6b: each group's own top bodies: its re-evaluated bodies ranked by true potential
    for key, rs in groups.items():
        scored = sorted(((r.true_potential(b), r.bodies[b]["grid"]) for r in rs for b in r.reeval),
                        key=lambda t: -t[0])  # fmt: skip
        top = [g for _, g in scored[: max(2, math.ceil(0.25 * len(scored)))]] if scored else []
        out["6"][key[1]]["own_top_diversity"] = me.diversity(top) if len(top) >= 2 else math.nan
        out["6"][key[1]]["own_top_bodies"] = len(top)
    # 9: MI vs cost of work, on the strong-control curve and episode of re-evaluated bodies
    out["9"] = {}
    for key, rs in [(("all", "all"), runs), *groups.items()]:
        mi, cow = [], []
        for r in rs:
            with RunStore.open(r.folder, readonly=True) as store:
                last = {e["body_id"]: e for e in store.episodes("reeval")}
            for b, e in last.items():
                if b in r.reeval and e["episode_return"] > 0:
                    mi.append(r.mi(b))
                    cow.append(an.cow_of(e, r.bodies[b]["grid"]))
        rho, p, n = an.spearman(mi, cow)
        out["9"][key[1]] = {"rho": rho, "p": p, "n": n}
    return out


def print_rho(title: str, groups: dict) -> None:
    print(title)
    for g, d in groups.items():
        print(f"   {g:34s} rho {fmt(d['rho'])}  p {fmt(d['p'])}  n {d['n']}")


def report(c: dict) -> None:
    print("1. weak control under-rates true potential (re-evaluated bodies, paired t)")
    for g, d in c["1"].items():
        print(f"   {g:34s} n={d['n']:3d}  true-weak {fmt(d['true_minus_weak'])}  p {fmt(d['p'])}")
    print("2. survivor ranking by true potential (1 = best)")
    for g, d in c["2"].items():
        print(f"   {g:34s} {d['generations']} gens  mean rank {fmt(d['mean_rank'])}  "
              f"perfect {fmt(d['ideal'])}  of {fmt(d['members'])}")  # fmt: skip
    print("3. survivors' MI per generation (slope per generation)")
    for g, d in c["3"].items():
        run = " ".join(fmt(v) for v in d["survivor_mi_run_curves"])
        strong = " ".join(fmt(v) for v in d["survivor_mi_strong_curves"])
        print(f"   {g:34s} run curves [{run}] slope {fmt(d['slope_run_curves'])}; "
              f"strong curves [{strong}] slope {fmt(d['slope_strong_curves'])}")  # fmt: skip
    print_rho("4. Spearman rho(MI, true potential), re-evaluated bodies", c["4"])
    print("5. best true potential (mean ± std over seeds) and PPO iterations")
    for g, d in c["5"].items():
        print(f"   {g:34s} {fmt(d['best_true_mean'], 4)} ± {fmt(d['best_true_std'], 2)}  "
              f"iterations {fmt(d['iterations'], 5)}")  # fmt: skip
    print("6. diversity of the top bodies (mean pairwise edit distance)")
    for g, d in c["6"].items():
        print(f"   {g:34s} top5 {fmt(d['diversity'])} (n={d['bodies']})  top10 "
              f"{fmt(d['diversity_top10'])} (n={d['bodies_top10']})  top25 "
              f"{fmt(d['diversity_top25'])} (n={d['bodies_top25']}); own top quarter "
              f"{fmt(d['own_top_diversity'])} (n={d['own_top_bodies']})")  # fmt: skip
    print("7. threshold sweep")
    for d in c["7"]:
        print(f"   {d['mi_rule']:6s} r_thr {d['r_thr']:<5g} iterations {fmt(d['iterations'], 5)} "
              f"diversity {fmt(d['diversity'])} (n={d['bodies']})")  # fmt: skip
    print("8. convergence iterations of high performers' strong-control curves")
    for g, d in c["8"].items():
        print(f"   {g:34s} {fmt(d['mean'], 4)} ± {fmt(d['std'], 3)} (n={d['n']}, {d['curves']})")
    print_rho(
        "9. rho(MI, cost of work), strong-control curve and episode of re-evaluated bodies", c["9"]
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--json")
    ap.add_argument("--mi-rule", default="robust", choices=["robust", "paper"])
    ap.add_argument("--top", type=float, default=0.25,
                    help="the plan's re-evaluated fraction (reduced plan: 0.25)")  # fmt: skip
    args = ap.parse_args(argv)
    runs = [an.load(f, args.mi_rule) for f in expand_studies(args.folders)]
    c = claims(runs, args.top)
    report(c)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(c, f, indent=1, default=float)
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
