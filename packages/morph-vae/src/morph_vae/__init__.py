"""morph-vae: MorphVAE (Song et al., AAAI 2024) as a design search over voxel bodies.

An estimation-of-distribution search: a variational auto-encoder over 5x5 bodies proposes
each generation's new bodies and is refit, weighted by fitness, on every body evaluated so
far. No pre-training data, no simulator: the search sees fitness values only. The interface
is morph-evolve's (``ask`` / ``select`` / ``commit`` / ``tell``), so any control schedule
(fixed C, AdaControl, FitControl) works with it.
"""

from morph_vae.model import BodyVAE, one_hot
from morph_vae.search import (
    MorphVAEConfig,
    MorphVAESearch,
    Proposal,
    exploration_quota,
    refit_steps,
    refit_weights,
)

__version__ = "0.1.0"

__all__ = [
    "BodyVAE",
    "MorphVAEConfig",
    "MorphVAESearch",
    "Proposal",
    "__version__",
    "exploration_quota",
    "one_hot",
    "refit_steps",
    "refit_weights",
]
