"""A single run's own workers are the study pool's engine: a worker killed mid-shard is
replaced, its shard runs again, and the run ends with the bytes of an uninterrupted run."""

import os
import signal
from typing import ClassVar

from helpers import TINY, exports

import codesign.pool as pool_module
from codesign.config import RunConfig
from codesign.progress import reporter
from codesign.run import start


def tiny_config() -> RunConfig:
    flags = dict(zip(TINY[::2], TINY[1::2], strict=True))
    values = {flag.lstrip("-").replace("-", "_"): value for flag, value in flags.items()}
    return RunConfig.from_mapping({"task": "Walker-v0", "seed": 2, **values}).validate()


class KillOnce(pool_module.LocalPool):
    """A run's pool that SIGKILLs the worker of the first shard to report two iterations."""

    made: ClassVar[list] = []

    def __init__(self, workers: int) -> None:
        super().__init__(workers)
        self.kills = 0
        KillOnce.made.append(self)

    def submit(self, job, priority, progress=None):
        def watch(done: int) -> None:
            if done >= 2 and self.kills == 0:
                (slot,) = [s for s in self._slots if s.item is not None and s.item.job is job]
                self.kills += 1
                os.kill(slot.proc.pid, signal.SIGKILL)
            if progress is not None:
                progress(done)

        return super().submit(job, priority, watch)


def test_a_run_replaces_a_killed_worker_and_gives_the_same_results(tmp_path, monkeypatch):
    cfg = tiny_config()
    whole = tmp_path / "whole"
    start(whole, cfg, 1, reporter("quiet"))
    monkeypatch.setattr(pool_module, "LocalPool", KillOnce)
    killed = tmp_path / "killed"
    summary = start(killed, cfg, 2, reporter("quiet"))
    (pool,) = KillOnce.made
    assert pool.kills == 1
    assert pool.stats.retried == 1  # the dead worker's shard ran again on a fresh worker
    assert summary.finished
    assert exports(killed) == exports(whole)
