"""Training segments: what one worker does with one shard of the population.

A segment takes members that all stand at the same budget (fresh members at -1), builds one
batched ``ppo_lite.PopulationTrainer`` over one ``voxelgym.VoxelVectorEnv`` (4 envs per member,
controller-major), trains to the target budget and returns every member's state, curve and
one deterministic evaluation episode with its actuation energy. Members learn independently
of each other; the envs restart at each segment start (ppo-lite's restart rule), which is why
segment boundaries are fixed by the config and never by when a run was interrupted.
"""

from __future__ import annotations

import io
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from codesign.engine import one_thread


@dataclass
class SegmentJob:
    """Train ``ids`` (bodies ``bodies``) from their common budget ``start`` to ``target``."""

    task: str
    ids: list[int]
    bodies: list[np.ndarray]
    seeds: list[int]
    keys: list[str]
    states: list[bytes | None]
    start: int
    target: int
    ppo: dict = field(default_factory=dict)
    task_module: str = ""  # imported before the task is looked up (codesign.tasks)

    @property
    def iterations(self) -> int:
        return self.target - self.start


def ppo_config(eval_interval: int):
    """The paper's PPO (ppo-lite defaults, v1 action convention) with the run's interval."""
    import ppo_lite as pl

    return pl.PPOConfig(eval_interval=int(eval_interval), action_shift=True)


def member_seed(run_seed: int, kind: str, body_id: int) -> int:
    """A controller's seed, derived from the run seed, the kind of training and the body."""
    kind_code = {"run": 0, "reeval": 1}[kind]
    return int(np.random.SeedSequence([run_seed, kind_code, body_id]).generate_state(1)[0])


def _dump(state: dict) -> bytes:
    import torch

    buf = io.BytesIO()
    torch.save(state, buf)
    return buf.getvalue()


def _load(data: bytes) -> dict:
    import torch

    return torch.load(io.BytesIO(data), weights_only=False)


def evaluation_episode(
    trainer, env, shift: float = 1.0, on_step: Callable[[int], None] | None = None
) -> list[dict]:
    """One deterministic episode per controller: return, steps, and the actuation energy
    ``sum_t sum_actuators |a - 1|`` of the applied (shifted, clipped) actions, the deviation
    of every actuator's target length from its rest length (cost of work's numerator).
    ``on_step(t)`` runs after the reset (t = 0) and after every step t (e.g. to grab frames)."""
    import ppo_lite as pl
    from voxelgym.envs import ACTION_HIGH, ACTION_LOW  # physics §3.1, one definition

    mask = np.arange(trainer.A)[None] < np.asarray(trainer.action_dims)[:, None]
    energy = np.zeros(trainer.K)

    def add_energy(actions: np.ndarray, running: np.ndarray) -> None:
        applied = np.clip(actions + shift, ACTION_LOW, ACTION_HIGH)
        energy[:] += np.where(running, (np.abs(applied - 1.0) * mask).sum(axis=1), 0.0)

    total, steps = pl.evaluation_episode(env, trainer.act, trainer.K, add_energy, on_step)
    return [
        dict(**{"return": float(total[k])}, energy=float(energy[k]), steps=int(steps[k]))
        for k in range(trainer.K)
    ]


def task_envs(
    task: str,
    bodies: list[np.ndarray],
    copies: int,
    action_shift: bool,
    render_mode: str | None = None,
):
    """The vector env codesign trains, evaluates and renders in: ``copies`` envs of each body
    (body-major), truncation at the task's registered episode
    length, and one padded shape per task whatever the bodies, so that a body trains bit for
    bit the same whichever bodies share its batch."""
    import voxelgym

    pad = voxelgym.max_dims(task, np.asarray(bodies[0]).shape)
    return voxelgym.VoxelVectorEnv(
        [b for b in bodies for _ in range(copies)],
        task,
        max_episode_steps=voxelgym.task(task).max_episode_steps,
        action_shift=action_shift,
        pad_to=pad,
        render_mode=render_mode,
    )


def split_timing(results: list[dict]) -> tuple[list[dict], dict[str, float]]:
    """A shard's member results without their ``seconds`` (where the time went, which is not
    a result: executors and pools take it off before anyone stores, caches or compares), and
    those seconds summed over the members."""
    total: dict[str, float] = {}
    clean = []
    for member in results:
        for phase, value in member.get("seconds", {}).items():
            total[phase] = total.get(phase, 0.0) + value
        clean.append({k: v for k, v in member.items() if k != "seconds"})
    return clean, total


def run_segment(job: SegmentJob, progress: Callable[[int], None] | None = None) -> list[dict]:
    """Train one segment; ``progress(iterations_done)`` after every PPO iteration. It trains
    on one numba and one torch thread wherever it runs, as in a worker, so its results never
    depend on the process it ran in and the engine only needs the kernels a worker uses."""
    with one_thread():
        return _train_segment(job, progress)


def _train_segment(job: SegmentJob, progress: Callable[[int], None] | None) -> list[dict]:
    if job.task_module:
        from codesign.tasks import import_module

        import_module(job.task_module)
    from codesign.gymenvs import is_registry_task

    if is_registry_task(job.task):  # the batched engine: the whole shard in one trainer
        return _train_members(job, list(range(len(job.ids))), progress)
    results = []  # the general path: each body in a trainer (and single envs) of its own
    for k in range(len(job.ids)):
        done_before = k * job.iterations

        def each(done: int, before: int = done_before) -> None:
            if progress is not None:
                progress((before + done) // len(job.ids))

        results += _train_members(job, [k], each)
    return results


def member_envs(
    task: str,
    bodies: list[np.ndarray],
    copies: int,
    action_shift: bool,
    render_mode: str | None = None,
):
    """The training (or evaluation, or render) env of a group of members: voxelgym's batched
    vector env for a registry task, single envs behind the vector interface for any other env
    id (one body at a time: the general path)."""
    from codesign.gymenvs import SingleEnvVector, is_registry_task

    if is_registry_task(task):
        return task_envs(task, bodies, copies, action_shift, render_mode)
    if len(bodies) != 1:
        raise ValueError("the general path trains one body per trainer")
    return SingleEnvVector(task, bodies[0], copies, action_shift, render_mode=render_mode)


def _train_members(job: SegmentJob, members: list[int], progress) -> list[dict]:
    """Train ``members`` (indices into the job) together from ``job.start`` to its target."""
    import ppo_lite as pl

    cfg = ppo_config(**job.ppo)
    bodies = [job.bodies[k] for k in members]
    env = member_envs(job.task, bodies, cfg.num_envs, cfg.action_shift)
    eval_env = member_envs(job.task, bodies, 1, cfg.action_shift)
    K = len(members)
    trainer = pl.PopulationTrainer(env, eval_env, K, cfg, seeds=[job.seeds[k] for k in members],
                                   keys=[job.keys[k] for k in members])  # fmt: skip
    states = [job.states[k] for k in members]
    loaded = [s is not None for s in states]
    if any(loaded):
        if not all(loaded):
            raise ValueError("a segment mixes fresh and trained members")
        for k, data in enumerate(states):
            trainer.load_member(k, _load(data))
        trainer.restart()
    if not (trainer.iteration == job.start + 1).all():
        raise ValueError(f"members are not at budget {job.start}: {trainer.iteration - 1}")
    for done in range(job.iterations):
        trainer.train(1)
        if progress is not None:
            progress(done + 1)
    before_episode = time.perf_counter()
    episodes = evaluation_episode(trainer, eval_env, 1.0 if cfg.action_shift else 0.0)
    seconds = dict(trainer.phase_seconds)
    seconds["evaluation"] += time.perf_counter() - before_episode
    return [
        {
            "body_id": job.ids[m],
            "budget": job.target,
            "state": _dump(trainer.member_state(k)),
            "curve": list(trainer.curves[k]),
            "stats": list(trainer.stats[k]),  # this segment's iterations
            "episode": episodes[k],
            # the shard's phases, an equal share per member (they trained as one batch):
            # where the time went, read by the pool's counters, never stored as a result
            "seconds": {phase: value / K for phase, value in seconds.items()},
        }
        for k, m in enumerate(members)
    ]
