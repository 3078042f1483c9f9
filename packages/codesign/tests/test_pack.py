"""Packs: a study killed mid-way, packed slim, unpacked elsewhere and resumed equals the
uninterrupted study; run folders round-trip; packs are deterministic; damaged, truncated
and foreign archives and bad outputs are refused in one line, writing nothing."""

import io
import json
import lzma
import sqlite3
import tarfile

import pytest
from helpers import TINY_RUNS, codesign, exports, kill_study_mid_way, run_cli, study_exports

from codesign import pack as packs
from codesign import study as studies
from codesign.store import resume_controllers


def _one_line_error(result, *words: str) -> None:
    """A refused command: exit 1, one ``Error:`` line naming ``words``, no traceback."""
    assert result.exit_code == 1, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert lines[0].startswith("Error: "), result.output
    assert all(w in lines[0] for w in words), lines[0]


def test_a_killed_study_packed_slim_resumes_elsewhere_to_the_uninterrupted_exports(
    plan_file, whole, tmp_path
):
    killed = tmp_path / "killed"
    kill_study_mid_way(plan_file, killed)
    archive = tmp_path / "moved.pack"
    packed = codesign("study", "pack", str(killed), str(archive), "--slim").stdout
    summary, manifest = packs.unpack(archive, tmp_path / "elsewhere")
    assert summary.kind == "study"
    assert summary.slim
    assert summary.controllers_left_out > 0, packed  # a committed generation's are history
    assert "left out (slim)" in packed
    # the slim pack holds exactly the controllers resuming reads, no others
    for run in studies.run_folders(killed):
        with sqlite3.connect(run / "run.sqlite") as conn:
            needed = resume_controllers(conn)
        kept = {
            p.name for p in (tmp_path / "elsewhere" / "runs" / run.name / "controllers").iterdir()
        }
        assert kept == needed
    assert manifest["packages"]["codesign"]
    out = codesign("study", "resume", str(tmp_path / "elsewhere"), "--workers", "1", "--quiet")
    assert "4/4 runs finished" in out.stdout
    assert study_exports(tmp_path / "elsewhere") == study_exports(whole)


def test_a_run_folder_round_trips_and_packs_are_deterministic(whole, tmp_path):
    run = whole / "runs" / TINY_RUNS[2]
    first, second = tmp_path / "a.pack", tmp_path / "b.pack"
    packs.pack(run, first)
    packs.pack(run, second)
    assert first.read_bytes() == second.read_bytes()
    summary, _ = packs.unpack(first, tmp_path / "copy")
    assert summary.kind == "run"
    assert not summary.slim
    copy = tmp_path / "copy"
    assert exports(copy) == exports(run)
    originals = sorted(p.name for p in (run / "controllers").iterdir())
    assert sorted(p.name for p in (copy / "controllers").iterdir()) == originals
    for name in originals:
        assert (copy / "controllers" / name).read_bytes() == (
            run / "controllers" / name
        ).read_bytes()
    again = tmp_path / "c.pack"
    packs.pack(copy, again)  # the unpacked folder packs to the same bytes
    assert again.read_bytes() == first.read_bytes()
    assert "finished" in codesign("show", str(copy)).stdout


def test_a_finished_study_unpacks_for_show_report_and_export(whole, tmp_path):
    archive = tmp_path / "s.pack"
    packs.pack(whole, archive, slim=True)
    result = run_cli("study", "unpack", str(archive), str(tmp_path / "s"))
    assert result.exit_code == 0, result.output
    assert "study resume" in result.output
    folder = tmp_path / "s"
    assert not list(folder.rglob("*.pt"))  # finished and re-evaluated: nothing to resume
    assert study_exports(folder) == study_exports(whole)
    shown = codesign("study", "show", str(folder)).stdout
    assert "4/4 runs finished" in shown
    codesign("report", str(folder), "--out", str(tmp_path / "report"))
    assert (tmp_path / "report" / "report.md").is_file()
    refused = run_cli("render", str(folder / "runs" / TINY_RUNS[2]), "--best",
                      "--out", str(tmp_path / "robot.gif"))  # fmt: skip
    _one_line_error(refused, "slim pack", "controller")
    assert not (tmp_path / "robot.gif").exists()


def _tar_xz(entries: list[tuple[str, bytes]]) -> bytes:
    buf = io.BytesIO()
    with lzma.open(buf, "wb") as xz, tarfile.open(fileobj=xz, mode="w") as tar:
        for name, data in entries:
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    return buf.getvalue()


def _bad_archives(good: bytes) -> dict[str, tuple[bytes, str]]:
    """Archive bytes that unpack must refuse, with a word its line must hold."""
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0xFF
    with lzma.open(io.BytesIO(good)) as xz, tarfile.open(fileobj=xz, mode="r|") as tar:
        members = []
        while (m := tar.next()) is not None:
            members.append((m.name, tar.extractfile(m).read()))
    manifest = json.loads(members[0][1])
    tampered = [(n, d + b"x" if n.endswith("run.sqlite") else d) for n, d in members]
    dropped = members[:-1]
    extra = [*members, ("runs/x/evil.sh", b"rm -rf /")]
    escape = [*members, ("../escape.txt", b"out")]
    foreign_manifest = json.dumps({**manifest, "format": "other/1"}).encode()
    return {
        "truncated": (good[: len(good) // 2], "truncated"),
        "flipped": (bytes(flipped), "damaged"),
        "plain text": (b"hello, not an archive\n" * 40, "not a codesign pack"),
        "foreign tar": (_tar_xz([("notes.txt", b"hi")]), "not a codesign pack"),
        "foreign format": (
            _tar_xz([("manifest.json", foreign_manifest), *members[1:]]),
            "not a codesign pack",
        ),
        "file changed": (_tar_xz(tampered), "does not match"),
        "file missing": (_tar_xz(dropped), "incomplete"),
        "file not listed": (_tar_xz(extra), "does not list"),
        "path escaping": (_tar_xz(escape), "does not list"),
    }


def test_damaged_truncated_and_foreign_archives_are_refused_writing_nothing(whole, tmp_path):
    good = tmp_path / "good.pack"
    packs.pack(whole / "runs" / TINY_RUNS[0], good)
    for case, (data, word) in _bad_archives(good.read_bytes()).items():
        where = tmp_path / case.replace(" ", "-")
        where.mkdir()
        archive = where / "bad.pack"
        archive.write_bytes(data)
        result = run_cli("study", "unpack", str(archive), str(where / "target"))
        _one_line_error(result, word)
        assert sorted(p.name for p in where.iterdir()) == ["bad.pack"], case  # nothing left
        assert not (tmp_path / "escape.txt").exists()


def test_bad_pack_and_unpack_targets_are_refused(whole, tmp_path):
    run = whole / "runs" / TINY_RUNS[0]
    before = exports(run)
    db = run / "run.sqlite"
    _one_line_error(run_cli("study", "pack", str(whole), str(run / "x.pack")), "inside")
    _one_line_error(run_cli("study", "pack", str(run), str(db), "--force"), "inside")
    outside_db = tmp_path / "copy.sqlite"
    outside_db.write_bytes(db.read_bytes())
    _one_line_error(run_cli("study", "pack", str(run), str(outside_db), "--force"), "SQLite")
    existing = tmp_path / "old.pack"
    existing.write_text("keep me")
    _one_line_error(run_cli("study", "pack", str(run), str(existing)), "exists", "--force")
    assert existing.read_text() == "keep me"
    _one_line_error(run_cli("study", "pack", str(run), str(tmp_path / "no" / "x.pack")), "exist")
    _one_line_error(run_cli("study", "pack", str(tmp_path / "absent"), str(tmp_path / "y.pack")),
                    "does not exist")  # fmt: skip
    _one_line_error(run_cli("study", "pack", str(tmp_path), str(tmp_path.parent / "z.pack")),
                    "neither a study folder nor a run folder")  # fmt: skip
    assert not (tmp_path.parent / "z.pack").exists()
    good = tmp_path / "good.pack"
    packs.pack(run, good)
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "note.txt").write_text("mine")
    _one_line_error(run_cli("study", "unpack", str(good), str(taken)), "not empty")
    assert [p.name for p in taken.iterdir()] == ["note.txt"]
    replaced = run_cli("study", "pack", str(run), str(existing), "--force")
    assert replaced.exit_code == 0, replaced.output
    assert existing.read_bytes() == good.read_bytes()
    assert exports(run) == before


@pytest.mark.parametrize("slim", [False, True])
def test_a_live_run_is_packed_from_a_consistent_snapshot(whole, tmp_path, slim):
    """The snapshot reads a database that another connection holds open mid-transaction,
    without writing to the folder."""
    run = tmp_path / "run"
    packs.unpack(_pack_of(whole / "runs" / TINY_RUNS[3], tmp_path), run)
    writer = sqlite3.connect(run / "run.sqlite", isolation_level=None)
    writer.execute("PRAGMA journal_mode=WAL")
    writer.execute("BEGIN IMMEDIATE")
    writer.execute("INSERT INTO meta VALUES ('uncommitted', 'x')")
    sqlite_own = {"run.sqlite-wal", "run.sqlite-shm"}  # SQLite's, while a connection is open
    listing = sorted(p.name for p in run.rglob("*") if p.name not in sqlite_own)
    archive = tmp_path / "live.pack"
    packs.pack(run, archive, slim=slim)
    writer.execute("ROLLBACK")
    writer.close()
    assert sorted(p.name for p in run.rglob("*") if p.name not in sqlite_own) == listing
    packs.unpack(archive, tmp_path / "back")
    with sqlite3.connect(tmp_path / "back" / "run.sqlite") as conn:
        assert conn.execute("SELECT value FROM meta WHERE key = 'uncommitted'").fetchone() is None
    assert exports(tmp_path / "back") == exports(whole / "runs" / TINY_RUNS[3])


def _pack_of(folder, tmp_path):
    archive = tmp_path / f"{folder.name}.pack"
    packs.pack(folder, archive)
    return archive


def test_a_study_packed_in_parts_unpacks_whole_and_keeps_finished_parts_untouched(
    plan_file, whole, tmp_path
):
    """Finished runs go in parts beside the study's pack, written when they finish; packing
    again leaves a part whose run did not change untouched; unpack puts them back."""
    killed = tmp_path / "killed"
    kill_study_mid_way(plan_file, killed)
    assert not any(s.finished for s in studies.statuses(killed))
    archive = tmp_path / "packs" / "study.pack"
    archive.parent.mkdir()
    out = codesign("study", "pack", str(killed), str(archive), "--slim", "--parts").stdout
    assert "0 finished runs in parts" in out
    assert [p.name for p in archive.parent.iterdir()] == ["study.pack"]
    packs.unpack(archive, tmp_path / "moved")
    codesign("study", "resume", str(tmp_path / "moved"), "--workers", "1", "--quiet")
    out = codesign("study", "pack", str(tmp_path / "moved"), str(archive), "--slim", "--parts",
                   "--force").stdout  # fmt: skip
    assert f"{len(TINY_RUNS)} finished runs in parts" in out
    parts = sorted(p.name for p in archive.parent.iterdir() if p.name != "study.pack")
    assert parts == sorted(packs.part_name(archive, name).name for name in TINY_RUNS)
    stamps = {p: (archive.parent / p).stat().st_mtime_ns for p in parts}
    contents = {p: (archive.parent / p).read_bytes() for p in parts}
    packs.pack(tmp_path / "moved", archive, slim=True, force=True, parts=True)
    for name in parts:  # unchanged runs: their parts are not written again
        assert (archive.parent / name).stat().st_mtime_ns == stamps[name], name
        assert (archive.parent / name).read_bytes() == contents[name]
    summary, manifest = packs.unpack(archive, tmp_path / "again")
    assert summary.parts == len(TINY_RUNS)
    assert not any(f["path"].startswith("runs/") for f in manifest["files"])
    assert study_exports(tmp_path / "again") == study_exports(whole)
    assert "4/4 runs finished" in codesign("study", "show", str(tmp_path / "again")).stdout


def test_a_missing_or_foreign_part_is_refused_writing_nothing(whole, tmp_path):
    archive = tmp_path / "study.pack"
    packs.pack(whole, archive, slim=True, parts=True)
    part = packs.part_name(archive, TINY_RUNS[0])
    data = part.read_bytes()
    part.unlink()
    result = run_cli("study", "unpack", str(archive), str(tmp_path / "a"))
    _one_line_error(result, "needs its part", part.name)
    assert not (tmp_path / "a").exists()
    other = packs.part_name(archive, TINY_RUNS[1]).read_bytes()
    part.write_bytes(other)  # another run's part under this name
    result = run_cli("study", "unpack", str(archive), str(tmp_path / "a"))
    _one_line_error(result, "does not match", "different packings")
    assert not (tmp_path / "a").exists()
    assert not [p for p in tmp_path.iterdir() if ".unpacking-" in p.name]
    part.write_bytes(data)
    assert run_cli("study", "unpack", str(archive), str(tmp_path / "a")).exit_code == 0
    run_pack = run_cli("study", "pack", str(whole / "runs" / TINY_RUNS[0]),
                       str(tmp_path / "run.pack"), "--parts")  # fmt: skip
    _one_line_error(run_pack, "run folder", "parts are for a study")
