"""Fits per second of learncurve, single and batched, under both estimators (the exact fit: 25
curves of ~40 points << 10 ms; the paper's gradient descent: 25 curves well under a second).

Run: python benchmarks/learncurve_bench.py [--repeats 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import learncurve as lc


def synthetic(n_curves: int, n_points: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Noisy curves on the paper's grid (every 50 iterations), alpha in [0.5, 10]."""
    rng = np.random.default_rng(seed)
    c = 50.0 * np.arange(1, n_points + 1)
    A = rng.uniform(1.0, 60.0, (n_curves, 1))
    alpha = np.exp(rng.uniform(np.log(0.5), np.log(10.0), (n_curves, 1)))
    y = A * np.tanh(alpha * c / 3000.0) + rng.normal(0.0, 0.05, (n_curves, 1)) * A
    return c, y


def best_of(fn, repeats: int) -> tuple[float, float]:
    """Best and median wall time of ``fn()`` in seconds over ``repeats`` calls, after a warm-up."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    print(f"learncurve {lc.__version__}, numpy {np.__version__}")
    print(f"{'case':<34}{'best ms':>10}{'median ms':>11}{'fits/s':>12}")
    for n_curves, n_points in [(1, 40), (25, 40), (25, 60), (100, 40), (1000, 40)]:
        c, y = synthetic(n_curves, n_points)
        if n_curves == 1:
            best, med = best_of(lambda c=c, y=y: lc.fit_curve(c, y[0]), args.repeats)
            label = f"fit_curve, {n_points} points"
        else:
            reps = max(3, args.repeats // max(1, n_curves // 25))
            best, med = best_of(lambda c=c, y=y: lc.fit_curves(c, y), reps)
            label = f"fit_curves, {n_curves} x {n_points} points"
        print(f"{label:<34}{best * 1e3:>10.3f}{med * 1e3:>11.3f}{n_curves / med:>12,.0f}")
    c, y = synthetic(25, 40)
    ragged_c = [c[: 10 + i] for i in range(25)]
    ragged_y = [y[i, : 10 + i] for i in range(25)]
    best, med = best_of(lambda: lc.fit_curves(ragged_c, ragged_y), args.repeats)
    label = "fit_curves, 25 ragged (10..34)"
    print(f"{label:<34}{best * 1e3:>10.3f}{med * 1e3:>11.3f}{25 / med:>12,.0f}")
    seeds = list(range(25))
    for n_points in (11, 40):  # 11: a curve point every 50 up to L = 500, as AdaControl fits
        c, y = synthetic(25, n_points)
        best, med = best_of(lambda c=c, y=y: lc.fit_curves_descent(c, y, seeds=seeds), 5)
        label = f"fit_curves_descent, 25 x {n_points}"
        print(f"{label:<34}{best * 1e3:>10.3f}{med * 1e3:>11.3f}{25 / med:>12,.0f}")


if __name__ == "__main__":
    main()
