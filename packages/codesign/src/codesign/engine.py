"""The engine's compiled code: where numba keeps it, and compiling it once before workers
start (so that N workers load one cache instead of compiling N times at once, which looks
like a hang on a first run)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def cache_dir() -> Path:
    """Where numba keeps voxelsim's compiled kernels: numba's own answer for one of them
    (next to the source, or under ``NUMBA_CACHE_DIR`` or the user's cache when set or when
    the package folder is read-only)."""
    from numba.core.registry import CPUDispatcher

    import voxelsim._kernels as kernels

    for value in vars(kernels).values():
        if isinstance(value, CPUDispatcher) and value._cache is not None:
            path = getattr(value._cache, "_cache_path", None)
            if path:
                return Path(path)
    return Path(kernels.__file__).parent / "__pycache__"


def cached_kernels() -> int:
    """How many compiled kernels numba has cached for voxelsim (0 on a first run)."""
    folder = cache_dir()
    return len(list(folder.glob("*.nbi"))) if folder.is_dir() else 0


# How many of the engine's kernels (signatures) a cold warm-up compiles: 130 when counted by
# benchmarks/first_run.py on 2026-12-21. Only the progress display's "of about" uses it.
COLD_KERNELS = 130


def _kernel_listener(on_kernel):
    """A numba compile-event listener calling ``on_kernel(name, count)`` as each of the
    engine's kernels (voxelsim's and voxelgym's, not numba's own helpers) starts compiling
    (``count``: the engine's kernels started so far)."""
    from numba.core import event

    class KernelListener(event.Listener):
        count = 0

        def on_start(self, ev) -> None:
            fn = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
            if fn is None or not fn.__module__.startswith(("voxelsim.", "voxelgym.")):
                return
            self.count += 1
            on_kernel(f"{fn.__module__}.{fn.__qualname__}", self.count)

        def on_end(self, ev) -> None:
            pass

    return KernelListener()


@contextmanager
def one_thread() -> Iterator[None]:
    """numba and torch on one thread inside the block, as in a worker: voxelsim then steps
    through its one-thread entry (the one a worker compiles) and PPO's floating-point sums
    are a worker's; the process's own counts come back after it."""
    import numba
    import torch

    numba_threads, torch_threads = numba.get_num_threads(), torch.get_num_threads()
    numba.set_num_threads(1)
    torch.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(numba_threads)
        torch.set_num_threads(torch_threads)


def warm_up(task: str = "Walker-v0", on_kernel=None) -> float:
    """Step the engine as training and evaluation do (four worlds of one body, and one, on
    one thread as in a worker), so that every kernel they use is compiled (or loaded
    from the cache); returns the seconds it took. ``on_kernel(name, count)`` is told each
    kernel numba starts to compile (for a progress display)."""
    if on_kernel is not None:
        from numba.core import event

        with event.install_listener("numba:compile", _kernel_listener(on_kernel)):
            return warm_up(task)
    import numpy as np

    import voxelgym

    t0 = time.perf_counter()
    body = np.array([[3, 3, 3, 3, 3]] * 2 + [[3, 3, 0, 3, 3]] * 3)
    pad = voxelgym.max_dims(task)
    with one_thread():
        for copies in (4, 1):
            env = voxelgym.VoxelVectorEnv([body] * copies, task, action_shift=True, pad_to=pad)
            env.reset(seed=0)
            for _ in range(3):
                env.step(np.zeros((copies, pad[1])))
    return time.perf_counter() - t0
