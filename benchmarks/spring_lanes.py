"""The spring-force loop, scalar vs lanes of worlds (docs/benchmarks.md: "Lanes of worlds").

Times one RK4 force pass over the active springs of a task world three ways, in nanoseconds
per spring and world: the engine's scalar loop (``_dynamics.spring_forces``, one world; one Python
call per pass, which weighs on small worlds), and the same arithmetic over L
worlds of identical topology with the world index innermost (x and y in separate (P, L)
arrays, lanes unrolled), compiled with LLVM's SLP vectoriser off (numba's default) and on
(``NUMBA_SLP_VECTORIZE=1``, each in its own process). Checks that every variant's forces equal
the scalar loop's bit for bit, and prints whether packed square roots were emitted.

Run: python benchmarks/spring_lanes.py [--task BridgeWalker-v0] [--lanes 4 8]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

PROBE = r"""
import math, sys, timeit
import numba
import numpy as np
import voxelsim as vs
from voxelsim._dynamics import Springs, spring_forces

BODY = np.array(
    [[3, 3, 0, 0, 1], [0, 3, 0, 1, 2], [4, 1, 0, 3, 2], [0, 4, 4, 3, 4], [0, 3, 4, 2, 1]]
)
task, L = sys.argv[1], int(sys.argv[2])
sim = vs.Simulator([vs.worlds.TASK_WORLDS[task](BODY)])
topo, st = sim._topo, sim._state
sa, sb, sk = topo.aspr_a.copy(), topo.aspr_b.copy(), topo.aspr_k.copy()
n, P = sa.shape[0], st.pos.shape[0]


def lanes_source(L):
    r = range(L)
    lines = ["def lanes(sa, sb, sk, rest, X, Y, FX, FY):",
             "    for i in range(sa.shape[0]):",
             "        a, b, k = sa[i], sb[i], sk[i]"]
    lines += [f"        dx{l} = X[a, {l}] - X[b, {l}]" for l in r]
    lines += [f"        dy{l} = Y[a, {l}] - Y[b, {l}]" for l in r]
    lines += [f"        d{l} = math.sqrt(dx{l} * dx{l} + dy{l} * dy{l})" for l in r]
    lines += [f"        f{l} = (d{l} - rest[i, {l}]) * k / d{l}" for l in r]
    lines += [f"        gx{l} = f{l} * dx{l}" for l in r]
    lines += [f"        gy{l} = f{l} * dy{l}" for l in r]
    lines += [f"        FX[a, {l}] -= gx{l}" for l in r]
    lines += [f"        FY[a, {l}] -= gy{l}" for l in r]
    lines += [f"        FX[b, {l}] += gx{l}" for l in r]
    lines += [f"        FY[b, {l}] += gy{l}" for l in r]
    return "\n".join(lines)


ns = {"math": math}
exec(lanes_source(L), ns)
lanes = numba.njit(error_model="numpy")(ns["lanes"])

rng = np.random.default_rng(0)
pos = st.pos[None] + rng.normal(0.0, 1e-3, (L, P, 2))  # L slightly different worlds
rest = np.repeat(st.rest[:, None], L, axis=1) * (1 + rng.normal(0.0, 1e-2, (n, L)))
X, Y = np.ascontiguousarray(pos[:, :, 0].T), np.ascontiguousarray(pos[:, :, 1].T)
FX, FY = np.zeros((P, L)), np.zeros((P, L))
lanes(sa, sb, sk, rest, X, Y, FX, FY)


def stage_of(w):  # the engine's RK4 scratch of world w: stage x in columns 0-1, force 4-5
    S = np.zeros((P, st.stage.shape[1]))
    S[:, 0:2] = pos[w]
    return S


for w in range(L):
    S = stage_of(w)
    spring_forces(Springs(sa, sb, sk, np.ascontiguousarray(rest[:, w])), S)
    assert np.array_equal(S[:, 4], FX[:, w]) and np.array_equal(S[:, 5], FY[:, w]), w
S0, r0 = stage_of(0), np.ascontiguousarray(rest[:, 0])
reps = 5000
sp0 = Springs(sa, sb, sk, r0)
t_scalar = min(timeit.repeat(lambda: spring_forces(sp0, S0), number=reps, repeat=5))
t_lanes = min(timeit.repeat(lambda: lanes(sa, sb, sk, rest, X, Y, FX, FY), number=reps, repeat=5))
packed = "vsqrtpd" in lanes.inspect_asm(lanes.signatures[0])
print(f"{t_scalar / reps / n * 1e9:.2f} {t_lanes / reps / n / L * 1e9:.2f} {packed}")
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="BridgeWalker-v0")
    parser.add_argument("--lanes", type=int, nargs="+", default=[4, 8])
    args = parser.parse_args()
    print(f"{args.task}: force pass over the active springs, ns per spring and world")
    print(f"{'lanes':>5}{'SLP':>5}{'scalar':>9}{'lanes':>9}{'gain':>7}  packed sqrt")
    for L in args.lanes:
        for slp in ("0", "1"):
            env = dict(os.environ, NUMBA_SLP_VECTORIZE=slp)
            out = subprocess.run(
                [sys.executable, "-c", PROBE, args.task, str(L)],
                capture_output=True,
                text=True,
                env=env,
                check=True,
            )
            t_s, t_l, packed = out.stdout.split()
            gain = float(t_s) / float(t_l)
            print(
                f"{L:>5}{'on' if slp == '1' else 'off':>5}{t_s:>9}{t_l:>9}{gain:>6.2f}x  {packed}"
            )


if __name__ == "__main__":
    main()
