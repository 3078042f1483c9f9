"""Readers never write: ``show``, ``export``, ``report`` and ``render`` leave every byte of a
run folder as it was (no WAL, no header, no new folder), a read-only study and run are read
normally by a user who may not write them, and the commands that write say so in one line."""

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest
from helpers import TINY_RUNS, command, exports, run_cli

from codesign import pack as packs


def snapshot(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (names included) with its bytes' digest."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}  # fmt: skip


@pytest.fixture
def shared(whole):
    """A world-readable scratch folder holding a copy of the tiny study (unpacked from a
    pack: databases without WAL files, as an archive or a shared disk holds them)."""
    root = Path(tempfile.mkdtemp(prefix="codesign-ro-"))
    root.chmod(0o755)
    archive = root / "study.pack"
    packs.pack(whole, archive)
    packs.unpack(archive, root / "study")
    yield root
    for path in root.rglob("*"):
        path.chmod(0o755 if path.is_dir() else 0o644)
    shutil.rmtree(root)


def test_readers_leave_every_byte_as_it_was(shared, tmp_path):
    run = shared / "study" / "runs" / TINY_RUNS[3]
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "run.sqlite").write_bytes(b"")
    before, empty_before = snapshot(shared / "study"), snapshot(empty)
    assert run_cli("show", str(run)).exit_code == 0
    assert run_cli("study", "show", str(shared / "study")).exit_code == 0
    exported = exports(run)
    assert run_cli("report", str(run), "--out", str(tmp_path / "report")).exit_code == 0
    rendered = run_cli("render", str(run), "--best", "--out", str(tmp_path / "robot.gif"))
    assert rendered.exit_code == 0, rendered.output
    refused = run_cli("show", str(empty))
    assert refused.exit_code == 1
    assert snapshot(shared / "study") == before
    assert snapshot(empty) == empty_before  # no header written into an empty file
    assert exports(run) == exported


def _as_nobody(*args: str, home: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", *command(), *args],
        capture_output=True, text=True, timeout=300, cwd=home,
        env={**os.environ, "HOME": str(home), "XDG_CACHE_HOME": str(home / ".cache")},
    )  # fmt: skip


@pytest.mark.skipif(
    os.geteuid() != 0 or shutil.which("setpriv") is None,
    reason="needs root and setpriv to act as a user who may not write the folder",
)
def test_a_read_only_study_is_read_and_writers_say_they_cannot_write(shared):
    study, home = shared / "study", shared / "home"
    home.mkdir()
    os.chown(home, 65534, 65534)
    probe = _as_nobody("--version", home=home)
    if probe.returncode != 0:  # e.g. the checkout sits in a folder only root may enter
        pytest.skip(f"another user cannot run this installation: {probe.stderr.strip()[-200:]}")
    for path in [study, *study.rglob("*")]:
        path.chmod(0o555 if path.is_dir() else 0o444)
    run = study / "runs" / TINY_RUNS[3]
    shown = _as_nobody("show", str(run), home=home)
    assert shown.returncode == 0, shown.stderr
    assert "finished" in shown.stdout
    table = _as_nobody("study", "show", str(study), home=home)
    assert table.returncode == 0, table.stderr
    assert "4/4 runs finished" in table.stdout
    exported = _as_nobody("export", str(run), "--table", "curves", home=home)
    assert exported.returncode == 0, exported.stderr
    assert exported.stdout == exports(run)["curves"]
    report = _as_nobody("report", str(study), "--out", str(home / "report"), home=home)
    assert report.returncode == 0, report.stderr
    for verb in (["resume", str(run)], ["reevaluate", str(run), "--iterations", "6"],
                 ["study", "resume", str(study)]):  # fmt: skip
        done = _as_nobody(*verb, home=home)
        assert done.returncode == 1, (verb, done.stdout, done.stderr)
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1, (verb, done.stderr)
        assert "read-only" in lines[0] or "not writable" in lines[0], (verb, lines[0])
    assert not list(study.rglob("*-wal"))
