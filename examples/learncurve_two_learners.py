"""Weak control favours fast learners: fit two synthetic learning curves with learncurve.

A fast learner with a low ceiling and a slow learner with a high one are evaluated every 50
PPO iterations up to 3000 (strong control). At 1000 iterations the fast learner has the higher
return, yet the fit of the whole curves shows that the slow learner's true potential A is twice
as high: selecting on returns at C = 1000 would throw the better body away.

Run: python examples/learncurve_two_learners.py
"""

import numpy as np

import learncurve as lc

C_STAR = 3000.0
iterations = np.arange(50.0, 3001.0, 50.0)
rng = np.random.default_rng(0)
learners = {"fast learner": (30.0, 8.0), "slow learner": (60.0, 1.2)}  # (A, alpha)

curves = {
    name: A * np.tanh(alpha * iterations / C_STAR) + rng.normal(0.0, 0.5, iterations.size)
    for name, (A, alpha) in learners.items()
}
fits = lc.fit_curves(iterations, list(curves.values()), c_star=C_STAR)

print(
    f"{'body':<14}{'true A':>8}{'true alpha':>12}{'fit A':>9}{'fit alpha':>11}"
    f"{'return@1000':>13}{'status':>8}"
)
for (name, (A, alpha)), fit in zip(learners.items(), fits, strict=True):
    at_1000 = curves[name][iterations == 1000.0][0]
    print(
        f"{name:<14}{A:>8.1f}{alpha:>12.2f}{fit.A:>9.2f}{fit.alpha:>11.3f}"
        f"{at_1000:>13.2f}{fit.status.value:>8}"
    )

fast, slow = fits
r1000 = {name: curve[iterations == 1000.0][0] for name, curve in curves.items()}
assert r1000["fast learner"] > r1000["slow learner"]
assert slow.A > fast.A
print(
    "\nAt C = 1000 the fast learner looks better "
    f"({r1000['fast learner']:.1f} vs {r1000['slow learner']:.1f}), "
    f"but the slow learner's true potential is higher (A = {slow.A:.1f} vs {fast.A:.1f})."
)
print(f"Morphological intelligence: fast alpha = {fast.alpha:.2f}, slow alpha = {slow.alpha:.2f}.")
