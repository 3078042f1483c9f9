"""A body's training depends only on its body and seed, never on its batch-mates."""

import numpy as np
import torch

from codesign.training import SegmentJob, member_seed, run_segment

BODIES = [
    np.array(
        [[3, 3, 3, 3, 3], [3, 3, 3, 3, 3], [3, 3, 0, 3, 3], [3, 3, 0, 3, 3], [3, 3, 0, 3, 3]]
    ),
    np.array(
        [[0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 4, 4, 4, 0], [1, 2, 2, 2, 1], [4, 0, 0, 0, 4]]
    ),
    np.array(
        [[0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [3, 1, 1, 1, 3]]
    ),
]


def job(ids, start=-1, target=4, states=None):
    return SegmentJob(
        task="Walker-v0",
        ids=ids,
        bodies=[BODIES[i] for i in ids],
        seeds=[member_seed(7, "run", i) for i in ids],
        keys=[f"run-{i}" for i in ids],
        states=states or [None] * len(ids),
        start=start,
        target=target,
        ppo={"eval_interval": 2},
    )


def test_batched_equals_alone_bit_for_bit():
    torch.set_num_threads(1)
    together = {r["body_id"]: r for r in run_segment(job([0, 1, 2]))}
    for i in range(3):
        (alone,) = run_segment(job([i]))
        assert alone["curve"] == together[i]["curve"]
        assert alone["episode"] == together[i]["episode"]
    # and the next segment, from the committed states, in another grouping
    nxt = run_segment(job([2, 0], 4, 6, [together[2]["state"], together[0]["state"]]))
    (alone,) = run_segment(job([0], 4, 6, [together[0]["state"]]))
    assert alone["curve"] == nxt[1]["curve"]
    assert len(alone["curve"]) > len(together[0]["curve"])


def test_energy_counts_actuation_only():
    (r,) = run_segment(job([2], target=0))
    ep = r["episode"]
    assert ep["steps"] == 500
    assert 0 < ep["energy"] <= 500 * 2 * 0.6  # two actuators, |a - 1| <= 0.6 each


def test_worker_processes_run_single_threaded_pools():
    """Two workers on two cores must not start a numba or torch pool each (oversubscription)."""
    from codesign.pool import executor as run_executor

    executor = run_executor(2)  # a run's own workers: the same engine as a study's pool
    try:
        assert executor.thread_counts() == [{"numba": 1, "torch": 1}] * 2
    finally:
        executor.close()


def test_codesigns_envs_truncate_at_every_tasks_registered_length():
    """Training, evaluation and render envs (``task_envs``) end episodes where EvoGym's
    registration does: 300 to 1000 steps by task, not one length for all."""
    import voxelgym
    from codesign.training import task_envs

    for name, spec in sorted(voxelgym.TASKS.items()):
        for copies in (4, 1):
            env = task_envs(name, [BODIES[0]], copies, action_shift=True)
            assert env.episode_limits.tolist() == [spec.max_episode_steps] * copies, name


def test_an_evaluation_episode_runs_to_a_short_tasks_registered_length():
    import dataclasses

    import voxelgym

    short = dataclasses.replace(job([0], target=0), task="Thrower-v0")
    (result,) = run_segment(short)
    assert voxelgym.task("Thrower-v0").max_episode_steps == 300
    assert result["episode"]["steps"] == 300
