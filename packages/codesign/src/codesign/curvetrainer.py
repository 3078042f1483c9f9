"""The ``adacontrol.CurveTrainer`` the schedules see: trains members in committed segments.

``train(members, budget)`` brings every member below ``budget`` up to it. Members at the
lowest budget train together first (so a segment never mixes budgets), segments stop at
multiples of ``checkpoint_every`` and at the next member's budget, each segment is split into
one shard per worker (results do not depend on the split: every batch is padded to the
task's largest body), and each finished segment commits controllers, curve points and episodes
to the store in one transaction. Members already trained far enough (a resumed run replaying
its past) are skipped, which is what makes resume exact and free.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np

from codesign.store import RunStore
from codesign.training import SegmentJob, member_seed
from codesign.workers import Executor


def next_stop(level: int, every: int) -> int:
    """First checkpoint budget after ``level`` (fresh members stand at -1)."""
    return max(every, (level // every + 1) * every)


class StoredTrainer:
    """CurveTrainer over the run store for one kind of training (``run`` or ``reeval``)."""

    def __init__(
        self,
        store: RunStore,
        kind: str,
        executor: Executor,
        reporter,
        bodies: dict[int, np.ndarray] | None = None,
    ) -> None:
        self.store, self.kind, self.executor, self.reporter = store, kind, executor, reporter
        self.config = store.config
        self.bodies: dict[int, np.ndarray] = dict(bodies or {})
        committed = store.controllers(kind)
        self.level = {b: budget for b, (budget, _) in committed.items()}
        self.files = {b: path for b, (_, path) in committed.items()}
        self.curves = store.curves(kind)

    def level_of(self, member: Hashable) -> int:
        return self.level.get(int(member), -1)

    def curve(self, member: Hashable) -> tuple[np.ndarray, np.ndarray]:
        pts = self.curves.get(int(member), [])
        it = np.array([p[0] for p in pts], dtype=float)
        ret = np.array([p[1] for p in pts], dtype=float)
        return it, ret

    def train(self, members: Sequence[Hashable], budget: int) -> None:
        members = [int(m) for m in members]
        while True:
            need = [m for m in members if self.level_of(m) < budget]
            if not need:
                return
            lo = min(self.level_of(m) for m in need)
            group = sorted(m for m in need if self.level_of(m) == lo)
            higher = [self.level_of(m) for m in need if self.level_of(m) > lo]
            stop = min([budget, *higher, next_stop(lo, self.config.checkpoint_every)])
            self._segment(group, lo, stop)

    def _segment(self, group: list[int], start: int, target: int) -> None:
        cfg = self.config
        shards = [
            list(map(int, s))
            for s in np.array_split(group, min(self.executor.workers, len(group)))
        ]
        jobs = []
        for ids in shards:
            missing = [m for m in ids if m not in self.bodies]
            if missing:
                raise KeyError(f"no body known for members {missing}")
            jobs.append(
                SegmentJob(
                    task=cfg.task,
                    ids=ids,
                    bodies=[self.bodies[m] for m in ids],
                    seeds=[member_seed(cfg.seed, self.kind, m) for m in ids],
                    keys=[f"{self.kind}-{m}" for m in ids],
                    states=[self.files[m].read_bytes() if start >= 0 else None for m in ids],
                    start=start,
                    target=target,
                    ppo={"eval_interval": cfg.eval_interval},
                    task_module=cfg.task_module,
                )
            )
        sizes = [len(j.ids) for j in jobs]
        done = [0] * len(jobs)
        self.reporter.segment_started(self.kind, group, start, target)

        def progress(i: int, n: int) -> None:
            done[i] = n
            self.reporter.segment_progress(sum(d * k for d, k in zip(done, sizes, strict=True)))

        results = [r for shard in self.executor.run(jobs, progress) for r in shard]
        for r in results:
            path = self.store.controller_path(r["body_id"], self.kind, target)
            tmp = path.with_suffix(".tmp")
            tmp.write_bytes(r.pop("state"))
            tmp.replace(path)
            r["file"] = path
        self.store.commit_training(self.kind, results)
        for r in results:
            b = r["body_id"]
            self.level[b], self.files[b] = target, r["file"]
            self.curves[b] = [(int(i), float(v)) for i, v in r["curve"]]
        self.reporter.segment_done(self.kind, group, start, target)
