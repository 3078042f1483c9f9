"""The engine's compiled code: where numba keeps it, and compiling it once before workers
start (so that N workers load one cache instead of compiling N times at once, which looks
like a hang on a first run)."""

from __future__ import annotations

import os
import time
from pathlib import Path


def cache_dir() -> Path:
    """Where numba keeps voxelsim's compiled kernels (``NUMBA_CACHE_DIR`` if set)."""
    import importlib.util

    root = os.environ.get("NUMBA_CACHE_DIR")
    spec = importlib.util.find_spec("voxelsim")
    package = Path(spec.origin).parent if spec and spec.origin else Path(".")
    if root:  # numba mirrors the package's path under the cache root
        return Path(root) / str(package).lstrip(os.sep)
    return package / "__pycache__"


def cached_kernels() -> int:
    """How many compiled kernels numba has cached for voxelsim (0 on a first run)."""
    folder = cache_dir()
    return len(list(folder.glob("*.nbi"))) if folder.is_dir() else 0


def warm_up(task: str = "Walker-v0") -> float:
    """Step the engine as training and evaluation do (four worlds of one body, and one), so
    that every kernel is compiled (or loaded from the cache); returns the seconds it took."""
    import numpy as np

    import voxelgym

    t0 = time.perf_counter()
    body = np.array([[3, 3, 3, 3, 3]] * 2 + [[3, 3, 0, 3, 3]] * 3)
    pad = voxelgym.max_dims(task)
    for copies in (4, 1):
        env = voxelgym.VoxelVectorEnv([body] * copies, task, action_shift=True, pad_to=pad)
        env.reset(seed=0)
        for _ in range(3):
            env.step(np.zeros((copies, pad[1])))
    return time.perf_counter() - t0
