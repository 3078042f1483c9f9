"""The stacked actor-critic MLPs of K controllers (physics §9.4): their parameters, their
forward passes and the Gaussian policy's log-probabilities.

Parameters are ``(K, ...)`` tensors padded to the largest observation and action sizes;
each controller's unpadded block is initialised on its own shapes with its own generator, so
padding changes no controller's numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch

LOG_SQRT_2PI = 0.5 * math.log(2 * math.pi)
WEIGHTS = ("a1", "a2", "am", "c1", "c2", "co")
BIASES = ("ab1", "ab2", "abm", "cb1", "cb2", "cbo")


def init_params(
    obs_dims: np.ndarray,
    action_dims: np.ndarray,
    obs_size: int,
    action_size: int,
    config,
    generators: Sequence[torch.Generator],
) -> dict[str, torch.Tensor]:
    """Orthogonal init per controller on its unpadded shapes (gain sqrt 2 for hidden layers,
    ``config.actor_head_gain`` / ``critic_head_gain`` for the heads), zero biases, log-std 0."""
    K, D, A, H = len(obs_dims), obs_size, action_size, config.hidden
    shapes = {"a1": (D, H), "a2": (H, H), "am": (H, A), "c1": (D, H), "c2": (H, H), "co": (H, 1)}
    gains = {"a1": 2**0.5, "a2": 2**0.5, "am": config.actor_head_gain,
             "c1": 2**0.5, "c2": 2**0.5, "co": config.critic_head_gain}  # fmt: skip
    params = {name: torch.zeros((K, *shape)) for name, shape in shapes.items()}
    for k in range(K):
        d, a, gen = int(obs_dims[k]), int(action_dims[k]), generators[k]
        for name in WEIGHTS:
            rows, cols = shapes[name]
            rows = d if name in ("a1", "c1") else rows
            cols = a if name == "am" else cols
            weight = torch.empty(cols, rows)  # torch Linear layout (out, in)
            torch.nn.init.orthogonal_(weight, gain=gains[name], generator=gen)
            params[name][k, :rows, :cols] = weight.T
    for name, width in zip(BIASES, (H, H, A, H, H, 1), strict=True):
        params[name] = torch.zeros((K, 1, width))
    params["logstd"] = torch.zeros((K, 1, A))
    for tensor in params.values():
        tensor.requires_grad_(True)
    return params


def actor_critic(params: dict, obs: torch.Tensor):
    """Mean ``(K, N, A)``, log-std ``(K, 1, A)`` and value ``(K, N)`` for obs ``(K, N, D)``."""
    p = params
    h = torch.tanh(torch.bmm(obs, p["a1"]) + p["ab1"])
    h = torch.tanh(torch.bmm(h, p["a2"]) + p["ab2"])
    mean = torch.bmm(h, p["am"]) + p["abm"]
    v = torch.tanh(torch.bmm(obs, p["c1"]) + p["cb1"])
    v = torch.tanh(torch.bmm(v, p["c2"]) + p["cb2"])
    # The width-1 value head as multiply-and-sum: torch's bmm takes a matrix-vector path
    # for it whose rounding depends on K, and a controller must not depend on its batch.
    value = (v * p["co"].transpose(1, 2)).sum(-1) + p["cbo"][..., 0]
    return mean, p["logstd"], value


def log_prob_entropy(mean, logstd, actions, act_mask: torch.Tensor):
    """Log-probability ``(K, N)`` of ``actions`` under the diagonal Gaussian and its entropy,
    both summed over each controller's real action entries only (``act_mask``, ``(K, A)``)."""
    mask = act_mask[:, None, :].to(mean.dtype)
    z = (actions - mean) / torch.exp(logstd)
    logp = ((-0.5 * z * z - logstd - LOG_SQRT_2PI) * mask).sum(-1)
    ent = ((0.5 + LOG_SQRT_2PI + logstd) * mask).sum(-1)
    return logp, ent


def policy_mean_one_row(params: dict, obs: torch.Tensor) -> torch.Tensor:
    """The actor's mean ``(K, A)`` for one observation per controller ``(K, 1, D)``.

    Multiply-and-sum instead of ``bmm``: with a single row, torch's bmm takes
    matrix-vector paths whose rounding of the 64 -> A head depends on K (found with 3
    Walker bodies: a body's evaluation returns differed at 1e-7 with its batch-mates),
    and a controller must never depend on its batch."""
    h = obs[:, 0, :]
    for w, b in (("a1", "ab1"), ("a2", "ab2")):
        h = torch.tanh((h[:, :, None] * params[w]).sum(1) + params[b][:, 0])
    return (h[:, :, None] * params["am"]).sum(1) + params["abm"][:, 0]
