"""The study's segment cache: a member-segment trained once is read back bit for bit, only
the members it lacks are trained, and a study's exports are the same with and without it."""

import dataclasses
import json
import threading
import time

import numpy as np
from helpers import TINY_RUNS, codesign, study_exports

from codesign.segcache import CachedExecutor, SegmentCache, member_key
from codesign.training import SegmentJob, member_seed
from codesign.workers import LocalExecutor

BODIES = {
    0: np.array([[3, 3, 3, 3, 3], [3, 3, 3, 3, 3], [3, 3, 0, 3, 3], [3, 3, 0, 3, 3],
                 [3, 3, 0, 3, 3]]),
    1: np.array([[0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 4, 4, 4, 0], [1, 2, 2, 2, 1],
                 [4, 0, 0, 0, 4]]),
    2: np.array([[0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0],
                 [3, 1, 1, 1, 3]]),
}  # fmt: skip


def job(ids, target=2):
    return SegmentJob(task="Walker-v0", ids=ids, bodies=[BODIES[i] for i in ids],
                      seeds=[member_seed(3, "run", i) for i in ids],
                      keys=[f"run-{i}" for i in ids], states=[None] * len(ids), start=-1,
                      target=target, ppo={"eval_interval": 1})  # fmt: skip


class Counting(LocalExecutor):
    """The in-process executor, counting the members it trains."""

    trained: list[int]

    def run(self, jobs, progress=None):
        self.trained = [m for j in jobs for m in j.ids]
        return super().run(jobs, progress)


def _same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for name in a:
        assert a[name] == b[name], name


def test_only_members_the_cache_lacks_are_trained_and_hits_are_bit_identical(tmp_path):
    plain = [r for shard in LocalExecutor().run([job([0, 1]), job([2])]) for r in shard]
    inner = Counting()
    cached = CachedExecutor(inner, SegmentCache(tmp_path / "cache"))
    first = cached.run([job([0]), job([1])])
    assert inner.trained == [0, 1]
    seen = []
    again = cached.run([job([0, 1, 2])], progress=lambda i, n: seen.append((i, n)))
    assert inner.trained == [2]  # 0 and 1 read back
    assert seen[-1] == (0, 3)  # training to 2 from fresh runs updates 0..2
    for result, reference in zip(again[0], plain, strict=True):
        _same(result, reference)
    _same(first[0][0], plain[0])
    stats = json.loads((tmp_path / "cache" / "stats.json").read_text())
    assert stats == {"hits": 2, "misses": 3, "iterations_served": 6, "iterations_trained": 9}
    inner.trained = []
    both = cached.run([job([0, 2])])
    assert inner.trained == []  # every member read back: the inner executor is not called
    assert [r["body_id"] for r in both[0]] == [0, 2]


def test_the_key_covers_every_input_of_a_member(tmp_path):
    base = job([0])
    key = member_key(base, 0)
    changed = [
        dataclasses.replace(base, task="Carrier-v0"),
        dataclasses.replace(base, bodies=[BODIES[1]]),
        dataclasses.replace(base, seeds=[base.seeds[0] + 1]),
        dataclasses.replace(base, keys=["reeval-0"]),
        dataclasses.replace(base, states=[b"a state"]),
        dataclasses.replace(base, start=0),
        dataclasses.replace(base, target=3),
        dataclasses.replace(base, ppo={"eval_interval": 2}),
    ]
    keys = {member_key(j, 0) for j in changed}
    assert key not in keys
    assert len(keys) == len(changed)
    assert member_key(dataclasses.replace(base, ids=[7]), 0) == key  # the id is in seed, key


def test_a_damaged_entry_is_trained_again(tmp_path):
    cache = SegmentCache(tmp_path / "cache")
    inner = Counting()
    reference = CachedExecutor(inner, cache).run([job([1])])[0][0]
    (entry,) = (tmp_path / "cache").rglob("*.pkl")
    entry.write_bytes(entry.read_bytes()[:100])
    again = CachedExecutor(inner, cache).run([job([1])])[0][0]
    assert inner.trained == [1]
    _same(again, reference)


def test_a_study_gives_the_same_exports_with_and_without_the_cache(plan_file, whole, tmp_path):
    stats = json.loads((whole / "cache" / "stats.json").read_text())
    assert stats["hits"] > 0  # fixed:4 and AdaControl (L = 4) share generation 0 of a seed
    folder = tmp_path / "uncached"
    out = codesign("study", str(plan_file), "--out", str(folder), "--workers", "2",
                   "--no-segment-cache", "--quiet")  # fmt: skip
    assert "4/4 runs finished" in out.stdout
    assert not (folder / "cache").exists()
    assert sorted(p.name for p in (folder / "runs").iterdir()) == sorted(TINY_RUNS)
    assert study_exports(folder) == study_exports(whole)


class Gated(Counting):
    """Counting, but training starts only when ``gate`` opens (or fails, with ``fail``)."""

    def __init__(self, fail: bool = False) -> None:
        super().__init__()
        self.gate, self.fail, self.trained = threading.Event(), fail, []

    def run(self, jobs, progress=None):
        assert self.gate.wait(timeout=60)
        if self.fail:
            raise RuntimeError("the worker pool failed")
        return super().run(jobs, progress)


def _run_in_thread(executor, jobs):
    out: dict = {}

    def target():
        try:
            out["result"] = executor.run(jobs)
        except Exception as exc:  # the test reads it
            out["error"] = exc

    thread = threading.Thread(target=target)
    thread.start()
    return thread, out


def _wait_until(condition) -> None:
    for _ in range(600):
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError("timed out")


def test_a_member_another_run_is_training_is_waited_for_not_trained_twice(tmp_path):
    """Two runs open at once reach the same segment: the second waits for the first's result
    (the same bytes) instead of training it again, and trains only what the first lacks."""
    cache = SegmentCache(tmp_path / "cache")
    first, second = Gated(), Counting()
    thread, out = _run_in_thread(CachedExecutor(first, cache), [job([0, 1])])
    _wait_until(lambda: len(cache._training) == 2)
    waiting, out2 = _run_in_thread(CachedExecutor(second, cache), [job([0, 1, 2])])
    _wait_until(lambda: len(cache._training) == 3)  # member 2 claimed by the second
    first.gate.set()
    thread.join(60)
    waiting.join(60)
    assert first.trained == [0, 1]
    assert second.trained == [2]  # 0 and 1 waited for
    plain = [r for shard in LocalExecutor().run([job([0, 1, 2])]) for r in shard]
    for result, reference in zip(out2["result"][0], plain, strict=True):
        _same(result, reference)
    for result, reference in zip(out["result"][0], plain[:2], strict=True):
        _same(result, reference)
    assert cache._training == {}
    stats = json.loads((tmp_path / "cache" / "stats.json").read_text())
    assert (stats["hits"], stats["misses"]) == (2, 3)


def test_a_member_whose_trainer_failed_is_trained_by_the_run_waiting_for_it(tmp_path):
    cache = SegmentCache(tmp_path / "cache")
    failing = Gated(fail=True)
    thread, out = _run_in_thread(CachedExecutor(failing, cache), [job([1])])
    _wait_until(lambda: len(cache._training) == 1)
    second, awaits = Counting(), []
    claim = cache.claim

    def recording_claim(keys, found):
        claimed, awaited = claim(keys, found)
        awaits.append(len(awaited))
        return claimed, awaited

    cache.claim = recording_claim
    waiting, out2 = _run_in_thread(CachedExecutor(second, cache), [job([1])])
    _wait_until(lambda: awaits == [1])  # the second waits on the first's claim
    failing.gate.set()
    thread.join(60)
    waiting.join(60)
    assert isinstance(out["error"], RuntimeError)
    assert second.trained == [1]
    _same(out2["result"][0][0], LocalExecutor().run([job([1])])[0][0])
    assert cache._training == {}
