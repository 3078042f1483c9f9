"""EvoGym's generational GA as an ask/tell object (physics §8.3), with lineage and no repeats."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from morph_evolve.bodies import body_hash, mutate, sample_body
from morph_evolve.schedule import survivor_count


@dataclass(frozen=True)
class GAConfig:
    """Hyper-parameters of the GA; EvoGym's values are the defaults (paper: P = 25, E = 1000)."""

    population_size: int = 25
    """P: bodies per generation (survivors + children)."""
    max_evaluations: int = 1000
    """E: distinct bodies evaluated in the run, the initial population included."""
    shape: tuple[int, int] = (5, 5)
    """Body grid shape."""
    mutation_rate: float = 0.1
    """Per-cell redraw probability of one mutation attempt."""
    mutation_attempts: int = 50
    """Attempts (accumulating) before a mutation gives up."""
    survival_start: float = 0.6
    """Survival fraction at the start; it falls linearly to 0 with evaluations."""
    min_survivors: int = 2
    """Floor on survivors (with P = 25 the paper's 60 % -> 8 %)."""
    max_child_tries: int = 100_000
    """Mutations tried for one new child before the design space is declared exhausted."""

    def __post_init__(self) -> None:
        if self.population_size < 1:
            raise ValueError(f"population_size must be >= 1, got {self.population_size}")
        if self.max_evaluations < max(2, self.population_size):
            raise ValueError(
                f"max_evaluations ({self.max_evaluations}) must be >= population_size "
                f"({self.population_size}) and >= 2"
            )
        if not 1 <= self.min_survivors <= self.population_size:
            raise ValueError(
                f"min_survivors must be in [1, population_size], got {self.min_survivors}"
            )
        if not 0.0 <= self.mutation_rate <= 1.0:
            raise ValueError(f"mutation_rate must be in [0, 1], got {self.mutation_rate}")
        if not 0.0 < self.survival_start <= 1.0:
            raise ValueError(f"survival_start must be in (0, 1], got {self.survival_start}")


@dataclass(frozen=True)
class Member:
    """One body of the run: ``id`` is unique and increasing, ``parent_id`` None if sampled."""

    id: int
    body: np.ndarray = field(repr=False)
    parent_id: int | None
    generation: int
    hash: str


class Population:
    """The GA as ``ask()`` / ``tell(fitness)``, or ``ask()`` / ``select`` / ``commit``.

    ``ask()`` returns the members of the current generation that have no fitness yet (the
    new bodies; never a design seen before in the run). ``tell(fitness)`` records their
    fitness and applies EvoGym's rule: survivors keep the fitness they had. For schedules that
    re-evaluate survivors (AdaControl), ``select(fitness)`` is a pure tentative selection over
    all current members and ``commit(survivors, fitness)`` applies one.
    """

    def __init__(self, config: GAConfig | None = None, seed: int | None = None) -> None:
        self.config = config or GAConfig()
        self.rng = np.random.default_rng(seed)
        self.generation = 0
        self.evaluations = 0
        self.members: list[Member] = []
        self.fitness: dict[int, float] = {}
        self.history: dict[int, Member] = {}
        self.seen: set[str] = set()
        self.survivor_history: list[list[int]] = []
        self._asked = False
        self._done = False
        self._initial()

    def _initial(self) -> None:
        """The first generation: random valid bodies (physics §8.1). Searches that propose their
        first generation otherwise (MorphVAE) override this."""
        while len(self.members) < self.config.population_size:
            body = sample_body(self.config.shape, self.rng)
            self._add(body, None)

    # -- bookkeeping
    def _add(self, body: np.ndarray, parent: int | None) -> bool:
        key = body_hash(body)
        if key in self.seen:
            return False
        member = Member(len(self.history), body, parent, self.generation, key)
        self.seen.add(key)
        self.history[member.id] = member
        self.members.append(member)
        self.evaluations += 1
        return True

    @property
    def done(self) -> bool:
        """The evaluation budget is spent and the last generation has been told."""
        return self._done

    @property
    def n_survivors(self) -> int:
        """How many members survive this generation's selection (physics §8.3)."""
        c = self.config
        return survivor_count(
            self.evaluations,
            c.max_evaluations,
            len(self.members),
            c.survival_start,
            min(c.min_survivors, len(self.members)),
        )

    def lineage(self, member_id: int) -> list[Member]:
        """The member and its ancestors, newest first."""
        out, mid = [], member_id
        while mid is not None:
            out.append(self.history[mid])
            mid = self.history[mid].parent_id
        return out

    # -- ask / tell
    def ask(self) -> list[Member]:
        """Members of this generation still to be evaluated, in population order."""
        if self._done:
            raise RuntimeError("the run is done: the evaluation budget is spent")
        if self._asked:
            raise RuntimeError("ask() called twice: tell() or commit() the last generation first")
        self._asked = True
        return [m for m in self.members if m.id not in self.fitness]

    def _check(self, values: ArrayLike, n: int, what: str) -> np.ndarray:
        arr = np.asarray(values, dtype=np.float64)
        if arr.shape != (n,):
            raise ValueError(f"{what} must have {n} entries, got shape {arr.shape}")
        if np.isnan(arr).any():
            raise ValueError(f"{what} must not contain NaN")
        return arr

    def select(self, fitness: ArrayLike) -> np.ndarray:
        """Indices into ``members`` of the survivors for ``fitness`` of every current member.

        Pure: the top ``n_survivors`` by fitness, ties broken by population order.
        """
        f = self._check(fitness, len(self.members), "fitness")
        return np.sort(np.argsort(-f, kind="stable")[: self.n_survivors])

    def tell(self, fitness: ArrayLike) -> None:
        """Fitness of the members ``ask()`` returned, then EvoGym's selection and offspring."""
        if not self._asked:
            raise RuntimeError("tell() before ask()")
        asked = [m for m in self.members if m.id not in self.fitness]
        f = self._check(fitness, len(asked), "fitness")
        for m, v in zip(asked, f, strict=True):
            self.fitness[m.id] = float(v)
        full = np.array([self.fitness[m.id] for m in self.members])
        self.commit(self.select(full), full)

    def commit(self, survivors: ArrayLike, fitness: ArrayLike) -> None:
        """Keep ``survivors`` (indices into ``members``) with ``fitness`` of every member as
        their recorded fitness, and fill the population with new children (physics §8.3 step 5)."""
        if not self._asked:
            raise RuntimeError("commit() before ask()")
        f = self._check(fitness, len(self.members), "fitness")
        idx = np.asarray(survivors, dtype=np.int64)
        if idx.ndim != 1 or idx.size == 0 or len(set(idx.tolist())) != idx.size:
            raise ValueError(f"survivors must be distinct member indices, got {survivors!r}")
        if idx.min() < 0 or idx.max() >= len(self.members):
            raise ValueError(f"survivor index out of range 0..{len(self.members) - 1}")
        for m, v in zip(self.members, f, strict=True):
            self.fitness[m.id] = float(v)
        order = idx[np.argsort(-f[idx], kind="stable")]  # survivors best first
        keep = [self.members[i] for i in order]
        self.survivor_history.append([m.id for m in keep])
        self._asked = False
        c = self.config
        if self.evaluations >= c.max_evaluations:
            self.members = keep
            self._done = True
            return
        self.generation += 1
        self.members = list(keep)
        self._offspring(keep)

    def _offspring(self, keep: list[Member]) -> None:
        """Fill the population with mutated children of the survivors ``keep`` (best first).
        Searches that propose children otherwise (LASeR) override this."""
        self._mutated_children(keep)

    def _mutated_children(self, keep: list[Member]) -> None:
        """EvoGym's offspring: a uniformly drawn survivor, mutated, kept if new (physics §8.3)."""
        c = self.config
        tries = 0
        while len(self.members) < c.population_size and self.evaluations < c.max_evaluations:
            parent = keep[int(self.rng.integers(len(keep)))]
            child = mutate(parent.body, self.rng, c.mutation_rate, c.mutation_attempts)
            tries += 1
            if child is not None:
                self._add(child, parent.id)
            if tries > c.max_child_tries:
                raise RuntimeError(
                    f"no new design found in {c.max_child_tries} mutations: the survivors' "
                    "neighbourhood is exhausted"
                )
