"""Packs: a study or a run folder as one compressed, checked archive that travels.

A pack is an xz-compressed tar holding ``manifest.json`` first (format, what was packed,
whether it is slim, the packages' versions, the commit of the packing code, and every
file's size and SHA-256), then the files in path order with fixed metadata, so the same
folder always gives the same bytes. Each run's database is a consistent snapshot (SQLite's
backup, then ``VACUUM INTO``: no free pages, no WAL), taken without writing to the folder,
so a study can be packed while it runs. A slim pack keeps only the controllers that
resuming reads (:func:`codesign.store.resume_controllers`). ``unpack`` checks every file
against the manifest in a scratch folder beside the target and only then moves it into
place: a damaged, truncated or foreign archive leaves nothing behind.

A study packed ``parts=True`` keeps each finished run (trained and re-evaluated as its plan
asks: it will not change) in a run pack of its own beside the study's pack, named
``<stem>.<run>.pack``, whose size and SHA-256 the study's manifest lists. A part that holds
what it would hold again is left as it is, so packing a study again rewrites only the main
pack and the parts of runs that finished since: a repository that keeps the packs stores
each finished run once.
"""

from __future__ import annotations

import hashlib
import importlib.metadata as metadata
import io
import json
import lzma
import os
import shutil
import sqlite3
import subprocess
import tarfile
import tempfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from codesign.errors import StoreError
from codesign.outputs import check_file
from codesign.store import CONTROLLERS, DB_NAME, resume_controllers
from codesign.study import PLAN_FILE, RUNS, STUDY_FILE

FORMAT = "codesign-pack/1"
MANIFEST = "manifest.json"
ERRORS_LOG = "errors.log"
PACKAGES = ("codesign", "adacontrol", "ppo-lite", "morph-evolve", "morph-vae", "morph-laser",
            "voxelgym", "voxelsim", "learncurve", "numpy", "numba", "torch")  # fmt: skip
SNAPSHOT_TRIES = 5  # a live run replaced a controller between snapshot and copy: take another


@dataclass(frozen=True)
class PackSummary:
    """What a pack holds: ``kind`` is ``study`` or ``run``."""

    kind: str
    slim: bool
    files: int
    size: int  # bytes of the files, uncompressed
    controllers_kept: int
    controllers_left_out: int  # committed controllers a slim pack left out
    commit: str | None
    parts: int = 0  # finished runs kept in packs of their own beside it


# ---------------------------------------------------------------------------- pack
def _versions() -> dict[str, str]:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def _commit() -> str | None:
    """The git commit of the packing code's checkout (``+dirty`` with local changes), if the
    code runs from one (an editable install); ``None`` for an installed wheel."""
    where = Path(__file__).resolve().parent

    def git(*args: str) -> str:
        done = subprocess.run(["git", "-C", str(where), *args], check=True,
                              capture_output=True, text=True, timeout=10)  # fmt: skip
        return done.stdout.strip()

    try:
        head, dirty = git("rev-parse", "HEAD"), git("status", "--porcelain", "--", ".")
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("+dirty" if dirty else "")


def _snapshot(db: Path, scratch: Path) -> tuple[Path, set[str], set[str]]:
    """A compact copy of a run database in ``scratch`` (read without writing the folder), the
    controller files it names, and those of them resuming reads."""
    source = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    memory = sqlite3.connect(":memory:")
    try:
        source.backup(memory)
        out = scratch / f"{len(list(scratch.iterdir()))}.sqlite"
        memory.execute("VACUUM INTO ?", (str(out),))
        named = {f for (f,) in memory.execute("SELECT file FROM controllers")}
        needed = resume_controllers(memory)
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"{db} is not a readable codesign database ({exc})") from None
    finally:
        memory.close()
        source.close()
    return out, named, needed


def _run_files(run: Path, prefix: str, slim: bool, scratch: Path):
    """(archive path, bytes) of one run folder's files, and (kept, left out) controllers."""
    for _ in range(SNAPSHOT_TRIES):
        copy, named, needed = _snapshot(run / DB_NAME, scratch)
        keep = needed if slim else named
        try:
            files = {f"{prefix}{CONTROLLERS}/{f}": (run / CONTROLLERS / f).read_bytes()
                     for f in sorted(keep)}  # fmt: skip
        except FileNotFoundError:  # a live run committed a newer segment meanwhile
            continue
        files[prefix + DB_NAME] = copy.read_bytes()
        if (run / ERRORS_LOG).is_file():
            files[prefix + ERRORS_LOG] = (run / ERRORS_LOG).read_bytes()
        return files, len(keep), len(named) - len(keep)
    raise StoreError(f"{run} kept changing while it was packed; try again")


def _members(folder: Path, slim: bool, scratch: Path, apart: frozenset[str] = frozenset()):
    """Every file a pack of ``folder`` holds, the folder's kind, and controller counts; the
    runs named in ``apart`` are left out (they go in parts)."""
    from codesign import study as studies

    if (folder / DB_NAME).is_file():
        files, kept, left = _run_files(folder, "", slim, scratch)
        return "run", files, kept, left
    if not studies.is_study(folder):
        raise StoreError(f"{folder} is neither a study folder nor a run folder")
    studies.load(folder)  # a readable plan, or one line saying why not
    files = {name: (folder / name).read_bytes() for name in (PLAN_FILE, STUDY_FILE)}
    if (folder / ERRORS_LOG).is_file():
        files[ERRORS_LOG] = (folder / ERRORS_LOG).read_bytes()
    kept = left = 0
    for run in sorted((folder / RUNS).iterdir() if (folder / RUNS).is_dir() else []):
        if not studies._has_committed_config(run) or run.name in apart:
            continue  # killed before its first commit (the study starts it afresh), or a part
        run_files, k, lf = _run_files(run, f"{RUNS}/{run.name}/", slim, scratch)
        files.update(run_files)
        kept, left = kept + k, left + lf
    return "study", files, kept, left


def _tar_info(name: str, size: int) -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.size, info.mtime, info.mode = size, 0, 0o644
    info.uid = info.gid = 0
    info.uname = info.gname = ""
    return info


def _write(out: Path, kind: str, slim: bool, files: dict, left: int, parts: list,
           commit: str | None) -> None:  # fmt: skip
    """An archive of ``files`` with its manifest at ``out``, atomically."""
    manifest = {
        "format": FORMAT,
        "kind": kind,
        "slim": slim,
        "packages": _versions(),
        "commit": commit,
        "files": [
            {"path": name, "size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
            for name, data in sorted(files.items())
        ],
        "controllers_left_out": left,
    }
    if parts:
        manifest["parts"] = parts
    text = (json.dumps(manifest, indent=1, sort_keys=True) + "\n").encode()
    tmp = out.with_name(f".{out.name}.partial")
    try:
        with (
            lzma.open(tmp, "wb", preset=9 | lzma.PRESET_EXTREME) as xz,
            tarfile.open(fileobj=xz, mode="w", format=tarfile.GNU_FORMAT) as tar,
        ):
            for name, data in [(MANIFEST, text), *sorted(files.items())]:
                tar.addfile(_tar_info(name, len(data)), io.BytesIO(data))
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)


def _listing(files: dict) -> list[tuple[str, str]]:
    return sorted((name, hashlib.sha256(data).hexdigest()) for name, data in files.items())


def _manifest_of(archive: Path) -> dict | None:
    """The manifest of an existing pack, or ``None`` when it is not a readable one."""
    try:
        with lzma.open(archive) as xz, tarfile.open(fileobj=xz, mode="r|") as tar:
            return _read_manifest(tar, archive)
    except (StoreError, OSError, lzma.LZMAError, tarfile.TarError, EOFError):
        return None


def part_name(out: Path, run: str) -> Path:
    """Where a study pack ``out`` keeps the part of its run ``run``."""
    return out.with_name(f"{out.name.removesuffix('.pack')}.{run}.pack")


def _parts(folder: Path, out: Path, slim: bool, force: bool, scratch: Path,
           commit: str | None) -> list[dict]:  # fmt: skip
    """Write (or keep, when unchanged) the part of every finished run; their entries."""
    from codesign import study as studies

    entries = []
    for status in studies.statuses(folder):
        run = folder / RUNS / status.name
        if not status.finished or not (run / DB_NAME).is_file():
            continue
        files, _kept, left = _run_files(run, "", slim, scratch)
        target = part_name(out, run.name)
        known = _manifest_of(target) if target.is_file() else None
        same = (
            known is not None
            and known.get("kind") == "run"
            and sorted((f["path"], f["sha256"]) for f in known.get("files", [])) == _listing(files)
        )
        if not same:
            check_file(target, force, what="pack part")
            _write(target, "run", slim, files, left, [], commit)
        data = target.read_bytes()
        entries.append({"run": run.name, "file": target.name, "size": len(data),
                        "sha256": hashlib.sha256(data).hexdigest()})  # fmt: skip
    return entries


def pack(folder: str | Path, out: str | Path, slim: bool = False, force: bool = False,
         parts: bool = False) -> PackSummary:  # fmt: skip
    """Write a pack of the study or run ``folder`` to ``out`` (atomically) and say what it
    holds. ``slim`` keeps only the controllers that resuming reads; ``parts`` (a study)
    keeps each finished run in a part of its own beside ``out``."""
    folder, out = Path(folder), Path(out)
    if not folder.is_dir():
        raise StoreError(f"{folder} does not exist or is not a folder")
    check_file(out, force, what="pack file")
    if parts and (folder / DB_NAME).is_file():
        raise StoreError(f"{folder} is a run folder: parts are for a study's runs")
    commit = _commit()
    with tempfile.TemporaryDirectory(prefix="codesign-pack-") as scratch:
        entries = _parts(folder, out, slim, force, Path(scratch), commit) if parts else []
        apart = frozenset(e["run"] for e in entries)
        kind, files, kept, left = _members(folder, slim, Path(scratch), apart)
        _write(out, kind, slim, files, left, entries, commit)
    size = sum(len(d) for d in files.values())
    return PackSummary(kind, slim, len(files), size, kept, left, commit, len(entries))


# ---------------------------------------------------------------------------- unpack
def _safe_name(name: str) -> bool:
    parts = PurePosixPath(name).parts
    return bool(parts) and not PurePosixPath(name).is_absolute() and ".." not in parts


def _read_manifest(tar: tarfile.TarFile, archive: Path) -> dict:
    first = tar.next()
    if first is None or first.name != MANIFEST or not first.isfile():
        raise StoreError(f"{archive} is not a codesign pack (no {MANIFEST} first)")
    try:
        manifest = json.loads(tar.extractfile(first).read())
    except ValueError:
        raise StoreError(f"{archive} is not a codesign pack (unreadable {MANIFEST})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        found = manifest.get("format") if isinstance(manifest, dict) else None
        raise StoreError(f"{archive} is not a codesign pack (format {found!r})")
    return manifest


def unpack(archive: str | Path, folder: str | Path) -> tuple[PackSummary, dict]:
    """Check ``archive`` against its manifest and write it as ``folder`` (absent or empty);
    return what it holds and the manifest."""
    archive, folder = Path(archive), Path(folder)
    if not archive.is_file():
        raise StoreError(f"{archive} does not exist or is not a file")
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise StoreError(f"{folder} exists and is not empty; choose a new folder to unpack into")
    folder.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{folder.name}.unpacking-", dir=folder.parent))
    try:
        manifest = _extract(archive, scratch)
        for entry in manifest.get("parts", []):
            _extract_part(archive, entry, scratch)
        if folder.exists():
            folder.rmdir()
        scratch.rename(folder)
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    files = manifest["files"]
    controllers = sum(f"/{CONTROLLERS}/" in f"/{f['path']}" for f in files)
    summary = PackSummary(
        kind=manifest.get("kind", "?"),
        slim=bool(manifest.get("slim")),
        files=len(files),
        size=sum(f["size"] for f in files),
        controllers_kept=controllers,
        controllers_left_out=int(manifest.get("controllers_left_out", 0)),
        commit=manifest.get("commit"),
        parts=len(manifest.get("parts", [])),
    )
    return summary, manifest


def _extract_part(archive: Path, entry: dict, scratch: Path) -> None:
    """A study pack's part (a finished run's pack beside it) into ``scratch/runs/<run>``,
    checked against the study's manifest and its own."""
    try:
        name, run = str(entry["file"]), str(entry["run"])
        size, digest = int(entry["size"]), str(entry["sha256"])
    except (KeyError, TypeError, ValueError):
        raise StoreError(f"{archive} is damaged: a part's entry is malformed") from None
    part = archive.with_name(name)
    if "/" in name or not _safe_name(run) or "/" in run:
        raise StoreError(f"{archive} is damaged: part {name!r} of run {run!r}")
    if not part.is_file():
        raise StoreError(f"{archive} needs its part {name} beside it; copy it there too")
    data = part.read_bytes()
    if len(data) != size or hashlib.sha256(data).hexdigest() != digest:
        raise StoreError(f"part {part} does not match {archive}: they are of different packings")
    target = scratch / RUNS / run
    if target.exists():
        raise StoreError(f"{archive} holds run {run} and its part too")
    target.mkdir(parents=True)
    manifest = _extract(part, target)
    if manifest.get("kind") != "run":
        raise StoreError(f"part {part} is not a run's pack")


def _extract(archive: Path, target: Path) -> dict:
    """Every file of ``archive`` into ``target``, checked against the manifest."""
    try:
        with lzma.open(archive) as xz, tarfile.open(fileobj=xz, mode="r|") as tar:
            manifest = _read_manifest(tar, archive)
            expected = {f["path"]: f for f in manifest.get("files", [])}
            seen: set[str] = set()
            while (member := tar.next()) is not None:
                name = member.name
                if not member.isfile() or not _safe_name(name) or name not in expected:
                    raise StoreError(f"{archive} holds {name!r}, which its manifest does not list")
                if name in seen:
                    raise StoreError(f"{archive} holds {name!r} twice")
                data = tar.extractfile(member).read()
                entry = expected[name]
                if (
                    len(data) != entry["size"]
                    or hashlib.sha256(data).hexdigest() != entry["sha256"]
                ):
                    raise StoreError(f"{archive} is damaged: {name} does not match its manifest")
                path = target / name
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
                seen.add(name)
    except (lzma.LZMAError, tarfile.TarError, EOFError) as exc:
        raise StoreError(
            f"{archive} is damaged, truncated or not a codesign pack ({exc})"
        ) from None
    missing = sorted(set(expected) - seen)
    if missing:
        raise StoreError(
            f"{archive} is incomplete: {len(missing)} files missing, {missing[0]} first"
        )
    for run_db in target.rglob(DB_NAME):
        (run_db.parent / CONTROLLERS).mkdir(exist_ok=True)
    return manifest


__all__ = ["FORMAT", "PackSummary", "pack", "part_name", "unpack"]
