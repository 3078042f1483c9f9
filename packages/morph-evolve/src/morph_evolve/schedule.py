"""EvoGym's survival schedule (physics §8.3): survivors shrink linearly with evaluations."""

from __future__ import annotations

import math


def survival_fraction(evaluations: int, max_evaluations: int, start: float = 0.6) -> float:
    """``start * (E - evals - 1) / (E - 1)``: from about ``start`` down to about 0."""
    if max_evaluations < 2:
        raise ValueError(f"max_evaluations must be >= 2, got {max_evaluations}")
    if not 0 <= evaluations <= max_evaluations:
        raise ValueError(f"evaluations must be in [0, {max_evaluations}], got {evaluations}")
    if not 0.0 < start <= 1.0:
        raise ValueError(f"start must be in (0, 1], got {start}")
    return start * (max_evaluations - evaluations - 1) / (max_evaluations - 1)


def survivor_count(
    evaluations: int,
    max_evaluations: int,
    population_size: int,
    start: float = 0.6,
    min_survivors: int = 2,
) -> int:
    """``max(min_survivors, ceil(P * f))``, capped at P (physics §8.3; the paper's 60 % -> 8 %)."""
    if population_size < 1:
        raise ValueError(f"population_size must be >= 1, got {population_size}")
    if min_survivors < 1:
        raise ValueError(f"min_survivors must be >= 1, got {min_survivors}")
    f = survival_fraction(evaluations, max_evaluations, start)
    return min(population_size, max(min_survivors, math.ceil(population_size * f)))
