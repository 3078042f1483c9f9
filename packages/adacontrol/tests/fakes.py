"""A fake trainer with analytic learning curves A * tanh(alpha * C / C*) evaluated every 50."""

from __future__ import annotations

import numpy as np


class FakeTrainer:
    """Member ``m`` learns along ``A[m] * tanh(alpha[m] * C / 3000)``; records every call."""

    def __init__(self, params, every: int = 50, c_star: float = 3000.0):
        self.params = params  # callable: member id -> (A, alpha)
        self.every, self.c_star = every, c_star
        self.budget: dict = {}
        self.calls: list = []

    def train(self, members, budget):
        self.calls.append((tuple(members), budget))
        for m in members:
            self.budget[m] = max(self.budget.get(m, -1), budget)

    def curve(self, member):
        top = self.budget.get(member, -1)
        it = np.arange(self.every, top + 1, self.every, dtype=float)
        A, alpha = self.params(member)
        return it, A * np.tanh(alpha * it / self.c_star)
