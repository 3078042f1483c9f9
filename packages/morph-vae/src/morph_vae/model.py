"""The variational auto-encoder over bodies (Song et al., AAAI 2024, MorphVAE).

A body is its 25 cells one-hot over the 5 materials (125 inputs). Latent ``h``: a 128-d
diagonal Gaussian. Encoder ``q(h | x)``: MLP 125 -> 128-128-128 -> (mean, scale). Prior
``p(h | task)``: a Gaussian whose mean and scale an MLP 128 -> 128-128-128 -> (mean, scale)
computes from a learned 128-d task embedding (the original trains several tasks jointly from
one-hot task codes; a run here has one task, so the embedding is a single learned vector and
the prior a learned Gaussian). Decoder ``p(x | h)``: MLP 128 -> 128-128-128 -> 125 logits,
one categorical per cell. Loss: the negative ELBO, ``-E_q[log p(x | h)] + KL(q || p)`` with
one reparameterised sample and the KL of two diagonal Gaussians in closed form.
"""

from __future__ import annotations

import torch
from torch import nn

MATERIALS = 5
CELLS = 25
LATENT = 128
HIDDEN = (128, 128, 128)


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class Gaussian(nn.Module):
    """An MLP whose output is split into a mean and a positive scale (``exp``)."""

    def __init__(self, inputs: int, latent: int = LATENT) -> None:
        super().__init__()
        self.net = _mlp([inputs, *HIDDEN, 2 * latent])
        self.latent = latent

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.net(x)
        return out[..., : self.latent], torch.exp(out[..., self.latent :])


class BodyVAE(nn.Module):
    """Encoder, task-conditioned prior and decoder of MorphVAE for one task."""

    def __init__(self, cells: int = CELLS, materials: int = MATERIALS) -> None:
        super().__init__()
        self.cells, self.materials = cells, materials
        self.encoder = Gaussian(cells * materials)
        self.task_embedding = nn.Parameter(torch.randn(LATENT))
        self.prior = Gaussian(LATENT)
        self.decoder = _mlp([LATENT, *HIDDEN, cells * materials])

    def prior_params(self, n: int) -> tuple[torch.Tensor, torch.Tensor]:
        mean, scale = self.prior(self.task_embedding)
        return mean.expand(n, -1), scale.expand(n, -1)

    def logits(self, h: torch.Tensor) -> torch.Tensor:
        """``(n, cells, materials)`` decoder logits."""
        return self.decoder(h).reshape(-1, self.cells, self.materials)

    def elbo_terms(
        self, onehot: torch.Tensor, generator: torch.Generator
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per body: the reconstruction negative log-likelihood ``-log p(x | h)`` at one
        reparameterised ``h ~ q(h | x)``, and ``KL(q(h | x) || p(h))`` in closed form."""
        mean_q, scale_q = self.encoder(onehot)
        noise = torch.randn(mean_q.shape, generator=generator)
        h = mean_q + scale_q * noise
        logp = torch.log_softmax(self.logits(h), dim=-1)
        target = onehot.reshape(-1, self.cells, self.materials)
        nll = -(logp * target).sum(dim=(1, 2))
        mean_p, scale_p = self.prior_params(onehot.shape[0])
        kl = (
            torch.log(scale_p / scale_q)
            + (scale_q**2 + (mean_q - mean_p) ** 2) / (2 * scale_p**2)
            - 0.5
        ).sum(dim=1)
        return nll, kl

    def loss(self, onehot: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """Mean negative ELBO over a batch of one-hot bodies ``(n, cells * materials)``."""
        nll, kl = self.elbo_terms(onehot, generator)
        return (nll + kl).mean()

    @torch.no_grad()
    def sample(self, n: int, generator: torch.Generator) -> torch.Tensor:
        """``n`` bodies drawn from the generative model: ``(n, cells)`` int64 materials."""
        mean, scale = self.prior_params(n)
        h = mean + scale * torch.randn(mean.shape, generator=generator)
        probs = torch.softmax(self.logits(h), dim=-1).reshape(-1, self.materials)
        return torch.multinomial(probs, 1, generator=generator).reshape(n, self.cells)


def one_hot(bodies: torch.Tensor, materials: int = MATERIALS) -> torch.Tensor:
    """``(n, cells)`` int materials -> ``(n, cells * materials)`` float32 one-hot."""
    return nn.functional.one_hot(bodies.long(), materials).reshape(bodies.shape[0], -1).float()
