"""Generalised advantage estimation with time limits treated as terminal (physics §9.2)."""

from __future__ import annotations

import torch


def gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    next_value: torch.Tensor,
    gamma: float,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Advantages and returns for rollouts laid out ``(T, ...)``.

    ``dones[t]`` is true when the episode ended at step t (termination or truncation alike):
    it cuts the bootstrap from step t + 1. ``next_value`` is the value of the observation after
    the last step. Returns ``(advantages, returns)``, both shaped like ``rewards``.
    """
    T = rewards.shape[0]
    adv = torch.zeros_like(rewards)
    last = torch.zeros_like(next_value)
    for t in reversed(range(T)):
        v_next = next_value if t == T - 1 else values[t + 1]
        mask = 1.0 - dones[t].to(rewards.dtype)
        delta = rewards[t] + gamma * v_next * mask - values[t]
        last = delta + gamma * lam * mask * last
        adv[t] = last
    return adv, adv + values
