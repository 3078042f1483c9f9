"""One deterministic evaluation episode per controller: the one definition that training's
evaluations and every later replay (re-evaluation, rendering) share."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def evaluation_episode(
    env,
    act: Callable[[np.ndarray], np.ndarray],
    n_controllers: int,
    on_action: Callable[[np.ndarray, np.ndarray], None] | None = None,
    on_step: Callable[[int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run ``env`` (one sub-env per controller) from ``reset(seed=0)`` until every sub-env has
    terminated or been truncated, acting with ``act(observations)``.

    Returns the undiscounted returns and the steps of each controller's episode (a sub-env's
    rewards after its episode ended do not count). ``on_action(actions, running)`` sees each
    step's actions before they are applied; ``on_step(t)`` runs after the reset (t = 0) and
    after every step (t = the longest episode so far).
    """
    raw, _ = env.reset(seed=0)
    total = np.zeros(n_controllers)
    steps = np.zeros(n_controllers, dtype=np.int64)
    running = np.ones(n_controllers, dtype=bool)
    if on_step is not None:
        on_step(0)
    while running.any():
        actions = act(raw)
        if on_action is not None:
            on_action(actions, running)
        raw, rew, term, trunc, _ = env.step(actions)
        total += np.where(running, rew, 0.0)
        steps += running
        running &= ~np.logical_or(term, trunc)
        if on_step is not None:
            on_step(int(steps.max()))
    return total, steps
