"""The CurveTrainer adapter: segments, shards, commits and replay, with a fake executor."""

import functools
import operator
from types import SimpleNamespace

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from codesign.config import RunConfig
from codesign.curvetrainer import StoredTrainer, next_stop
from codesign.progress import QuietReporter
from codesign.store import RunStore


class FakeExecutor:
    """Records jobs; 'trains' by writing a curve point at every even iteration."""

    def __init__(self, workers=2):
        self.workers, self.jobs = workers, []

    def run(self, jobs, progress=None):
        self.jobs.extend(jobs)
        out = []
        for job in jobs:
            res = []
            for b in job.ids:
                curve = [(i, float(b + i)) for i in range(0, job.target + 1, 2)]
                res.append(
                    {
                        "body_id": b,
                        "budget": job.target,
                        "state": b"state",
                        "curve": curve,
                        "episode": {"return": 1.0, "energy": 2.0, "steps": 500},
                    }
                )
            out.append(res)
        return out


def make(tmp_path, every=4, workers=2):
    cfg = RunConfig.from_mapping({"task": "Walker-v0", "checkpoint_every": every})
    store = RunStore.create(tmp_path / "run", cfg, "test")
    bodies = {i: np.full((5, 5), 4) for i in range(10)}
    ex = FakeExecutor(workers)
    return store, ex, StoredTrainer(store, "run", ex, QuietReporter(), bodies)


def test_next_stop():
    assert [next_stop(x, 100) for x in (-1, 0, 99, 100, 150)] == [100, 100, 100, 200, 200]


def test_segments_stop_at_checkpoints_and_never_mix_budgets(tmp_path):
    _store, ex, tr = make(tmp_path)
    tr.train([0, 1, 2], 6)
    assert [(j.start, j.target) for j in ex.jobs] == [(-1, 4), (-1, 4), (4, 6), (4, 6)]
    assert sorted(functools.reduce(operator.iadd, (j.ids for j in ex.jobs[:2]), [])) == [
        0,
        1,
        2,
    ]  # split over 2 shards
    ex.jobs.clear()
    tr.train([0, 1, 2, 3], 8)  # 3 is fresh: it catches up to 6, then all four go on together
    got = [(j.start, j.target, tuple(j.ids)) for j in ex.jobs]
    assert got[0][:2] == (-1, 4)
    assert got[0][2] == (3,)
    assert (4, 6, (3,)) in got
    assert {g[:2] for g in got[-2:]} == {(6, 8)}
    assert all(tr.level_of(m) == 8 for m in range(4))
    for j in ex.jobs:  # trained members carry their committed state, fresh ones none
        assert all((s is None) == (j.start < 0) for s in j.states)


def test_replay_from_the_store_trains_nothing(tmp_path):
    store, ex, tr = make(tmp_path)
    tr.train([0, 1], 8)
    again = StoredTrainer(store, "run", ex, QuietReporter(), tr.bodies)
    n = len(ex.jobs)
    again.train([0, 1], 6)
    again.train([0, 1], 8)
    assert len(ex.jobs) == n
    np.testing.assert_array_equal(again.curve(1)[0], np.arange(0, 9, 2))
    assert store.controllers("run")[0][0] == 8
    assert len(list((store.folder / "controllers").iterdir())) == 2  # old files removed


@given(
    levels=st.lists(st.sampled_from([-1, 3, 4, 7, 8]), min_size=1, max_size=6),
    budget=st.integers(1, 12),
    every=st.integers(1, 5),
)
def test_every_member_reaches_the_budget_in_pure_segments(levels, budget, every):
    ex = FakeExecutor(3)
    store = SimpleNamespace(
        config=RunConfig.from_mapping({"checkpoint_every": every}),
        controllers=lambda kind: {},
        curves=lambda kind: {},
        controller_path=lambda b, kind, t: None,
    )
    tr = StoredTrainer.__new__(StoredTrainer)
    tr.store, tr.kind, tr.executor, tr.reporter = store, "run", ex, QuietReporter()
    tr.config, tr.bodies, tr.curves = store.config, {}, {}
    tr.level = {i: lv for i, lv in enumerate(levels) if lv >= 0}
    tr.files = {}

    def segment(group, start, target):
        assert all(tr.level_of(m) == start for m in group)  # one budget per segment
        assert start < target <= max(budget, start)
        crossing = (start // every + 1) * every
        assert target <= max(every, crossing)  # never past a checkpoint
        for m in group:
            tr.level[m] = target

    tr._segment = segment
    tr.train(list(range(len(levels))), budget)
    for i, lv in enumerate(levels):
        assert tr.level_of(i) == max(lv, budget)
