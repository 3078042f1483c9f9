"""MorphVAE's search loop as an ask / select / commit object, like ``morph_evolve.Population``.

Each generation proposes ``N`` bodies never evaluated in the run (no survivors carry over:
``G = ceil(budget / N)`` generations): bodies drawn from the VAE that are connected, have an
actuator and are new, up to ``max_draws`` draws, the rest from morph-evolve's random sampler.
After the generation is evaluated, the VAE is refit on the pool of every body evaluated so
far: each step draws ``min(pool / 2, 50)`` bodies with replacement with probabilities
``softmax(tau * fitness)``; the steps per generation rise linearly from 50 to 250; Adam (lr
1e-4, betas 0.95 / 0.999) keeps its state across generations. With ``explore_rate > 0`` a
proposal is *exploration* when it shares fewer than ``similarity`` of its cells with every
pooled body, and generation g takes ``ceil(N * explore_rate * (G - g - 1) / (G - 1))`` of
them (the rest *exploitation*), topped up from the random sampler.

``select(fitness)`` is a tentative selection for schedules that need one (AdaControl): the
bodies the refit would weight most, i.e. the top ``k`` by fitness, with ``k`` from the GA's
survival schedule (60 % falling to 8 % for 25 bodies). ``commit`` records them; they are not
kept for the next generation.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch

import morph_evolve as me
from morph_vae.model import BodyVAE, one_hot


@dataclass(frozen=True)
class MorphVAEConfig:
    """MorphVAE's settings; the defaults are the original's first variant (tau 1.5, no
    exploration split). The second variant: ``tau=0.7, explore_rate=0.5``."""

    population_size: int = 25
    """N: new bodies per generation."""
    max_evaluations: int = 1000
    """Distinct bodies evaluated in the run (the budget)."""
    shape: tuple[int, int] = (5, 5)
    """Body grid shape."""
    tau: float = 1.5
    """Inverse temperature of the fitness-weighted refit: probabilities softmax(tau * f)."""
    explore_rate: float = 0.0
    """Share of exploration proposals at the first generation after the initial one (falls
    linearly to 0 at the last)."""
    similarity: float = 0.75
    """A proposal sharing fewer than this fraction of cells with every pooled body explores."""
    max_draws: int = 400
    """Bodies drawn from the VAE per generation before the random sampler fills the rest."""
    steps_first: int = 50
    """Refit steps after the first generation."""
    steps_last: int = 250
    """Refit steps after the last generation (linear in between)."""
    batch_cap: int = 50
    """Largest refit batch (``min(pool / 2, batch_cap)``)."""
    lr: float = 1e-4
    """Adam learning rate."""
    betas: tuple[float, float] = (0.95, 0.999)
    """Adam betas."""
    survival_start: float = 0.6
    """Tentative selection: the GA's survival fraction at the start."""
    min_survivors: int = 2
    """Tentative selection: the GA's floor on survivors."""

    def __post_init__(self) -> None:
        self.ga_config()  # population, budget and survivors are checked as for the GA
        if not self.tau >= 0:
            raise ValueError(f"tau must be >= 0, got {self.tau}")
        if not 0 <= self.explore_rate <= 1:
            raise ValueError(f"explore_rate must be in [0, 1], got {self.explore_rate}")
        if not 0 <= self.similarity <= 1:
            raise ValueError(f"similarity must be in [0, 1], got {self.similarity}")
        if self.max_draws < 0 or self.steps_first < 0 or self.steps_last < 0:
            raise ValueError("max_draws, steps_first and steps_last must be >= 0")

    def ga_config(self) -> me.GAConfig:
        """The GA settings this search shares: population, budget, shape, survival."""
        return me.GAConfig(
            population_size=self.population_size,
            max_evaluations=self.max_evaluations,
            shape=self.shape,
            survival_start=self.survival_start,
            min_survivors=self.min_survivors,
        )

    @property
    def generations(self) -> int:
        return math.ceil(self.max_evaluations / self.population_size)


@dataclass
class Proposal:
    """Where one generation's bodies came from."""

    generation: int
    from_vae: int = 0
    from_sampler: int = 0
    draws: int = 0
    explorations: int = 0
    exploitations: int = 0


@contextmanager
def _one_thread() -> Iterator[None]:
    """torch on one thread while the VAE computes: results must not depend on the cores."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def refit_steps(generation: int, generations: int, first: int = 50, last: int = 250) -> int:
    """Refit steps after ``generation`` (0-based): ``first`` rising linearly to ``last``."""
    if generations <= 1:
        return first
    return int((generations - generation - 1) / (generations - 1) * (first - last) + last)


def exploration_quota(n: int, rate: float, generation: int, generations: int) -> int:
    """Explorations of ``generation``: ``ceil(n * rate * (G - g - 1) / (G - 1))``, 0 in the
    first generation (nothing to compare with yet)."""
    if generation == 0 or generations <= 1 or rate == 0:
        return 0
    return math.ceil(n * rate * (generations - generation - 1) / (generations - 1))


def refit_weights(fitness: np.ndarray, tau: float) -> np.ndarray:
    """``softmax(tau * fitness)``, stable; bodies without a finite fitness get weight 0
    (uniform if none has one)."""
    f = np.asarray(fitness, dtype=np.float64)
    finite = np.isfinite(f)
    if not finite.any():
        return np.full(f.size, 1.0 / f.size)
    z = np.where(finite, tau * (f - f[finite].max()), -np.inf)
    w = np.exp(z)
    return w / w.sum()


class MorphVAESearch(me.Population):
    """MorphVAE as ``ask()`` / ``select(fitness)`` / ``commit(survivors, fitness)``, with
    ``tell(fitness)`` for the plain loop: morph-evolve's ``Population`` (bookkeeping, checks,
    tentative selection) with MorphVAE's first generation and offspring."""

    def __init__(self, config: MorphVAEConfig | None = None, seed: int | None = None) -> None:
        self.vae = config or MorphVAEConfig()
        seeds = np.random.SeedSequence(seed).generate_state(2)
        self.generator = torch.Generator().manual_seed(int(seeds[1]))
        with torch.random.fork_rng(devices=[]), _one_thread():
            torch.manual_seed(int(seeds[1]))  # parameter init, without touching global state
            self.model = BodyVAE(cells=int(np.prod(self.vae.shape)))
        self.optimizer = torch.optim.Adam(
            self.model.parameters(), lr=self.vae.lr, betas=self.vae.betas
        )
        self.proposals: list[Proposal] = []
        self.losses: list[list[float]] = []  # refit losses after each generation
        super().__init__(self.vae.ga_config(), seed=int(seeds[0]))

    # ------------------------------------------------------------------ proposals
    def _initial(self) -> None:
        self._propose()

    def _offspring(self, keep: list[me.Member]) -> None:
        """No survivor carries over: refit on every evaluated body, then propose N new."""
        self.members = []
        self._refit(self.generation - 1)
        self._propose()

    def _pool_onehot(self) -> torch.Tensor:
        bodies = [self.history[i].body.reshape(-1) for i in sorted(self.fitness)]
        return one_hot(torch.as_tensor(np.array(bodies)))

    def _propose(self) -> None:
        c = self.vae
        n = min(c.population_size, c.max_evaluations - self.evaluations)
        quota = exploration_quota(n, c.explore_rate, self.generation, c.generations)
        split = c.explore_rate > 0 and self.generation > 0
        record = Proposal(self.generation)
        pool = self._pool_onehot() if split else None
        with _one_thread():
            while len(self.members) < n and record.draws < c.max_draws:
                batch = self.model.sample(c.population_size, self.generator)
                record.draws += c.population_size
                for flat in batch.numpy():
                    if len(self.members) == n:
                        break
                    body = flat.reshape(c.shape).astype(np.int64)
                    if not me.is_valid_body(body) or me.body_hash(body) in self.seen:
                        continue
                    if split:
                        shared = (one_hot(torch.as_tensor(flat[None])) @ pool.T) / flat.size
                        explores = bool((shared < c.similarity).all())
                        if explores and record.explorations < quota:
                            record.explorations += 1
                        elif not explores and record.exploitations < n - quota:
                            record.exploitations += 1
                        else:
                            continue
                    record.from_vae += 1
                    self._add(body, None)
        tries = 0
        while len(self.members) < n:
            body = me.sample_body(c.shape, self.rng)
            tries += 1
            if me.body_hash(body) in self.seen:
                if tries > 100_000:
                    raise RuntimeError("the random sampler found no new design in 1e5 tries")
                continue
            record.from_sampler += 1
            if split and record.explorations < quota:
                record.explorations += 1
            self._add(body, None)
        self.proposals.append(record)

    def _refit(self, generation: int) -> None:
        """Fitness-weighted refit after ``generation`` was evaluated."""
        c = self.vae
        ids = sorted(self.fitness)
        weights = refit_weights(np.array([self.fitness[i] for i in ids]), c.tau)
        batch = max(1, min(int(len(ids) * 0.5), c.batch_cap))
        pool = self._pool_onehot()
        losses = []
        with _one_thread():
            for _ in range(refit_steps(generation, c.generations, c.steps_first, c.steps_last)):
                pick = self.rng.choice(len(ids), size=batch, replace=True, p=weights)
                loss = self.model.loss(pool[torch.as_tensor(pick)], self.generator)
                self.optimizer.zero_grad()
                loss.backward()
                self.optimizer.step()
                losses.append(float(loss.detach()))
        self.losses.append(losses)

    # ------------------------------------------------------------------ inspection
    def sample(self, n: int, seed: int = 0) -> np.ndarray:
        """``n`` raw draws from the current model (valid or not), ``(n, *shape)`` int64; uses
        its own generator, so it does not change the search."""
        with _one_thread():
            out = self.model.sample(n, torch.Generator().manual_seed(seed))
        return out.numpy().reshape(n, *self.vae.shape).astype(np.int64)


__all__ = [
    "MorphVAEConfig",
    "MorphVAESearch",
    "Proposal",
    "exploration_quota",
    "refit_steps",
    "refit_weights",
]
