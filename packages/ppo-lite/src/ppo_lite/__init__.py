"""ppo-lite: the PPO of the original EvoGym experiments, resumable, batched over a population.

Takes envs through the gymnasium vector API only (no simulator dependency).
"""

from ppo_lite.config import PPOConfig
from ppo_lite.episode import evaluation_episode
from ppo_lite.gae import gae
from ppo_lite.running import RunningMeanStd, RunningMeanStdBatch
from ppo_lite.toy import PointMassVectorEnv
from ppo_lite.trainer import STAT_NAMES, PopulationTrainer, Trainer

__version__ = "0.1.0"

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
