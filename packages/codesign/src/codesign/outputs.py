"""Output paths that never land on a result: the one check every command that writes a file
or a folder of its own (export, render, report, a plan, a pack) makes before any work."""

from __future__ import annotations

from pathlib import Path

from codesign.errors import StoreError

SQLITE_HEADER = b"SQLite format 3\x00"
RESULT_MARKERS = ("run.sqlite", "study.json")  # what makes a folder a run or a study


def result_folder(path: Path) -> Path | None:
    """The run or study folder that ``path`` is, or lies inside, if any."""
    resolved = path.resolve()
    for folder in (resolved, *resolved.parents):
        if any((folder / marker).is_file() for marker in RESULT_MARKERS):
            return folder
    return None


def check_file(path: str | Path, force: bool = False, what: str = "file") -> None:
    """Refuse an output file that is a folder, lies in a run or study folder, is an SQLite
    database, or (without ``force``) exists; or whose folder does not exist."""
    path = Path(path)
    if path.is_dir():
        raise StoreError(f"{path} is a folder; give a {what} name")
    inside = result_folder(path.parent)
    if inside is not None:
        raise StoreError(f"{path} is inside the result folder {inside}; write it elsewhere")
    if path.exists():
        try:
            with open(path, "rb") as f:
                header = f.read(len(SQLITE_HEADER))
        except OSError as exc:
            raise StoreError(f"{path} cannot be read ({exc.strerror})") from None
        if header == SQLITE_HEADER:
            raise StoreError(f"{path} is an SQLite database; refusing to overwrite it")
        if not force:
            raise StoreError(f"{path} exists; give another name or --force to replace it")
    if not path.parent.is_dir():
        raise StoreError(f"{path.parent} does not exist; create it first")


def check_folder(path: str | Path, force: bool = False) -> None:
    """Refuse an output folder that is or lies in a run or study folder, is a file, or
    (without ``force``) holds anything already."""
    path = Path(path)
    inside = result_folder(path)
    if inside is not None:
        raise StoreError(f"{path} is inside the result folder {inside}; write it elsewhere")
    if path.exists() and not path.is_dir():
        raise StoreError(f"{path} is a file; give a folder for the output")
    if path.is_dir() and any(path.iterdir()) and not force:
        raise StoreError(f"{path} is not empty; give a new folder or --force to write into it")


__all__ = ["check_file", "check_folder", "result_folder"]
