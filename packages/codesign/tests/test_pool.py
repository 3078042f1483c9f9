"""The local shard pool: results equal training in this process, a killed worker costs only
a retry of its shard, and queued shards go in priority order."""

import os
import signal
import threading

import numpy as np
import pytest

from codesign.pool import RETRIES, LocalPool, PoolStats
from codesign.training import SegmentJob, member_seed, run_segment
from codesign.workers import WorkerError

BODY = np.array(
    [[0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 4, 4, 4, 0], [1, 2, 2, 2, 1], [4, 0, 0, 0, 4]]
)


def job(body_id: int, target: int = 3) -> SegmentJob:
    return SegmentJob(
        task="Walker-v0",
        ids=[body_id],
        bodies=[BODY],
        seeds=[member_seed(5, "run", body_id)],
        keys=[f"run-{body_id}"],
        states=[None],
        start=-1,
        target=target,
        ppo={"eval_interval": 2},
    )


@pytest.fixture(scope="module")
def reference():
    import torch

    torch.set_num_threads(1)
    return run_segment(job(0, target=5))


def test_a_killed_worker_is_replaced_and_its_shard_gives_the_same_bytes(reference):
    with LocalPool(1) as pool:
        killed = threading.Event()
        pid = pool.worker_pids()[0]

        def progress(done: int) -> None:
            if done == 2 and not killed.is_set():  # mid-shard: two of six iterations done
                killed.set()
                os.kill(pid, signal.SIGKILL)

        result = pool.submit(job(0, target=5), priority=0, progress=progress).result(timeout=300)
        assert killed.is_set()
        assert pool.worker_pids()[0] != pid  # a new worker took the shard again
        assert pool.stats.retried == 1
    assert result[0]["curve"] == reference[0]["curve"]
    assert result[0]["state"] == reference[0]["state"]
    assert result[0]["episode"] == reference[0]["episode"]


def test_a_shard_that_keeps_killing_its_worker_fails_its_run_only():
    with LocalPool(1) as pool:

        def kill_every_time(done: int) -> None:
            os.kill(pool.worker_pids()[0], signal.SIGKILL)

        doomed = pool.submit(job(1), priority=0, progress=kill_every_time)
        with pytest.raises(WorkerError, match=f"failed {RETRIES + 1} times"):
            doomed.result(timeout=300)
        assert pool.submit(job(2, target=0), priority=0).result(timeout=300)[0]["curve"] == []


def test_queued_shards_go_lowest_priority_first():
    order = []
    with LocalPool(1) as pool:
        started = threading.Event()
        first = pool.submit(job(3, target=1), priority=9, progress=lambda n: started.set())
        assert started.wait(timeout=300)  # the idle worker took it; the others queue behind
        rest = [pool.submit(job(10 + p, target=0), priority=p) for p in (5, 1, 3)]
        for future, name in zip([first, *rest], [9, 5, 1, 3], strict=True):
            future.add_done_callback(lambda f, name=name: order.append(name))
        for future in [first, *rest]:
            future.result(timeout=300)
        assert pool.stats.shards == 4
        assert pool.stats.body_iterations == 2 + 3 * 1
    assert order == [9, 1, 3, 5]


def test_a_failing_shard_reports_the_error_and_the_pool_goes_on():
    bad = job(4)
    bad.task = "Nowhere-v0"
    with LocalPool(1) as pool:
        with pytest.raises(WorkerError, match="a worker failed"):
            pool.submit(bad, priority=0).result(timeout=300)
        assert pool.submit(job(5, target=0), priority=0).result(timeout=300)[0]["budget"] == 0


def test_the_pool_counts_where_the_workers_time_goes():
    """The shards' phases (rollout, update, evaluation) sum within their busy time, a gap
    with no shard queued counts as every worker idle, and the shares add up to 1."""
    import time

    with LocalPool(1) as pool:
        pool.submit(job(1), priority=0).result(timeout=300)
        time.sleep(0.6)  # the run "fits and decides": no shard queued or running
        result = pool.submit(job(2), priority=0).result(timeout=300)
        stats = pool.stats
        assert "seconds" not in result[0]  # counted, then taken off: not a result
        assert all(stats.phase_seconds[p] > 0 for p in ("rollout", "update", "evaluation"))
        assert sum(stats.phase_seconds.values()) <= stats.busy_seconds
        assert stats.idle_seconds >= 0.5
        shares = stats.time_shares(pool.workers)
    assert set(shares) == {"rollout", "update", "evaluation", "shard setup", "all idle",
                           "partly idle"}  # fmt: skip
    assert sum(shares.values()) == pytest.approx(1.0, abs=0.05)
    assert shares["all idle"] > 0
    assert stats.time_text(pool.workers).startswith("rollout ")


def test_time_text_is_empty_before_any_shard_finished():
    """A resumed study replays its stored generations before its first shard returns: no
    line of shares of no work (it read "partly idle 100%")."""
    stats = PoolStats(first_shard=0.0)
    assert stats.time_text(2) == ""
