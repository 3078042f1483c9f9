"""PPO's loss terms and the per-iteration diagnostics computed from them (physics §9.2).

Every function works on ``(K, n)`` tensors, one row per controller, and never mixes rows, so
a controller's loss is the one it would have alone.
"""

from __future__ import annotations

import numpy as np
import torch

from ppo_lite.stats import STAT_NAMES


def ppo_terms(logp, old_logp, adv, value, old_value, ret, clip: float, form="v1") -> dict:
    """Per-sample ``(K, n)`` terms of a minibatch's PPO loss (physics §9.2): ``log_ratio``,
    ``ratio``, the clipped surrogate ``surr = min(r A, clip(r, 1 +- clip) A)`` and the value
    error ``v_err`` (v1: ``max((V - R)^2, (V_clipped - R)^2)``, without its 0.5; SB3:
    ``(V_clipped - R)^2``)."""
    log_ratio = logp - old_logp
    ratio = torch.exp(log_ratio)
    surr = torch.min(ratio * adv, torch.clamp(ratio, 1 - clip, 1 + clip) * adv)
    v_clip = old_value + (value - old_value).clamp(-clip, clip)
    if form == "sb3":  # SB3: squared error of the clipped prediction alone
        v_err = (v_clip - ret) ** 2
    else:
        v_err = torch.max((value - ret) ** 2, (v_clip - ret) ** 2)
    return {"log_ratio": log_ratio, "ratio": ratio, "surr": surr, "v_err": v_err}


def losses_of(terms: dict, entropy, form: str = "v1"):
    """``(action_loss, value_loss, entropy)``, each ``(K,)``: the means over samples of
    :func:`ppo_terms` (v1 halves the value loss)."""
    value_loss = terms["v_err"].mean(dim=1)
    if form != "sb3":
        value_loss = 0.5 * value_loss
    return -terms["surr"].mean(dim=1), value_loss, entropy.mean(dim=1)


def ppo_losses(logp, old_logp, adv, value, old_value, ret, entropy, clip: float, form="v1"):
    """Per-controller PPO losses of a minibatch, each averaged over its samples (physics §9.2).

    All inputs are ``(K, n)``. Returns ``(action_loss, value_loss, entropy)``, each ``(K,)``:
    the clipped surrogate ``-mean(min(r A, clip(r, 1 +- clip) A))``, the clipped value loss
    ``0.5 mean(max((V - R)^2, (V_old + clip(V - V_old, +-clip) - R)^2))`` and the mean entropy.
    """
    return losses_of(ppo_terms(logp, old_logp, adv, value, old_value, ret, clip, form), entropy,
                     form)  # fmt: skip


def row_mean(x: np.ndarray) -> np.ndarray:
    """Mean of each row in float64, row by row: the same bits whatever the number of rows
    (a torch reduction over a (K, n) tensor may round differently for another K)."""
    return np.array([float(np.sum(row)) / row.size for row in np.asarray(x, np.float64)])


def row_var(x: np.ndarray) -> np.ndarray:
    """Unbiased variance of each row, row by row (see :func:`row_mean`)."""
    mean = row_mean(x)
    return np.array(
        [float(np.sum((row - m) ** 2)) / (row.size - 1) for row, m in zip(x, mean, strict=True)]
    )


def minibatch_stats(terms: dict, entropy, config) -> np.ndarray:
    """One minibatch's policy loss, value loss, entropy, approximate KL and clip fraction per
    controller, from the per-sample :func:`ppo_terms` (elementwise, so batch-independent)
    averaged per row: a ``(len(STAT_NAMES), K)`` array whose last row is left 0."""
    ratio = terms["ratio"]
    v_loss = terms["v_err"] if config.value_loss == "sb3" else 0.5 * terms["v_err"]
    rows = (-terms["surr"], v_loss, entropy, (ratio - 1) - terms["log_ratio"],
            ((ratio - 1).abs() > config.clip))  # fmt: skip
    out = np.zeros((len(STAT_NAMES), ratio.shape[0]))
    for i, term in enumerate(rows):
        out[i] = row_mean(term.detach().double().numpy())
    return out
