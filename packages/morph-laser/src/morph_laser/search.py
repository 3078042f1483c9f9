"""LASeR (Song et al., ICLR 2025): EvoGym's GA whose offspring come from a chat model.

Survivors are chosen as in the GA (morph-evolve). The offspring of the first
``warmup_generations`` generations are mutants, as in the GA; after that each new body comes
from the chat model, prompted with the best evaluated designs and their fitness (ascending)
and asked for a design reaching ``target_factor`` x the best fitness. With probability
``reflect_probability`` a proposal is checked for similarity: one sharing more than
``similar_voxels`` of its 25 voxels with an evaluated body is sent back (an analysis, then a
revised design changing at most 3 voxels). At most ``calls_per_generation`` model calls per
generation; mutants fill what the model did not. An answer that cannot be parsed, an
invalid body, a repeat or a failed call is counted in the generation's :class:`LaserLog` and
replaced, never an exception.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

import morph_evolve as me
from morph_laser import prompts
from morph_laser.chat import ChatError
from morph_laser.parse import parse_grid

Chat = Callable[[list[dict], dict], str]
"""``chat(messages, params) -> answer text``; raises :class:`ChatError` when it fails."""


@dataclass(frozen=True)
class LaserConfig:
    """LASeR's settings; the defaults are the original's."""

    task: str
    """The task the prompts describe (``Walker-v0``, ``Carrier-v0``, ...)."""
    task_text: str = ""
    """The prompt's sentence on the task; empty: LASeR's own words, which exist for
    Walker-v0, Carrier-v0, Pusher-v0 and BridgeWalker-v0."""
    warmup_generations: int = 4
    """Generations whose offspring are GA mutants."""
    calls_per_generation: int = 200
    """Model calls per generation (proposals and reflections) before mutants fill the rest."""
    target_factor: float = 1.2
    """Asked fitness: the best so far plus (factor - 1) x its magnitude (1.2 x best if > 0)."""
    reflect_probability: float = 0.4
    """Share of valid new proposals checked for similarity."""
    similar_voxels: int = 20
    """A proposal sharing more voxels than this with an evaluated body is sent back."""
    params: dict = field(
        default_factory=lambda: {
            "temperature": 1.5,
            "top_p": 0.8,
            "presence_penalty": 1.1,
            "max_tokens": 1024,
        }
    )
    """Sampling parameters of a proposal."""
    reflect_params: dict = field(
        default_factory=lambda: {
            "temperature": 0.7,
            "top_p": 0.8,
            "presence_penalty": 1.1,
            "max_tokens": 1024,
        }
    )
    """Sampling parameters of the reflection calls."""

    def __post_init__(self) -> None:
        prompts.task_words(self.task, self.task_text)  # a ValueError when there are none
        if self.warmup_generations < 0 or self.calls_per_generation < 0:
            raise ValueError("warmup_generations and calls_per_generation must be >= 0")
        if not 0 <= self.reflect_probability <= 1:
            raise ValueError("reflect_probability must be in [0, 1]")


@dataclass
class LaserLog:
    """What one generation's proposals cost and gave."""

    generation: int
    calls: int = 0
    from_model: int = 0
    from_mutation: int = 0
    unparsable: int = 0
    invalid: int = 0
    repeats: int = 0
    too_similar: int = 0
    reflected: int = 0
    failed_calls: int = 0


class LaserSearch(me.Population):
    """The GA of morph-evolve with LASeR's offspring; ``chat`` answers the model calls."""

    def __init__(
        self, ga: me.GAConfig, laser: LaserConfig, chat: Chat, seed: int | None = None
    ) -> None:
        self.laser = laser
        self.chat = chat
        self.logs: list[LaserLog] = []
        super().__init__(ga, seed=seed)

    def target(self) -> float:
        best = max(self.fitness.values())
        return best + (self.laser.target_factor - 1.0) * abs(best)

    def _shots(self) -> list[tuple[np.ndarray, float]]:
        """The best evaluated designs (as many as this generation's survivors)."""
        ranked = sorted(self.fitness, key=lambda i: (-self.fitness[i], i))
        return [(self.history[i].body, self.fitness[i]) for i in ranked[: len(self.members)]]

    def _call(self, log: LaserLog, messages: list[dict], params: dict) -> str | None:
        if log.calls >= self.laser.calls_per_generation:
            return None
        log.calls += 1
        try:
            return self.chat(messages, dict(params))
        except ChatError:
            log.failed_calls += 1
            return None

    def _read(self, log: LaserLog, answer: str | None):
        """A new valid body from an answer, or None (counted)."""
        if answer is None:
            return None
        grid = parse_grid(answer, self.config.shape)
        if grid is None:
            log.unparsable += 1
            return None
        if not me.is_valid_body(grid):
            log.invalid += 1
            return None
        if me.body_hash(grid) in self.seen:
            log.repeats += 1
            return None
        return grid

    def _offspring(self, keep: list[me.Member]) -> None:
        if self.generation <= self.laser.warmup_generations or not self.fitness:
            self._mutated_children(keep)
            return
        c, laser = self.config, self.laser
        log = LaserLog(self.generation)
        pool = np.array([self.history[i].body.ravel() for i in sorted(self.fitness)])
        user = prompts.user_prompt(laser.task, self._shots(), self.target(), laser.task_text,
                                   tuple(c.shape))  # fmt: skip
        messages = [{"role": "system", "content": prompts.system_prompt(tuple(c.shape))},
                    {"role": "user", "content": user}]  # fmt: skip
        while (
            len(self.members) < c.population_size
            and self.evaluations < c.max_evaluations
            and log.calls < laser.calls_per_generation
        ):
            answer = self._call(log, messages, laser.params)
            grid = self._read(log, answer)
            if grid is None:
                continue
            checked = self.rng.random() < laser.reflect_probability  # drawn for every one
            if checked and (pool == grid.ravel()).sum(axis=1).max() > laser.similar_voxels:
                log.too_similar += 1
                grid = self._reflect(log, messages, answer, pool)
                if grid is None:
                    continue
                log.reflected += 1
            self._add(grid, None)
            log.from_model += 1
        before = len(self.members)
        self._mutated_children(keep)
        log.from_mutation = len(self.members) - before
        self.logs.append(log)

    def _reflect(self, log: LaserLog, messages: list[dict], answer: str, pool: np.ndarray):
        """Ask for a revision of a too-similar design (analysis, then the design)."""
        talk = [*messages[1:], {"role": "assistant", "content": answer},
                {"role": "user", "content": prompts.REFLECT}]  # fmt: skip
        analysis = self._call(log, talk, self.laser.reflect_params)
        if analysis is None:
            return None
        talk = [*talk, {"role": "assistant", "content": analysis},
                {"role": "user", "content": prompts.REFLECT_ANSWER}]  # fmt: skip
        grid = self._read(log, self._call(log, talk, self.laser.reflect_params))
        if grid is None or (pool == grid.ravel()).sum(axis=1).max() > self.laser.similar_voxels:
            return None
        return grid
