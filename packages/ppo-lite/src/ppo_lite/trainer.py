"""PPO for a population of controllers trained in lockstep as one batched program (physics §9).

K controllers (different bodies: different observation and action sizes, zero-padded and
masked) each own E envs of one vector env (env ``k * E + e``). Every step runs one batched
env step and one batched forward pass (stacked weights, ``torch.bmm``); every update is one
batched backward pass with per-controller advantage normalisation, gradient clipping, Adam
state and learning rate. Parameters of different controllers never mix, so each learns what
it would learn alone. A single controller is the case K = 1 (:class:`Trainer`).

The trainer holds the state (parameters, Adam, normalisation statistics, counters, curves)
and drives the envs; the pieces are modules of their own: the networks
(:mod:`ppo_lite.policy`), the losses (:mod:`ppo_lite.losses`), the minibatch update and Adam
(:mod:`ppo_lite.update`), advantages (:mod:`ppo_lite.advantages`) and checkpoints
(:mod:`ppo_lite.checkpoint`).
"""

from __future__ import annotations

import io
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from ppo_lite import checkpoint
from ppo_lite.advantages import gae
from ppo_lite.config import PPOConfig
from ppo_lite.episode import evaluation_episode
from ppo_lite.losses import ppo_losses, ppo_terms
from ppo_lite.policy import actor_critic, init_params, log_prob_entropy, policy_mean_one_row
from ppo_lite.running import RunningMeanStdBatch
from ppo_lite.stats import STAT_NAMES
from ppo_lite.update import Adam, Rollout, ppo_update

__all__ = ["PopulationTrainer", "Trainer", "ppo_losses", "ppo_terms"]


def _dims(env, attr: str, space_attr: str, k: int, e: int) -> np.ndarray:
    """Per-controller sizes from a padded vector env (``obs_dims``) or its single space."""
    if hasattr(env, attr):
        d = np.asarray(getattr(env, attr))[::e]
        if d.shape != (k,):
            raise ValueError(f"env.{attr} must have one entry per env ({k * e})")
        return d.astype(np.int64)
    return np.full(k, getattr(env, space_attr).shape[0], dtype=np.int64)


class PopulationTrainer:
    """K PPO controllers trained together; see the module docstring.

    Args:
        env: Training vector env with ``K * config.num_envs`` sub-envs, controller-major. It
            must support ``reset(options={"reset_mask": mask})`` (finished episodes are reset
            in the same step, as v1's vectorised envs did). Padded envs expose ``obs_dims`` /
            ``action_dims``; otherwise every controller uses the single spaces.
        eval_env: Vector env with K sub-envs (env k evaluates controller k).
        n_controllers: K.
        config: :class:`PPOConfig`.
        seeds: One seed per controller (default ``config.seed + k``).
        keys: One identifier per controller (e.g. a body hash); checkpoints refuse to load
            into a trainer with other keys.
    """

    def __init__(
        self,
        env,
        eval_env,
        n_controllers: int,
        config: PPOConfig | None = None,
        seeds: Sequence[int] | None = None,
        keys: Sequence[str] | None = None,
    ) -> None:
        self.config = c = config or PPOConfig()
        K, E = int(n_controllers), c.num_envs
        if K < 1:
            raise ValueError(f"n_controllers must be >= 1, got {n_controllers}")
        if env.num_envs != K * E:
            raise ValueError(
                f"env has {env.num_envs} sub-envs; {K} controllers x {E} envs need {K * E}"
            )
        if eval_env.num_envs != K:
            raise ValueError(
                f"eval_env must have one sub-env per controller ({K}), got {eval_env.num_envs}"
            )
        self.env, self.eval_env, self.K, self.E = env, eval_env, K, E
        self.obs_dims = _dims(env, "obs_dims", "single_observation_space", K, E)
        self.action_dims = _dims(env, "action_dims", "single_action_space", K, E)
        self.D = int(env.single_observation_space.shape[0])
        self.A = int(env.single_action_space.shape[0])
        self.seeds = list(seeds) if seeds is not None else [c.seed + k for k in range(K)]
        self.keys = list(keys) if keys is not None else [str(k) for k in range(K)]
        if len(self.seeds) != K or len(self.keys) != K:
            raise ValueError(f"seeds and keys must have {K} entries")
        self.obs_mask = torch.as_tensor(np.arange(self.D)[None] < self.obs_dims[:, None])
        self.act_mask = torch.as_tensor(np.arange(self.A)[None] < self.action_dims[:, None])
        self.gens = [torch.Generator().manual_seed(int(s)) for s in self.seeds]
        self.params = init_params(self.obs_dims, self.action_dims, self.D, self.A, c, self.gens)
        self.adam = Adam(self.params)
        self.obs_rms = RunningMeanStdBatch(K, (self.D,), dims=self.obs_dims)
        self.ret_rms = RunningMeanStdBatch(K)
        self.returns = np.zeros((K, E))
        self.iteration = np.zeros(K, dtype=np.int64)  # index of each controller's next update
        self.episodes = np.zeros(K, dtype=np.int64)  # training episodes finished
        self.curves: list[list[tuple[int, float]]] = [[] for _ in range(K)]
        # wall seconds this trainer has spent per phase (all K controllers together): where
        # the time goes, never part of a result or of a controller's state
        self.phase_seconds = {"rollout": 0.0, "update": 0.0, "evaluation": 0.0}
        # per controller: {"iteration": j, <STAT_NAMES>...} of every iteration this trainer ran
        self.stats: list[list[dict]] = [[] for _ in range(K)]
        self._obs = self._reset_envs()

    # ------------------------------------------------------------------ envs
    def _normalize(self, raw: np.ndarray) -> torch.Tensor:
        """``(K * E, D)`` raw obs -> ``(K, E, D)`` float32 normalised with frozen statistics."""
        c = self.config
        x = raw.reshape(self.K, -1, self.D).astype(np.float64)
        if c.normalize_obs:
            mean, var = self.obs_rms.mean[:, None, :], self.obs_rms.var[:, None, :]
            x = np.clip((x - mean) / np.sqrt(var + 1e-8), -c.clip_obs, c.clip_obs)
        return torch.as_tensor(
            np.where(self.obs_mask.numpy()[:, None], x, 0.0), dtype=torch.float32
        )

    def _update_obs_rms(self, raw: np.ndarray) -> None:
        if not self.config.normalize_obs:
            return
        self.obs_rms.update(raw.reshape(self.K, self.E, self.D))

    def _reset_envs(self) -> np.ndarray:
        raw, _ = self.env.reset(seed=int(self.seeds[0]))
        raw = np.asarray(raw, dtype=np.float64)
        self._update_obs_rms(raw)
        return raw

    def restart(self) -> None:
        """Reset every training env (fresh episodes; the reset observations enter the
        normalisation statistics, as at the start). Call it after loading member states."""
        self.returns[:] = 0.0
        self._obs = self._reset_envs()

    # ------------------------------------------------------------------ training
    def _lr(self) -> np.ndarray:
        c = self.config
        if not c.linear_lr_decay:
            return np.full(self.K, c.lr)
        return c.lr - c.lr * (self.iteration / float(c.lr_decay_iterations))

    def train(self, n_iterations: int) -> None:
        """Run ``n_iterations`` PPO iterations (rollout, update, evaluation when due) for every
        controller; calling it again continues exactly where it stopped."""
        if n_iterations < 0:
            raise ValueError(f"n_iterations must be >= 0, got {n_iterations}")
        for _ in range(int(n_iterations)):
            self._iterate()

    def train_to(self, iteration: int) -> None:
        """Train until every controller has completed update ``iteration`` (v1 counts updates
        j = 0, 1, ... and a run of ``train_iters`` ends after update ``train_iters``)."""
        missing = iteration + 1 - int(self.iteration.min())
        if np.any(self.iteration != self.iteration[0]):
            raise ValueError("controllers are at different iterations; use train()")
        self.train(max(0, missing))

    def _iterate(self) -> None:
        """One PPO iteration of every controller: rollout, advantages, update, evaluation."""
        c = self.config
        lr = self._lr()
        started = time.perf_counter()
        rollout = self._collect()
        collected = time.perf_counter()
        with torch.no_grad():
            next_value = actor_critic(self.params, self._normalize(self._obs))[2]
        adv, ret = gae(rollout.rewards, rollout.values, rollout.dones, next_value, c.gamma,
                       c.gae_lambda)  # fmt: skip
        stats = ppo_update(self.params, self.adam, rollout, adv, ret, lr, c, self.gens,
                           self.act_mask)  # fmt: skip
        finished = self.iteration.copy()
        for k in range(self.K):
            row = {"iteration": int(finished[k])}
            row.update({name: float(stats[i, k]) for i, name in enumerate(STAT_NAMES)})
            self.stats[k].append(row)
        self.iteration += 1
        updated = time.perf_counter()
        self.phase_seconds["rollout"] += collected - started
        self.phase_seconds["update"] += updated - collected
        due = (finished % c.eval_interval == 0) & (self.episodes > 1)
        if due.any():
            scores = self.evaluate()
            for k in np.flatnonzero(due):
                self.curves[k].append((int(finished[k]), float(scores[k])))
            self.phase_seconds["evaluation"] += time.perf_counter() - updated

    def _collect(self) -> Rollout:
        """``num_steps`` steps of every training env under the stochastic policy: the
        samples, with rewards normalised (and bootstrapped at truncations if configured),
        finished episodes reset in the same step and the statistics updated as v1 did."""
        c, K, E, T = self.config, self.K, self.E, self.config.num_steps
        obs_b = torch.zeros((T, K, E, self.D))
        act_b = torch.zeros((T, K, E, self.A))
        logp_b = torch.zeros((T, K, E))
        val_b = torch.zeros((T, K, E))
        rew_b = torch.zeros((T, K, E))
        done_b = torch.zeros((T, K, E), dtype=torch.bool)
        std_act = self.act_mask[:, None, :]
        for t in range(T):
            obs = self._normalize(self._obs)
            with torch.no_grad():
                mean, logstd, value = actor_critic(self.params, obs)
                eps = torch.zeros((K, E, self.A))
                for k in range(K):
                    a = int(self.action_dims[k])
                    eps[k, :, :a] = torch.randn((E, a), generator=self.gens[k])
                actions = torch.where(std_act, mean + torch.exp(logstd) * eps, 0.0)
                logp, _ = log_prob_entropy(mean, logstd, actions, self.act_mask)
            raw, rew, term, trunc, _ = self.env.step(
                actions.reshape(K * E, self.A).double().numpy()
            )
            done = np.logical_or(term, trunc).reshape(K, E)
            rew = np.asarray(rew, dtype=np.float64).reshape(K, E)
            if c.normalize_reward:
                self.returns = self.returns * c.gamma + rew
                self.ret_rms.update(self.returns)
                scale = np.sqrt(self.ret_rms.var + 1e-8)[:, None]
                rew = np.clip(rew / scale, -c.clip_reward, c.clip_reward)
                self.returns[done] = 0.0
            if c.time_limit_bootstrap:  # SB3: a truncation bootstraps from V(s_T)
                cut = np.logical_and(trunc, np.logical_not(term)).reshape(K, E)
                if cut.any():
                    with torch.no_grad():
                        ends = np.array(raw, dtype=np.float64)  # s_T, before the reset
                        v_end = actor_critic(self.params, self._normalize(ends))[2]
                    rew = rew + c.gamma * np.where(cut, v_end.double().numpy(), 0.0)
            self.episodes += done.sum(axis=1)
            raw = np.array(raw, dtype=np.float64)
            if done.any():
                fresh, _ = self.env.reset(options={"reset_mask": done.ravel()})
                raw[done.ravel()] = np.asarray(fresh, dtype=np.float64)[done.ravel()]
            self._update_obs_rms(raw)
            self._obs = raw
            obs_b[t], act_b[t], logp_b[t], val_b[t] = obs, actions, logp, value
            rew_b[t] = torch.as_tensor(rew, dtype=torch.float32)
            done_b[t] = torch.as_tensor(done)
        return Rollout(obs_b, act_b, logp_b, val_b, rew_b, done_b)

    # ------------------------------------------------------------------ evaluation
    def evaluate(self) -> np.ndarray:
        """One deterministic episode per controller (Gaussian mean, frozen normalisation,
        raw rewards) on ``eval_env``; returns the K undiscounted returns."""
        return evaluation_episode(self.eval_env, self.act, self.K)[0]

    def act(self, raw_obs: np.ndarray) -> np.ndarray:
        """Deterministic actions (Gaussian means, padding zeroed) for one raw observation per
        controller, ``(K, D)`` -> ``(K, A)`` float64, with frozen normalisation statistics."""
        raw = np.asarray(raw_obs, dtype=np.float64)
        if raw.shape != (self.K, self.D):
            raise ValueError(
                f"act() needs observations of shape {(self.K, self.D)}, got {raw.shape}"
            )
        with torch.no_grad():
            mean = policy_mean_one_row(self.params, self._normalize(raw))
        return torch.where(self.act_mask, mean, 0.0).double().numpy()

    # ------------------------------------------------------------------ results
    def fitness(self, k: int = 0) -> float:
        """Best evaluation return so far (v1's GA fitness); ``-inf`` before any evaluation."""
        return max((r for _, r in self.curves[k]), default=-math.inf)

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """Everything needed to continue: every member's state (:mod:`ppo_lite.checkpoint`:
        parameters, Adam state, normalisation statistics, counters, curves and RNG states).
        The envs are not included: after loading, training continues from freshly reset envs
        (the restart rule)."""
        return checkpoint.population_state(self)

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict` output; raises ValueError for another body or config."""
        checkpoint.load_population(self, state)

    def member_state(self, k: int) -> dict:
        """Controller ``k`` alone: its unpadded parameters and Adam moments, step counts,
        normalisation statistics, curve and RNG state, to move it into another population."""
        return checkpoint.member_state(self, k)

    def load_member(self, k: int, state: dict) -> None:
        """Put a :meth:`member_state` into slot ``k`` (same key, sizes and config); call
        :meth:`restart` once all slots are filled, so that every env starts a fresh episode."""
        checkpoint.load_member(self, k, state)

    def save(self, path: str | Path) -> None:
        """Write a checkpoint file (atomic: a temporary file renamed into place)."""
        path = Path(path)
        tmp = path.with_suffix(path.suffix + ".tmp")
        torch.save(self.state_dict(), tmp)
        tmp.replace(path)

    def load(self, path: str | Path) -> None:
        """Load a checkpoint file written by :meth:`save`."""
        try:
            data = Path(path).read_bytes()
            state = torch.load(io.BytesIO(data), weights_only=False)
        except FileNotFoundError:
            raise
        except Exception as exc:  # a truncated or foreign file
            raise ValueError(f"{path} is not a readable ppo-lite checkpoint: {exc}") from None
        self.load_state_dict(state)


class Trainer(PopulationTrainer):
    """One controller: a :class:`PopulationTrainer` with K = 1.

    ``env`` has ``config.num_envs`` sub-envs of one body, ``eval_env`` one.
    """

    def __init__(
        self,
        env,
        eval_env,
        config: PPOConfig | None = None,
        seed: int | None = None,
        key: str = "0",
    ) -> None:
        c = config or PPOConfig()
        super().__init__(env, eval_env, 1, c, seeds=[c.seed if seed is None else seed], keys=[key])

    @property
    def curve(self) -> list[tuple[int, float]]:
        """``(iteration, return)`` of every evaluation so far."""
        return self.curves[0]
