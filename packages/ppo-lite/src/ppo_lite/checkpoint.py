"""Checkpoints of a :class:`~ppo_lite.trainer.PopulationTrainer`, in one format: the member.

A member state is one controller alone (its unpadded parameters and Adam moments, step count,
normalisation statistics, counters, curve and RNG state). A population checkpoint is the list
of its members' states with the config they were trained under, so the same code saves and
loads a whole population and moves one member into another population. Checkpoints of the
first format (``ppo-lite/1``: one padded tensor per parameter for the whole population) still
load: they are cut into member states first.
"""

from __future__ import annotations

from typing import Any

import torch

# a ppo_lite.trainer.PopulationTrainer (typed loosely: the trainer imports this module)
PopulationTrainer = Any

MEMBER_FORMAT = "ppo-lite/1/member"
POPULATION_FORMAT = "ppo-lite/2"
OLD_POPULATION_FORMAT = "ppo-lite/1"  # ppo-lite 0.1.0 before one format: still loaded
INPUT_LAYERS = ("a1", "c1")  # parameters whose first axis is the observation
ACTION_LAYERS = ("am", "abm", "logstd")  # parameters whose last axis is the action


def _with_defaults(saved: dict) -> dict:
    """A stored PPOConfig dict completed with the defaults of fields added since."""
    from ppo_lite.config import PPOConfig

    return {**PPOConfig().__dict__, **saved}


def _cut(name: str, tensor: torch.Tensor, obs_dim: int, action_dim: int) -> torch.Tensor:
    """One member's unpadded part of one member's slice of a parameter (or Adam moment)."""
    if name in INPUT_LAYERS:
        tensor = tensor[:obs_dim]
    if name in ACTION_LAYERS:
        tensor = tensor[..., :action_dim]
    return tensor


def member_state(trainer: PopulationTrainer, k: int) -> dict:
    """Controller ``k`` alone, to save it or move it into another population."""
    d, a = int(trainer.obs_dims[k]), int(trainer.action_dims[k])

    def cut(name: str, t: torch.Tensor) -> torch.Tensor:
        return _cut(name, t[k].detach().clone(), d, a)

    return {
        "format": MEMBER_FORMAT,
        "key": trainer.keys[k],
        "obs_dim": d,
        "action_dim": a,
        "config": trainer.config.__dict__.copy(),
        "params": {n: cut(n, p) for n, p in trainer.params.items()},
        "adam_m": {n: cut(n, t) for n, t in trainer.adam.first_moment.items()},
        "adam_v": {n: cut(n, t) for n, t in trainer.adam.second_moment.items()},
        "adam_step": int(trainer.adam.steps[k]),
        "obs_rms": trainer.obs_rms[k].state_dict(),
        "ret_rms": trainer.ret_rms[k].state_dict(),
        "iteration": int(trainer.iteration[k]),
        "episodes": int(trainer.episodes[k]),
        "curve": list(trainer.curves[k]),
        "generator": trainer.gens[k].get_state(),
    }


def load_member(trainer: PopulationTrainer, k: int, state: dict) -> None:
    """Put a :func:`member_state` into slot ``k`` (same key, sizes and config)."""
    if not isinstance(state, dict) or state.get("format") != MEMBER_FORMAT:
        raise ValueError("not a ppo-lite member state")
    if state["key"] != trainer.keys[k]:
        raise ValueError(f"member state is for {state['key']!r}, slot {k} is {trainer.keys[k]!r}")
    if (state["obs_dim"], state["action_dim"]) != (trainer.obs_dims[k], trainer.action_dims[k]):
        raise ValueError("member state sizes do not match this slot's env")
    if _with_defaults(state["config"]) != trainer.config.__dict__:
        raise ValueError("member state was written with a different PPOConfig")
    d, a = state["obs_dim"], state["action_dim"]
    with torch.no_grad():
        for name, param in trainer.params.items():
            for target, source in (
                (param, state["params"]),
                (trainer.adam.first_moment[name], state["adam_m"]),
                (trainer.adam.second_moment[name], state["adam_v"]),
            ):
                _cut(name, target[k], d, a).copy_(source[name])
    trainer.adam.steps[k] = state["adam_step"]
    trainer.obs_rms[k].load_state_dict(state["obs_rms"])
    trainer.ret_rms[k].load_state_dict(state["ret_rms"])
    trainer.iteration[k] = state["iteration"]
    trainer.episodes[k] = state["episodes"]
    trainer.curves[k] = [(int(i), float(r)) for i, r in state["curve"]]
    trainer.gens[k].set_state(state["generator"])
    trainer.returns[k] = 0.0


def population_state(trainer: PopulationTrainer) -> dict:
    """Every member's state, in slot order, with the config."""
    return {
        "format": POPULATION_FORMAT,
        "config": trainer.config.__dict__.copy(),
        "members": [member_state(trainer, k) for k in range(trainer.K)],
    }


def _members_of_old(state: dict) -> list[dict]:
    """The member states a ``ppo-lite/1`` population checkpoint holds."""
    out = []
    for k, key in enumerate(state["keys"]):
        d, a = int(state["obs_dims"][k]), int(state["action_dims"][k])

        def cut(tensors: dict, k=k, d=d, a=a) -> dict:
            return {n: _cut(n, t[k].clone(), d, a) for n, t in tensors.items()}

        out.append(
            {
                "format": MEMBER_FORMAT,
                "key": key,
                "obs_dim": d,
                "action_dim": a,
                "config": state["config"],
                "params": cut(state["params"]),
                "adam_m": cut(state["adam_m"]),
                "adam_v": cut(state["adam_v"]),
                "adam_step": int(state["adam_step"][k]),
                "obs_rms": state["obs_rms"][k],
                "ret_rms": state["ret_rms"][k],
                "iteration": int(state["iteration"][k]),
                "episodes": int(state["episodes"][k]),
                "curve": list(state["curves"][k]),
                "generator": state["generators"][k],
            }
        )
    return out


def load_population(trainer: PopulationTrainer, state: dict) -> None:
    """Restore :func:`population_state` output (or a ``ppo-lite/1`` checkpoint) into every
    slot and restart the envs; ValueError for other controllers, sizes or config."""
    found = state.get("format") if isinstance(state, dict) else None
    if found == OLD_POPULATION_FORMAT:
        members = _members_of_old(state)
    elif found == POPULATION_FORMAT:
        members = state["members"]
    elif isinstance(found, str) and found.startswith("ppo-lite/"):
        raise ValueError(
            f"checkpoint format {found!r} was written by a newer ppo-lite; this one reads "
            f"{OLD_POPULATION_FORMAT!r} and {POPULATION_FORMAT!r}"
        )
    else:
        raise ValueError("not a ppo-lite checkpoint (missing or unknown 'format')")
    keys = [m["key"] for m in members]
    if keys != trainer.keys:
        raise ValueError(f"checkpoint is for controllers {keys}, not {trainer.keys}")
    sizes = [(m["obs_dim"], m["action_dim"]) for m in members]
    if sizes != list(zip(trainer.obs_dims.tolist(), trainer.action_dims.tolist(), strict=True)):
        raise ValueError("checkpoint observation/action sizes do not match these envs")
    if _with_defaults(state["config"]) != trainer.config.__dict__:
        raise ValueError("checkpoint was written with a different PPOConfig")
    for k, member in enumerate(members):
        load_member(trainer, k, member)
    trainer.restart()
