"""The engine's compiled-code cache as codesign reports and prepares it."""

import os
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from codesign import engine
from codesign.cli import main

COMPILE_ONE_KERNEL = """
from codesign import engine
before = engine.cached_kernels()
from voxelsim._geometry import seg_gap  # one small cached kernel: compiled and stored
seg_gap(0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0, 1.0)
print(engine.cache_dir(), before, engine.cached_kernels())
"""


def test_the_cache_folder_is_where_numba_stores_the_kernels(tmp_path):
    """With NUMBA_CACHE_DIR set (read by numba at import, so in a fresh process): the folder
    is under it, empty at first, and holds the kernel numba has just compiled."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run(
        [sys.executable, "-c", COMPILE_ONE_KERNEL], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    folder, before, after = out.stdout.split()
    assert Path(folder).parent == tmp_path
    assert (int(before), int(after)) == (0, 1)
    assert [p.name.split("-")[0] for p in Path(folder).glob("*.nbi")] == ["_geometry.seg_gap"]


def test_doctor_reports_versions_caches_and_cores():
    out = CliRunner().invoke(main, ["doctor"])
    assert out.exit_code == 0
    assert "codesign" in out.output
    assert "voxelsim" in out.output
    assert f"engine cache   {engine.cache_dir()}" in out.output
    kernels = engine.cached_kernels()
    state = f"{kernels} compiled kernels" if kernels else "empty: the first run compiles"
    assert state in out.output
    assert "cores" in out.output


def test_the_warm_up_steps_the_engine():
    assert engine.warm_up() > 0


def test_the_warm_up_prepares_the_workers_step_entry_and_keeps_the_thread_count():
    """A worker steps on one numba thread, through voxelsim's one-thread entry: the warm-up
    compiles (or loads) that entry, and gives the process back its own thread count."""
    import numba

    from voxelsim import _kernels

    threads = numba.get_num_threads()
    engine.warm_up()
    assert _kernels.step_serial.signatures
    assert numba.get_num_threads() == threads


LISTEN_TO_ONE_KERNEL = """
from numba.core import event
from codesign import engine
seen = []
with event.install_listener("numba:compile", engine._kernel_listener(
        lambda name, count: seen.append((name, count)))):
    from voxelsim._geometry import seg_gap
    seg_gap(0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0, 1.0)
print(seen)
"""


def test_the_warm_up_progress_names_each_kernel_as_it_compiles(tmp_path):
    """What the first run's display shows: each kernel's name as numba starts on it."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run(
        [sys.executable, "-c", LISTEN_TO_ONE_KERNEL], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[('voxelsim._geometry.seg_gap', 1)]"
