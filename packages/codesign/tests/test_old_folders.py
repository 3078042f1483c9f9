"""Run folders written before the registries and the one worker engine (commit ed59af5) still
open and resume, and give the bytes of a run made now.

``data/run-ed59af5-killed``: ``codesign run --task Walker-v0 <TINY> --seed 6 --workers 1``
by that commit, killed with SIGKILL after its first generation (its WAL checkpointed into
the database, as a clean close leaves it)."""

import shutil
from pathlib import Path

from helpers import TINY, codesign, exports

OLD = Path(__file__).parent / "data" / "run-ed59af5-killed"


def test_an_old_killed_run_resumes_to_a_new_runs_results(tmp_path):
    folder = tmp_path / "old"
    shutil.copytree(OLD, folder)
    shown = codesign("show", str(folder)).stdout
    assert "Walker-v0 / ga / adacontrol (seed 6)" in shown
    done = codesign("resume", str(folder), "--workers", "2", "--quiet")
    assert "done: 5 bodies" in done.stdout
    fresh = tmp_path / "fresh"
    codesign("run", "--task", "Walker-v0", *TINY, "--seed", "6", "--workers", "1", "--quiet",
             "--out", str(fresh))  # fmt: skip
    assert exports(folder) == exports(fresh)
