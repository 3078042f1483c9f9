"""adacontrol: schedules that decide how long each body's controller trains before selection.

``FixedSchedule`` (the paper's baselines), ``AdaControl`` (Algorithm 1) and ``FitControl``,
talking to trainers and evolvers only through the Protocols in :mod:`adacontrol.protocols`.
"""

from adacontrol import mi
from adacontrol.mi import MI_FITS, MI_RULES, MIFit
from adacontrol.protocols import CurveTrainer, Evolver
from adacontrol.schedules import (
    AdaControl,
    FitControl,
    FixedSchedule,
    GenerationRecord,
    PseudoStep,
    curve_prefix,
    fitness_at,
)

__version__ = "0.1.0"

__all__ = [
    "MI_FITS",
    "MI_RULES",
    "AdaControl",
    "CurveTrainer",
    "Evolver",
    "FitControl",
    "FixedSchedule",
    "GenerationRecord",
    "MIFit",
    "PseudoStep",
    "__version__",
    "curve_prefix",
    "fitness_at",
    "mi",
]
