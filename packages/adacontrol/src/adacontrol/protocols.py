"""The two small interfaces a schedule talks to (implemented by ppo-lite and morph-evolve
adapters in the orchestrator, and by fakes in the tests)."""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class CurveTrainer(Protocol):
    """Trains controllers of population members and reports their learning curves."""

    def train(self, members: Sequence[Hashable], budget: int) -> None:
        """Make each member's controller complete training up to iteration ``budget``
        (members already past it are left alone)."""
        ...

    def curve(self, member: Hashable) -> tuple[np.ndarray, np.ndarray]:
        """``(iterations, returns)`` of every evaluation of the member so far."""
        ...


@runtime_checkable
class Evolver(Protocol):
    """A generational evolver with tentative selection (morph_evolve.Population)."""

    members: list

    def ask(self) -> list:
        """Members of this generation that need evaluation."""
        ...

    def select(self, fitness: Sequence[float]) -> np.ndarray:
        """Pure: survivor indices into ``members`` for a fitness of every member."""
        ...

    def commit(self, survivors: Sequence[int], fitness: Sequence[float]) -> None:
        """Apply a selection and produce the next generation."""
        ...
