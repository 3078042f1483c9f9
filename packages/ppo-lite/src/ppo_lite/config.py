"""PPO hyper-parameters: the v1 settings of the original EvoGym GA experiments (physics §9)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PPOConfig:
    """Frozen PPO configuration; the defaults are the paper's (EvoGym v1 README command line)."""

    num_envs: int = 4
    """Parallel env copies per controller (``--num-processes``)."""
    num_steps: int = 128
    """Steps per env per iteration (``--num-steps``): 512 transitions per update."""
    epochs: int = 4
    """PPO epochs per iteration (``--ppo-epoch``)."""
    minibatches: int = 4
    """Minibatches per epoch (``--num-mini-batch``)."""
    lr: float = 2.5e-4
    """Initial Adam learning rate."""
    linear_lr_decay: bool = True
    """v1 decay: at the start of iteration j, ``lr * (1 - j / lr_decay_iterations)``."""
    lr_decay_iterations: int = 19531
    """``1e7 // 128 // 4``: v1's decay horizon, so 1000 iterations lower the lr by ~5 %."""
    clip: float = 0.1
    """Clip range of the ratio and of the value prediction."""
    value_coef: float = 0.5
    """Weight of the (clipped) value loss."""
    entropy_coef: float = 0.01
    """Weight of the entropy bonus."""
    gamma: float = 0.99
    """Discount factor."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    max_grad_norm: float = 0.5
    """Gradient-norm clip, per controller."""
    adam_eps: float = 1e-5
    """Adam epsilon."""
    hidden: int = 64
    """Width of the two tanh hidden layers of the separate actor and critic."""
    normalize_obs: bool = True
    """Running mean/variance observation normalisation (SB3 1.4 VecNormalize)."""
    normalize_reward: bool = True
    """Running discounted-return reward scaling for training (evaluation uses raw rewards)."""
    clip_obs: float = 10.0
    """Clip of normalised observations."""
    clip_reward: float = 10.0
    """Clip of normalised rewards."""
    eval_interval: int = 50
    """Evaluate after iteration j when ``j % eval_interval == 0`` (and >= 2 episodes ended)."""
    action_shift: bool = True
    """v1 convention: the env adds 1 to the policy output before clipping to [0.6, 1.6], so
    output 0 means rest length. The trainer does not shift actions itself: build the envs
    with ``action_shift`` matching this flag (``voxelgym``'s option); it is recorded here so
    that a checkpoint says which convention its policy speaks."""
    seed: int = 1
    """Base seed; controller k of a population uses ``seed + k`` unless seeds are given."""
    # Where Stable-Baselines3's PPO differs from v1; the defaults are v1's. They exist to
    # measure what each difference does (analysis/sb3_comparison.py --variant).
    advantage_norm: str = "batch"
    """Advantages normalised over the whole rollout (``batch``, v1) or per minibatch
    (``minibatch``, SB3)."""
    time_limit_bootstrap: bool = False
    """At a time-limit truncation add ``gamma V(s_T)`` to the last reward (SB3) instead of
    treating the time limit as terminal (v1)."""
    actor_head_gain: float = 1.0
    """Orthogonal-init gain of the actor's mean head (v1 1, SB3 0.01)."""
    critic_head_gain: float = 2**0.5
    """Orthogonal-init gain of the critic's head (v1 sqrt 2, SB3 1)."""
    value_loss: str = "v1"
    """``v1``: ``0.5 max((V - R)^2, (V_clipped - R)^2)``; ``sb3``: ``(V_clipped - R)^2``."""

    def __post_init__(self) -> None:
        for name in ("num_envs", "num_steps", "epochs", "minibatches", "hidden", "eval_interval"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if (self.num_envs * self.num_steps) % self.minibatches:
            raise ValueError("num_envs * num_steps must be divisible by minibatches")
        if not (0 < self.gamma <= 1 and 0 <= self.gae_lambda <= 1):
            raise ValueError("gamma must be in (0, 1] and gae_lambda in [0, 1]")
        if self.lr <= 0 or self.clip <= 0 or self.max_grad_norm <= 0:
            raise ValueError("lr, clip and max_grad_norm must be > 0")
        if self.advantage_norm not in ("batch", "minibatch"):
            raise ValueError(
                f"advantage_norm must be 'batch' or 'minibatch', got {self.advantage_norm!r}"
            )
        if self.value_loss not in ("v1", "sb3"):
            raise ValueError(f"value_loss must be 'v1' or 'sb3', got {self.value_loss!r}")
