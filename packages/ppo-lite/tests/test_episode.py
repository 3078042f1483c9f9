"""The evaluation episode: returns and steps per controller, rewards after an episode's end
left out, the callbacks in order."""

import numpy as np

import ppo_lite as pl


class Countdown:
    """Sub-env k ends after lengths[k] steps (terminated), reward = step number; it keeps
    stepping afterwards, as an autoreset vector env does."""

    def __init__(self, lengths):
        self.lengths, self.t = np.array(lengths), 0

    def reset(self, seed=None):
        self.t = 0
        return np.zeros((len(self.lengths), 1)), {}

    def step(self, actions):
        self.t += 1
        done = self.t % self.lengths == 0
        rewards = np.full(len(self.lengths), float(self.t)) + actions[:, 0]
        return np.full((len(self.lengths), 1), self.t), rewards, done, np.zeros_like(done), {}


def test_returns_and_steps_stop_at_each_episode_end():
    seen, steps_seen = [], []
    total, steps = pl.evaluation_episode(
        Countdown([2, 4]),
        lambda obs: np.zeros((2, 1)),
        2,
        on_action=lambda actions, running: seen.append(running.copy()),
        on_step=steps_seen.append,
    )
    assert total.tolist() == [1 + 2, 1 + 2 + 3 + 4]
    assert steps.tolist() == [2, 4]
    assert [r.tolist() for r in seen] == [[True, True]] * 2 + [[False, True]] * 2
    assert steps_seen == [0, 1, 2, 3, 4]


def test_the_actions_are_those_of_act():
    total, _ = pl.evaluation_episode(Countdown([1, 1]), lambda obs: np.full((2, 1), 0.5), 2)
    assert total.tolist() == [1.5, 1.5]
