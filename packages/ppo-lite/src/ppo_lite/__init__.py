"""ppo-lite: the PPO of the original EvoGym experiments, resumable, batched over a population.

Takes envs through the gymnasium vector API only (no simulator dependency). The torch-based
pieces (the trainers, ``gae``) and the toy env load on first use, so that ``PPOConfig`` and
``STAT_NAMES`` are cheap to import.
"""

from ppo_lite.config import PPOConfig
from ppo_lite.stats import STAT_NAMES

__version__ = "0.1.0"

_LAZY = {
    "PopulationTrainer": "ppo_lite.trainer",
    "Trainer": "ppo_lite.trainer",
    "evaluation_episode": "ppo_lite.episode",
    "gae": "ppo_lite.advantages",
    "RunningMeanStd": "ppo_lite.running",
    "RunningMeanStdBatch": "ppo_lite.running",
    "PointMassVectorEnv": "ppo_lite.toy",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'ppo_lite' has no attribute {name!r}")


__all__ = [
    "STAT_NAMES",
    "PPOConfig",
    "PointMassVectorEnv",
    "PopulationTrainer",
    "RunningMeanStd",
    "RunningMeanStdBatch",
    "Trainer",
    "__version__",
    "evaluation_episode",
    "gae",
]
