"""PPO for a population of controllers trained in lockstep as one batched program (physics §9).

K controllers (different bodies: different observation and action sizes, zero-padded and
masked) each own E envs of one vector env (env ``k * E + e``). Every step runs one batched
env step and one batched forward pass (stacked weights, ``torch.bmm``); every update is one
batched backward pass with per-controller advantage normalisation, gradient clipping, Adam
state and learning rate. Parameters of different controllers never mix, so each learns what
it would learn alone. A single controller is the case K = 1 (:class:`Trainer`).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from ppo_lite import checkpoint
from ppo_lite.advantages import gae
from ppo_lite.config import PPOConfig
from ppo_lite.episode import evaluation_episode
from ppo_lite.running import RunningMeanStdBatch
from ppo_lite.stats import STAT_NAMES

LOG_SQRT_2PI = 0.5 * math.log(2 * math.pi)


def ppo_terms(logp, old_logp, adv, value, old_value, ret, clip: float, form="v1") -> dict:
    """Per-sample ``(K, n)`` terms of a minibatch's PPO loss (physics §9.2): ``log_ratio``,
    ``ratio``, the clipped surrogate ``surr = min(r A, clip(r, 1 +- clip) A)`` and the value
    error ``v_err`` (v1: ``max((V - R)^2, (V_clipped - R)^2)``, without its 0.5; SB3:
    ``(V_clipped - R)^2``)."""
    log_ratio = logp - old_logp
    ratio = torch.exp(log_ratio)
    surr = torch.min(ratio * adv, torch.clamp(ratio, 1 - clip, 1 + clip) * adv)
    v_clip = old_value + (value - old_value).clamp(-clip, clip)
    if form == "sb3":  # SB3: squared error of the clipped prediction alone
        v_err = (v_clip - ret) ** 2
    else:
        v_err = torch.max((value - ret) ** 2, (v_clip - ret) ** 2)
    return {"log_ratio": log_ratio, "ratio": ratio, "surr": surr, "v_err": v_err}


def losses_of(terms: dict, entropy, form: str = "v1"):
    """``(action_loss, value_loss, entropy)``, each ``(K,)``: the means over samples of
    :func:`ppo_terms` (v1 halves the value loss)."""
    value_loss = terms["v_err"].mean(dim=1)
    if form != "sb3":
        value_loss = 0.5 * value_loss
    return -terms["surr"].mean(dim=1), value_loss, entropy.mean(dim=1)


def ppo_losses(logp, old_logp, adv, value, old_value, ret, entropy, clip: float, form="v1"):
    """Per-controller PPO losses of a minibatch, each averaged over its samples (physics §9.2).

    All inputs are ``(K, n)``. Returns ``(action_loss, value_loss, entropy)``, each ``(K,)``:
    the clipped surrogate ``-mean(min(r A, clip(r, 1 +- clip) A))``, the clipped value loss
    ``0.5 mean(max((V - R)^2, (V_old + clip(V - V_old, +-clip) - R)^2))`` and the mean entropy.
    """
    return losses_of(ppo_terms(logp, old_logp, adv, value, old_value, ret, clip, form), entropy,
                     form)  # fmt: skip


def _row_mean(x: np.ndarray) -> np.ndarray:
    """Mean of each row in float64, row by row: the same bits whatever the number of rows
    (a torch reduction over a (K, n) tensor may round differently for another K)."""
    return np.array([float(np.sum(row)) / row.size for row in np.asarray(x, np.float64)])


def _row_var(x: np.ndarray) -> np.ndarray:
    """Unbiased variance of each row, row by row (see :func:`_row_mean`)."""
    mean = _row_mean(x)
    return np.array(
        [float(np.sum((row - m) ** 2)) / (row.size - 1) for row, m in zip(x, mean, strict=True)]
    )


def _minibatch_stats(terms: dict, entropy, c) -> np.ndarray:
    """One minibatch's policy loss, value loss, entropy, approximate KL and clip fraction per
    controller, from the per-sample :func:`ppo_terms` (elementwise, so batch-independent)
    averaged per row."""
    ratio = terms["ratio"]
    v_loss = terms["v_err"] if c.value_loss == "sb3" else 0.5 * terms["v_err"]
    rows = (-terms["surr"], v_loss, entropy, (ratio - 1) - terms["log_ratio"],
            ((ratio - 1).abs() > c.clip))  # fmt: skip
    out = np.zeros((len(STAT_NAMES), ratio.shape[0]))
    for i, t in enumerate(rows):
        out[i] = _row_mean(t.detach().double().numpy())
    return out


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
        self.params = self._init_params()
        self.adam_m = {n: torch.zeros_like(p) for n, p in self.params.items()}
        self.adam_v = {n: torch.zeros_like(p) for n, p in self.params.items()}
        self.adam_step = np.zeros(K, dtype=np.int64)
        self.obs_rms = RunningMeanStdBatch(K, (self.D,), dims=self.obs_dims)
        self.ret_rms = RunningMeanStdBatch(K)
        self.returns = np.zeros((K, E))
        self.iteration = np.zeros(K, dtype=np.int64)  # index of each controller's next update
        self.episodes = np.zeros(K, dtype=np.int64)  # training episodes finished
        self.curves: list[list[tuple[int, float]]] = [[] for _ in range(K)]
        # per controller: {"iteration": j, <STAT_NAMES>...} of every iteration this trainer ran
        self.stats: list[list[dict]] = [[] for _ in range(K)]
        self._obs = self._reset_envs()

    # ------------------------------------------------------------------ parameters
    def _init_params(self) -> dict[str, torch.Tensor]:
        """Orthogonal init per controller on its unpadded shapes (gain sqrt 2 for hidden layers
        and the critic head, 1 for the actor mean), zero biases, log-std 0 (physics §9.4)."""
        K, D, A, H = self.K, self.D, self.A, self.config.hidden
        shapes = {
            "a1": (D, H),
            "a2": (H, H),
            "am": (H, A),
            "c1": (D, H),
            "c2": (H, H),
            "co": (H, 1),
        }
        c = self.config
        gains = {"a1": 2**0.5, "a2": 2**0.5, "am": c.actor_head_gain,
                 "c1": 2**0.5, "c2": 2**0.5, "co": c.critic_head_gain}  # fmt: skip
        p = {n: torch.zeros((K, *s)) for n, s in shapes.items()}
        for k in range(K):
            d, a, g = int(self.obs_dims[k]), int(self.action_dims[k]), self.gens[k]
            for name in ("a1", "a2", "am", "c1", "c2", "co"):
                rows, cols = shapes[name]
                rows = d if name in ("a1", "c1") else rows
                cols = a if name == "am" else cols
                w = torch.empty(cols, rows)  # torch Linear layout (out, in)
                torch.nn.init.orthogonal_(w, gain=gains[name], generator=g)
                p[name][k, :rows, :cols] = w.T
        for b, width in (("ab1", H), ("ab2", H), ("abm", A), ("cb1", H), ("cb2", H), ("cbo", 1)):
            p[b] = torch.zeros((K, 1, width))
        p["logstd"] = torch.zeros((K, 1, A))
        for t in p.values():
            t.requires_grad_(True)
        return p

    def _actor_critic(self, obs: torch.Tensor, p: dict | None = None):
        """Mean ``(K, N, A)``, log-std ``(K, 1, A)`` and value ``(K, N)`` for obs ``(K, N, D)``."""
        p = p or self.params
        h = torch.tanh(torch.bmm(obs, p["a1"]) + p["ab1"])
        h = torch.tanh(torch.bmm(h, p["a2"]) + p["ab2"])
        mean = torch.bmm(h, p["am"]) + p["abm"]
        v = torch.tanh(torch.bmm(obs, p["c1"]) + p["cb1"])
        v = torch.tanh(torch.bmm(v, p["c2"]) + p["cb2"])
        # The width-1 value head as multiply-and-sum: torch's bmm takes a matrix-vector path
        # for it whose rounding depends on K, and a controller must not depend on its batch.
        value = (v * p["co"].transpose(1, 2)).sum(-1) + p["cbo"][..., 0]
        return mean, p["logstd"], value

    def _log_prob_entropy(self, mean, logstd, actions):
        mask = self.act_mask[:, None, :].to(mean.dtype)
        z = (actions - mean) / torch.exp(logstd)
        logp = ((-0.5 * z * z - logstd - LOG_SQRT_2PI) * mask).sum(-1)
        ent = ((0.5 + LOG_SQRT_2PI + logstd) * mask).sum(-1)
        return logp, ent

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
        c, K, E, T = self.config, self.K, self.E, self.config.num_steps
        lr = self._lr()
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
                mean, logstd, value = self._actor_critic(obs)
                eps = torch.zeros((K, E, self.A))
                for k in range(K):
                    a = int(self.action_dims[k])
                    eps[k, :, :a] = torch.randn((E, a), generator=self.gens[k])
                actions = torch.where(std_act, mean + torch.exp(logstd) * eps, 0.0)
                logp, _ = self._log_prob_entropy(mean, logstd, actions)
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
                        v_end = self._actor_critic(self._normalize(ends))[2]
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
        with torch.no_grad():
            next_value = self._actor_critic(self._normalize(self._obs))[2]
        adv, ret = gae(rew_b, val_b, done_b, next_value, c.gamma, c.gae_lambda)
        stats = self._update(obs_b, act_b, logp_b, val_b, adv, ret, lr)
        finished = self.iteration.copy()
        for k in range(K):
            row = {"iteration": int(finished[k])}
            row.update({name: float(stats[i, k]) for i, name in enumerate(STAT_NAMES)})
            self.stats[k].append(row)
        self.iteration += 1
        due = (finished % c.eval_interval == 0) & (self.episodes > 1)
        if due.any():
            scores = self.evaluate()
            for k in np.flatnonzero(due):
                self.curves[k].append((int(finished[k]), float(scores[k])))

    def _update(self, obs_b, act_b, logp_b, val_b, adv, ret, lr) -> np.ndarray:
        """The iteration's 4 x 4 minibatch updates; returns the diagnostics of
        :data:`STAT_NAMES` as a ``(6, K)`` array (computed aside, changing nothing)."""
        c, K = self.config, self.K
        N = c.num_steps * self.E

        def flat(x):  # (T, K, E, ...) -> (K, T * E, ...)
            return x.transpose(0, 1).reshape(K, N, *x.shape[3:])

        obs, act, old_logp, old_v = flat(obs_b), flat(act_b), flat(logp_b), flat(val_b)
        adv, ret = flat(adv), flat(ret)
        if c.advantage_norm == "batch":
            adv = (adv - adv.mean(dim=1, keepdim=True)) / (adv.std(dim=1, keepdim=True) + 1e-5)
        mb = N // c.minibatches
        rows = torch.arange(K)[:, None]
        sums = np.zeros((len(STAT_NAMES), K))
        for _ in range(c.epochs):
            perm = torch.stack([torch.randperm(N, generator=g) for g in self.gens])
            for m in range(c.minibatches):
                idx = perm[:, m * mb : (m + 1) * mb]
                mean, logstd, value = self._actor_critic(obs[rows, idx])
                logp, ent = self._log_prob_entropy(mean, logstd, act[rows, idx])
                adv_mb = adv[rows, idx]
                if c.advantage_norm == "minibatch":
                    adv_mb = (adv_mb - adv_mb.mean(dim=1, keepdim=True)) / (
                        adv_mb.std(dim=1, keepdim=True) + 1e-8
                    )
                terms = ppo_terms(logp, old_logp[rows, idx], adv_mb, value, old_v[rows, idx],
                                  ret[rows, idx], c.clip, c.value_loss)  # fmt: skip
                action_loss, value_loss, entropy = losses_of(terms, ent, c.value_loss)
                loss = value_loss * c.value_coef + action_loss - entropy * c.entropy_coef
                with torch.no_grad():
                    sums += _minibatch_stats(terms, ent, c)
                for p in self.params.values():
                    p.grad = None
                loss.sum().backward()  # controllers' parameters are disjoint slices
                self._clip_and_step(lr)
        sums[:5] /= c.epochs * c.minibatches
        ret64, val64 = ret.double().numpy(), old_v.double().numpy()
        var_ret = _row_var(ret64)
        with np.errstate(divide="ignore", invalid="ignore"):
            explained = 1 - _row_var(ret64 - val64) / var_ret
        sums[5] = np.where(var_ret > 0, explained, math.nan)
        return sums

    def _clip_and_step(self, lr: np.ndarray) -> None:
        """Per-controller gradient-norm clipping and Adam (torch.optim.Adam's formula)."""
        c, K = self.config, self.K
        with torch.no_grad():
            sq = torch.zeros(K)
            for p in self.params.values():
                sq += (p.grad.reshape(K, -1) ** 2).sum(dim=1)
            coef = torch.clamp(c.max_grad_norm / (sq.sqrt() + 1e-6), max=1.0)
            self.adam_step += 1
            b1, b2 = 0.9, 0.999
            bc1 = torch.as_tensor(1 - b1**self.adam_step, dtype=torch.float32)
            bc2 = torch.as_tensor(1 - b2**self.adam_step, dtype=torch.float32)
            lr_t = torch.as_tensor(lr, dtype=torch.float32)
            for name, p in self.params.items():
                shape = (K,) + (1,) * (p.dim() - 1)
                g = p.grad * coef.reshape(shape)
                m, v = self.adam_m[name], self.adam_v[name]
                m.mul_(b1).add_(g, alpha=1 - b1)
                v.mul_(b2).addcmul_(g, g, value=1 - b2)
                denom = (v.sqrt() / bc2.sqrt().reshape(shape)).add_(c.adam_eps)
                p.sub_((lr_t / bc1).reshape(shape) * m / denom)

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
            mean = self._policy_mean_one_row(self._normalize(raw))
        return torch.where(self.act_mask, mean, 0.0).double().numpy()

    def _policy_mean_one_row(self, obs: torch.Tensor) -> torch.Tensor:
        """The actor's mean ``(K, A)`` for one observation per controller ``(K, 1, D)``.

        Multiply-and-sum instead of ``bmm``: with a single row, torch's bmm takes
        matrix-vector paths whose rounding of the 64 -> A head depends on K (found with 3
        Walker bodies: a body's evaluation returns differed at 1e-7 with its batch-mates),
        and a controller must never depend on its batch."""
        p = self.params
        h = obs[:, 0, :]
        for w, b in (("a1", "ab1"), ("a2", "ab2")):
            h = torch.tanh((h[:, :, None] * p[w]).sum(1) + p[b][:, 0])
        return (h[:, :, None] * p["am"]).sum(1) + p["abm"][:, 0]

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
