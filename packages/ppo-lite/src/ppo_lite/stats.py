"""The names of PPO's training diagnostics, in a module without torch so that a store or
a report can name its columns without importing the trainer."""

STAT_NAMES = (
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_fraction",
    "explained_variance",
)
"""Training diagnostics of an iteration (:attr:`PopulationTrainer.stats`): the first five are
means over the iteration's minibatch updates (``approx_kl`` is the estimator
``mean((r - 1) - log r)`` of the minibatch before its update, ``clip_fraction`` the share of
samples with ``|r - 1| > clip``); ``explained_variance`` is ``1 - Var(R - V) / Var(R)`` of the
rollout's returns R and value predictions V (NaN when Var(R) = 0)."""
