"""Running mean and variance with SB3 1.4's parallel update (used for obs and returns)."""

from __future__ import annotations

import numpy as np


def _merge(mean, var, count, b_mean, b_var, b_count):
    """Chan et al.'s merge of running (mean, var, count) with a batch's; returns the new three.

    ``count`` may be an array broadcasting against ``mean`` (one count per controller).
    """
    delta = b_mean - mean
    total = count + b_count
    new_mean = mean + delta * b_count / total
    m2 = var * count + b_var * b_count + delta**2 * count * b_count / total
    return new_mean, m2 / total, total


class RunningMeanStd:
    """Mean/variance over all samples seen, merged batch by batch (Chan et al.).

    Starts at mean 0, variance 1 and a pseudo-count of 1e-4, as SB3's VecNormalize does.
    """

    def __init__(self, shape: tuple[int, ...] = (), epsilon: float = 1e-4) -> None:
        self.mean = np.zeros(shape, dtype=np.float64)
        self.var = np.ones(shape, dtype=np.float64)
        self.count = float(epsilon)

    def update(self, batch: np.ndarray) -> None:
        """Merge a batch ``(n, *shape)`` (population variance of the batch)."""
        batch = np.asarray(batch, dtype=np.float64)
        b_mean, b_var, b_count = batch.mean(axis=0), batch.var(axis=0), batch.shape[0]
        self.mean, self.var, self.count = _merge(
            self.mean, self.var, self.count, b_mean, b_var, b_count
        )

    def state_dict(self) -> dict:
        return {"mean": self.mean.copy(), "var": self.var.copy(), "count": self.count}

    def load_state_dict(self, state: dict) -> None:
        self.mean = np.array(state["mean"], dtype=np.float64)
        self.var = np.array(state["var"], dtype=np.float64)
        self.count = float(state["count"])


class RunningMeanStdBatch:
    """K independent :class:`RunningMeanStd` held as ``(K, *shape)`` arrays, merged in one call.

    A population trainer updates every controller's statistics after every env step; one
    vectorised merge replaces K small numpy calls. Each controller's numbers are exactly those
    of its own :class:`RunningMeanStd` (same operations in the same order, elementwise; tested
    bit for bit). With ``dims``, controller k uses the first ``dims[k]`` entries of the last
    axis; the rest (padding) is computed but never read. ``batch[k]`` is a view of controller k
    with the :class:`RunningMeanStd` attributes and state-dict methods.
    """

    def __init__(
        self, K: int, shape: tuple[int, ...] = (), dims=None, epsilon: float = 1e-4
    ) -> None:
        self.mean = np.zeros((K, *shape), dtype=np.float64)
        self.var = np.ones((K, *shape), dtype=np.float64)
        self.count = np.full(K, float(epsilon))
        self.dims = None if dims is None else [int(d) for d in dims]

    def update(self, batch: np.ndarray) -> None:
        """Merge ``batch`` of shape ``(K, n, *shape)``: n new samples for every controller."""
        batch = np.asarray(batch, dtype=np.float64)
        b_mean, b_var, b_count = batch.mean(axis=1), batch.var(axis=1), batch.shape[1]
        count = self.count.reshape(-1, *([1] * (self.mean.ndim - 1)))
        self.mean, self.var, total = _merge(self.mean, self.var, count, b_mean, b_var, b_count)
        self.count = total.reshape(-1)

    def __len__(self) -> int:
        return self.count.shape[0]

    def __getitem__(self, k: int) -> _Member:
        if not -len(self) <= k < len(self):
            raise IndexError(f"controller {k} out of range for {len(self)}")
        return _Member(self, k % len(self))

    def __iter__(self):
        return (self[k] for k in range(len(self)))


class _Member:
    """Controller ``k`` of a :class:`RunningMeanStdBatch` (views of its unpadded entries)."""

    def __init__(self, batch: RunningMeanStdBatch, k: int) -> None:
        self._b, self._k = batch, k

    def _cut(self, arr: np.ndarray) -> np.ndarray:
        row = arr[self._k, ...]  # a view, also for scalar statistics
        return row if self._b.dims is None else row[..., : self._b.dims[self._k]]

    @property
    def mean(self) -> np.ndarray:
        return self._cut(self._b.mean)

    @property
    def var(self) -> np.ndarray:
        return self._cut(self._b.var)

    @property
    def count(self) -> float:
        return float(self._b.count[self._k])

    def state_dict(self) -> dict:
        return {"mean": self.mean.copy(), "var": self.var.copy(), "count": self.count}

    def load_state_dict(self, state: dict) -> None:
        mean = np.array(state["mean"], dtype=np.float64)
        var = np.array(state["var"], dtype=np.float64)
        if mean.shape != self.mean.shape or var.shape != self.var.shape:
            raise ValueError(f"statistics of shape {mean.shape}, expected {self.mean.shape}")
        self._cut(self._b.mean)[...] = mean
        self._cut(self._b.var)[...] = var
        self._b.count[self._k] = float(state["count"])
