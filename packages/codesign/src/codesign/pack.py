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


def _members(folder: Path, slim: bool, scratch: Path):
    """Every file a pack of ``folder`` holds, the folder's kind, and controller counts."""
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
        if not studies._has_committed_config(run):
            continue  # killed before its first commit: the study starts it afresh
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


def pack(folder: str | Path, out: str | Path, slim: bool = False, force: bool = False):
    """Write a pack of the study or run ``folder`` to ``out`` (atomically) and say what it
    holds. ``slim`` keeps only the controllers that resuming reads."""
    folder, out = Path(folder), Path(out)
    if not folder.is_dir():
        raise StoreError(f"{folder} does not exist or is not a folder")
    check_file(out, force, what="pack file")
    with tempfile.TemporaryDirectory(prefix="codesign-pack-") as scratch:
        kind, files, kept, left = _members(folder, slim, Path(scratch))
        commit = _commit()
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
    size = sum(len(d) for d in files.values())
    return PackSummary(kind, slim, len(files), size, kept, left, commit)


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
    )
    return summary, manifest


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


__all__ = ["FORMAT", "PackSummary", "pack", "unpack"]
