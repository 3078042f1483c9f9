"""morph-evolve: Evolution Gym's genetic algorithm over voxel bodies, and diversity measures.

numpy only: no simulator or learning dependency. Bodies are 2-D int grids of materials
0 empty, 1 rigid, 2 soft, 3 horizontal actuator, 4 vertical actuator (row 0 on top).
"""

from morph_evolve.bodies import (
    WEIGHTS,
    body_hash,
    has_actuator,
    is_connected,
    is_valid_body,
    mutate,
    sample_body,
)
from morph_evolve.diversity import diversity, edit_distance, high_performers
from morph_evolve.population import GAConfig, Member, Population
from morph_evolve.schedule import survival_fraction, survivor_count

__version__ = "0.1.0"

__all__ = [
    "WEIGHTS",
    "GAConfig",
    "Member",
    "Population",
    "__version__",
    "body_hash",
    "diversity",
    "edit_distance",
    "has_actuator",
    "high_performers",
    "is_connected",
    "is_valid_body",
    "mutate",
    "sample_body",
    "survival_fraction",
    "survivor_count",
]
