"""One PPO iteration's update of K controllers: epochs of shuffled minibatches, one batched
backward pass each, then per-controller gradient clipping and Adam (physics §9.2-9.3)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from ppo_lite.losses import losses_of, minibatch_stats, ppo_terms, row_var
from ppo_lite.policy import actor_critic, log_prob_entropy
from ppo_lite.stats import STAT_NAMES

ADAM_BETAS = (0.9, 0.999)  # torch.optim.Adam's defaults, as v1 used them


@dataclass
class Rollout:
    """One iteration's samples, ``(T, K, E, ...)``: the normalised observations the policy
    saw, its actions and their log-probabilities, the critic's values, the (normalised)
    rewards and whether each step ended an episode."""

    observations: torch.Tensor
    actions: torch.Tensor
    log_probs: torch.Tensor
    values: torch.Tensor
    rewards: torch.Tensor
    dones: torch.Tensor


class Adam:
    """Adam with one step count and learning rate per controller, after torch.optim.Adam's
    formula, preceded by per-controller gradient-norm clipping."""

    def __init__(self, params: dict[str, torch.Tensor]) -> None:
        count = next(iter(params.values())).shape[0]
        self.first_moment = {name: torch.zeros_like(p) for name, p in params.items()}
        self.second_moment = {name: torch.zeros_like(p) for name, p in params.items()}
        self.steps = np.zeros(count, dtype=np.int64)

    def clip_and_step(self, params: dict, lr: np.ndarray, max_grad_norm: float, eps: float):
        """Scale each controller's gradient to norm <= ``max_grad_norm``, then one Adam step."""
        K = len(self.steps)
        with torch.no_grad():
            sq = torch.zeros(K)
            for p in params.values():
                sq += (p.grad.reshape(K, -1) ** 2).sum(dim=1)
            coef = torch.clamp(max_grad_norm / (sq.sqrt() + 1e-6), max=1.0)
            self.steps += 1
            b1, b2 = ADAM_BETAS
            bc1 = torch.as_tensor(1 - b1**self.steps, dtype=torch.float32)
            bc2 = torch.as_tensor(1 - b2**self.steps, dtype=torch.float32)
            lr_t = torch.as_tensor(lr, dtype=torch.float32)
            for name, p in params.items():
                shape = (K,) + (1,) * (p.dim() - 1)
                g = p.grad * coef.reshape(shape)
                m, v = self.first_moment[name], self.second_moment[name]
                m.mul_(b1).add_(g, alpha=1 - b1)
                v.mul_(b2).addcmul_(g, g, value=1 - b2)
                denom = (v.sqrt() / bc2.sqrt().reshape(shape)).add_(eps)
                p.sub_((lr_t / bc1).reshape(shape) * m / denom)


def ppo_update(
    params: dict,
    adam: Adam,
    rollout: Rollout,
    advantages: torch.Tensor,
    returns: torch.Tensor,
    lr: np.ndarray,
    config,
    generators: Sequence[torch.Generator],
    act_mask: torch.Tensor,
) -> np.ndarray:
    """The iteration's ``epochs x minibatches`` updates; returns the diagnostics of
    :data:`STAT_NAMES` as a ``(6, K)`` array (computed aside, changing nothing)."""
    c = config
    T, K, E = rollout.rewards.shape
    N = T * E

    def flat(x):  # (T, K, E, ...) -> (K, T * E, ...)
        return x.transpose(0, 1).reshape(K, N, *x.shape[3:])

    obs, act = flat(rollout.observations), flat(rollout.actions)
    old_logp, old_v = flat(rollout.log_probs), flat(rollout.values)
    adv, ret = flat(advantages), flat(returns)
    if c.advantage_norm == "batch":
        adv = (adv - adv.mean(dim=1, keepdim=True)) / (adv.std(dim=1, keepdim=True) + 1e-5)
    mb = N // c.minibatches
    rows = torch.arange(K)[:, None]
    sums = np.zeros((len(STAT_NAMES), K))
    for _ in range(c.epochs):
        perm = torch.stack([torch.randperm(N, generator=g) for g in generators])
        for m in range(c.minibatches):
            idx = perm[:, m * mb : (m + 1) * mb]
            mean, logstd, value = actor_critic(params, obs[rows, idx])
            logp, ent = log_prob_entropy(mean, logstd, act[rows, idx], act_mask)
            adv_mb = adv[rows, idx]
            if c.advantage_norm == "minibatch":
                adv_mb = (adv_mb - adv_mb.mean(dim=1, keepdim=True)) / (
                    adv_mb.std(dim=1, keepdim=True) + 1e-8
                )
            terms = ppo_terms(logp, old_logp[rows, idx], adv_mb, value, old_v[rows, idx],
                              ret[rows, idx], c.clip, c.value_loss)  # fmt: skip
            action_loss, value_loss, entropy = losses_of(terms, ent, c.value_loss)
            loss = value_loss * c.value_coef + action_loss - entropy * c.entropy_coef
            with torch.no_grad():
                sums += minibatch_stats(terms, ent, c)
            for p in params.values():
                p.grad = None
            loss.sum().backward()  # controllers' parameters are disjoint slices
            adam.clip_and_step(params, lr, c.max_grad_norm, c.adam_eps)
    sums[:5] /= c.epochs * c.minibatches
    ret64, val64 = ret.double().numpy(), old_v.double().numpy()
    var_ret = row_var(ret64)
    with np.errstate(divide="ignore", invalid="ignore"):
        explained = 1 - row_var(ret64 - val64) / var_ret
    sums[5] = np.where(var_ret > 0, explained, math.nan)
    return sums
