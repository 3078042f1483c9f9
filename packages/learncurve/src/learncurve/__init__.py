"""learncurve: morphological intelligence and true potential from learning curves.

Fits ``f(C) = A * tanh(alpha * C / C_star)`` (AdaControl paper, Eq. 1) by exact
profiled least squares (``fit_curve``) or, as the paper does, by seeded gradient descent
from a random start (``fit_curve_descent``); ``alpha`` is the morphological intelligence
(learning speed) and ``A`` the true potential (ceiling) of a body.
"""

from learncurve._descent import DescentSettings, fit_curve_descent, fit_curves_descent
from learncurve._fit import (
    DEFAULT_ALPHA_BOUNDS,
    DEFAULT_C_STAR,
    CurveFit,
    CurveFits,
    FitStatus,
    fit_curve,
    fit_curves,
)
from learncurve._metrics import (
    convergence_iteration,
    identifiable_alpha_bounds,
    mi_ratio,
    predict,
)

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_ALPHA_BOUNDS",
    "DEFAULT_C_STAR",
    "CurveFit",
    "CurveFits",
    "DescentSettings",
    "FitStatus",
    "__version__",
    "convergence_iteration",
    "fit_curve",
    "fit_curve_descent",
    "fit_curves",
    "fit_curves_descent",
    "identifiable_alpha_bounds",
    "mi_ratio",
    "predict",
]
