"""Control-learning schedules: how long each body trains before selection.

``FixedSchedule(C)`` (the paper's baselines), ``AdaControl`` (the paper's Algorithm 1) and
``FitControl`` (per-body budgets from fitness improvement, after Le Goff et al. 2024). Each
runs one generation against a :class:`CurveTrainer` and an :class:`Evolver` and returns a
:class:`GenerationRecord` of every decision it made.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import numpy as np

from adacontrol import mi
from adacontrol.protocols import CurveTrainer, Evolver

SURVIVOR_RULES = ("prefix", "evogym")


def fitness_at(trainer: CurveTrainer, member: Hashable, budget: int) -> float:
    """Best evaluation return at iterations <= ``budget`` (v1 fitness), ``-inf`` if none."""
    it, ret = trainer.curve(member)
    it, ret = np.asarray(it, dtype=float), np.asarray(ret, dtype=float)
    sel = ret[it <= budget]
    return float(sel.max()) if sel.size else -math.inf


def curve_prefix(trainer: CurveTrainer, member: Hashable, budget: int):
    """The part of a member's curve observed at iterations <= ``budget``."""
    it, ret = trainer.curve(member)
    it, ret = np.asarray(it, dtype=float), np.asarray(ret, dtype=float)
    keep = it <= budget
    return it[keep], ret[keep]


@dataclass(frozen=True)
class PseudoStep:
    """One tentative selection of AdaControl: budget, MI ratio, chosen survivors (ids)."""

    budget: int
    ratio: float
    survivors: tuple
    mean_alpha_survivors: float
    mean_alpha_population: float


@dataclass
class GenerationRecord:
    """What a schedule did in one generation."""

    schedule: str
    budgets: dict = field(default_factory=dict)  # member id -> iterations it was trained to
    fitness: dict = field(default_factory=dict)  # member id -> fitness used for selection
    alpha: dict = field(default_factory=dict)  # member id -> fitted MI at the final budget
    potential: dict = field(default_factory=dict)  # member id -> fitted A at the final budget
    status: dict = field(default_factory=dict)  # member id -> learncurve FitStatus value
    steps: list = field(default_factory=list)  # AdaControl's PseudoSteps
    survivors: tuple = ()
    iterations_trained: int = 0  # PPO iterations spent in this generation (all members)


def _check_rule(rule: str) -> str:
    if rule not in SURVIVOR_RULES:
        raise ValueError(f"survivor_rule must be one of {SURVIVOR_RULES}, got {rule!r}")
    return rule


class _Budgets:
    """Tracks how far each member has been trained, to count the iterations spent."""

    def __init__(self, trainer: CurveTrainer, known: dict):
        self.trainer, self.done, self.spent = trainer, known, 0

    def train(self, members: Sequence[Hashable], budget: int) -> None:
        need = [m for m in members if self.done.get(m, -1) < budget]
        if not need:
            return
        self.trainer.train(need, budget)
        for m in need:
            self.spent += budget - max(self.done.get(m, -1), -1)
            self.done[m] = budget


class Schedule:
    """Common machinery; subclasses decide the budgets."""

    name = "schedule"

    def __init__(
        self,
        survivor_rule: str = "prefix",
        c_star: float = 3000.0,
        mi_rule: str = "paper",
        mi_fit: mi.MIFit = mi.EXACT,
    ) -> None:
        self.survivor_rule = _check_rule(survivor_rule)
        if not float(c_star) > 0:
            raise ValueError(f"c_star must be > 0, got {c_star}")
        self.c_star = float(c_star)
        self.mi_rule = mi.check_rule(mi_rule)
        if not isinstance(mi_fit, mi.MIFit):
            raise ValueError(f"mi_fit must be an adacontrol.mi.MIFit, got {mi_fit!r}")
        self.mi_fit = mi_fit
        self.trained: dict = {}  # member id -> budget trained to, across generations
        self.kept_fitness: dict = {}  # EvoGym rule: fitness survivors keep

    def _trainable(self, evolver: Evolver, asked: list) -> list:
        """Members this generation may train: all (prefix rule) or only the new (EvoGym)."""
        if self.survivor_rule == "evogym":
            return [m.id for m in asked]
        return [m.id for m in evolver.members]

    def _fitness(self, trainer, evolver, budget_of) -> np.ndarray:
        out = []
        for m in evolver.members:
            if self.survivor_rule == "evogym" and m.id in self.kept_fitness:
                out.append(self.kept_fitness[m.id])
            else:
                out.append(fitness_at(trainer, m.id, budget_of(m.id)))
        return np.array(out)

    def _alphas(self, trainer, ids, budget_of):
        curves = [curve_prefix(trainer, i, budget_of(i)) for i in ids]
        keys = [(i, int(budget_of(i))) for i in ids]
        return mi.fit_mi(curves, self.c_star, self.mi_rule, self.mi_fit, keys)

    def _finish(self, record, trainer, evolver, fitness, survivors, budget_of):
        ids = [m.id for m in evolver.members]
        fits = self._alphas(trainer, ids, budget_of)
        for i, m in enumerate(ids):
            record.fitness[m] = float(fitness[i])
            record.budgets[m] = int(budget_of(m))
            record.alpha[m] = fits[i].alpha
            record.potential[m] = fits[i].A
            record.status[m] = fits[i].status.value
        record.survivors = tuple(ids[i] for i in survivors)
        for i in survivors:
            self.kept_fitness[ids[i]] = float(fitness[i])
        evolver.commit(survivors, fitness)
        return record


class FixedSchedule(Schedule):
    """Every body trains ``C`` iterations (paper baselines C in {200, 500, 1000, 2000, 3000})."""

    def __init__(self, C: int, **kw) -> None:
        super().__init__(**kw)
        if C < 1:
            raise ValueError(f"C must be >= 1, got {C}")
        self.C = int(C)
        self.name = f"fixed:{self.C}"

    def run_generation(self, trainer: CurveTrainer, evolver: Evolver) -> GenerationRecord:
        asked = evolver.ask()
        budgets = _Budgets(trainer, self.trained)
        budgets.train(self._trainable(evolver, asked), self.C)
        record = GenerationRecord(self.name)
        fitness = self._fitness(trainer, evolver, lambda m: self.C)
        survivors = evolver.select(fitness)
        record.iterations_trained = budgets.spent
        return self._finish(record, trainer, evolver, fitness, survivors, lambda m: self.C)


class AdaControl(Schedule):
    """The paper's Algorithm 1.

    Train the population to ``L``; pseudo-select survivors by fitness at the current budget
    C; fit ``alpha`` of every member on its curve up to C; ``r = mean alpha(survivors) /
    mean alpha(population)``; while ``r > r_thr`` and ``C < U``, train everyone ``I`` more
    iterations and repeat; then commit the last selection. Which alphas count and how they
    are averaged is ``mi_rule`` (:mod:`adacontrol.mi`): the paper's plain means with linear and
    saturated fits at learncurve's bounds, or the robust rule; which estimator fits them is
    ``mi_fit`` (exact least squares, or the paper's seeded gradient descent).
    """

    name = "adacontrol"

    def __init__(
        self,
        L: int = 500,
        U: int = 2000,
        I: int = 100,  # noqa: E741 (the paper's name)
        r_thr: float = 1.1,
        c_star: float = 3000.0,
        **kw,
    ) -> None:
        super().__init__(c_star=c_star, **kw)
        if L < 1 or I < 1:
            raise ValueError(f"L and I must be >= 1, got L={L}, I={I}")
        if L > U:
            raise ValueError(f"L must be <= U, got L={L} > U={U}")
        if r_thr <= 0:
            raise ValueError(f"r_thr must be > 0, got {r_thr}")
        self.L, self.U, self.I, self.r_thr = int(L), int(U), int(I), float(r_thr)

    def ratio(self, alphas: np.ndarray, survivors: np.ndarray) -> tuple[float, float, float]:
        """``(r, MI of survivors, MI of all)`` under the schedule's ``mi_rule``."""
        alphas = np.asarray(alphas, dtype=float)
        surv = alphas[np.asarray(survivors, dtype=int)]
        rule = self.mi_rule
        return mi.mi_ratio(surv, alphas, rule), mi.mean_mi(surv, rule), mi.mean_mi(alphas, rule)

    def run_generation(self, trainer: CurveTrainer, evolver: Evolver) -> GenerationRecord:
        asked = evolver.ask()
        record = GenerationRecord(self.name)
        budgets = _Budgets(trainer, self.trained)
        trainable = self._trainable(evolver, asked)
        C = self.L
        while True:
            budgets.train(trainable, C)
            fitness = self._fitness(trainer, evolver, lambda m, C=C: C)
            survivors = evolver.select(fitness)
            ids = [m.id for m in evolver.members]
            alphas = [f.alpha for f in self._alphas(trainer, ids, lambda m, C=C: C)]
            r, ms, mp = self.ratio(alphas, survivors)
            record.steps.append(PseudoStep(C, r, tuple(ids[i] for i in survivors), ms, mp))
            if not (r > self.r_thr and C < self.U):  # NaN r (nothing determined) stops too
                break
            C = min(C + self.I, self.U)
        record.iterations_trained = budgets.spent
        return self._finish(record, trainer, evolver, fitness, survivors, lambda m, C=C: C)


class FitControl(Schedule):
    """Per-body budgets from fitness improvement (self-adaptive learning, Le Goff et al. 2024).

    Each member trains to ``min_budget``; then, while its fitness (best return so far) rose by
    more than ``delta`` over the last ``increment`` iterations and its budget is below
    ``max_budget``, it trains ``increment`` more. Selection compares each member's fitness at
    its own final budget.
    """

    def __init__(
        self,
        delta: float,
        increment: int = 100,
        min_budget: int = 500,
        max_budget: int = 2000,
        **kw,
    ) -> None:
        super().__init__(**kw)
        if increment < 1 or min_budget < 1 or min_budget > max_budget:
            raise ValueError("need increment >= 1 and 1 <= min_budget <= max_budget")
        if delta < 0:
            raise ValueError(f"delta must be >= 0, got {delta}")
        self.delta, self.increment = float(delta), int(increment)
        self.min_budget, self.max_budget = int(min_budget), int(max_budget)
        self.name = f"fitcontrol:{delta:g}"

    def run_generation(self, trainer: CurveTrainer, evolver: Evolver) -> GenerationRecord:
        asked = evolver.ask()
        record = GenerationRecord(self.name)
        budgets = _Budgets(trainer, self.trained)
        # Every member's decisions depend only on its own curve; members still improving
        # train together, one round of increments at a time (one batched call per budget).
        final = {
            m: max(self.min_budget, min(self.trained.get(m, 0), self.max_budget))
            for m in self._trainable(evolver, asked)
        }
        active = list(final)
        while active:
            for C in sorted({final[m] for m in active}):
                budgets.train([m for m in active if final[m] == C], C)
            still = []
            for m in active:
                C = final[m]
                if C >= self.max_budget:
                    continue
                gain = fitness_at(trainer, m, C) - fitness_at(trainer, m, C - self.increment)
                if gain > self.delta:
                    final[m] = min(C + self.increment, self.max_budget)
                    still.append(m)
            active = still
        for m in evolver.members:
            final.setdefault(m.id, self.trained.get(m.id, self.min_budget))
        fitness = self._fitness(trainer, evolver, lambda m: final[m])
        survivors = evolver.select(fitness)
        record.iterations_trained = budgets.spent
        return self._finish(record, trainer, evolver, fitness, survivors, lambda m: final[m])
