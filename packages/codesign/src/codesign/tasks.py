"""Task modules: a user's own tasks, known in every process that touches their runs.

A run's ``task_module`` is an importable module name or an absolute path to a ``.py`` file
that registers tasks (``voxelgym.add_task``) when imported. Every process imports it before
it looks the task up: the one that starts the run, its training workers and Ray tasks, and
every later ``resume``, ``reevaluate``, ``show``, ``export``, ``report`` and ``render``
(through :meth:`codesign.config.RunConfig.validate`). The run folder also records the task's
fingerprint (:func:`voxelgym.taskspec.fingerprint`), so resuming with a changed definition
is refused instead of mixing two tasks in one run.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import sys
import threading
from pathlib import Path
from types import ModuleType

from codesign.errors import ConfigError, StoreError

_LOCK = threading.Lock()  # a study's run threads may import at once
_IMPORTED: dict[str, ModuleType] = {}


def is_path(text: str) -> bool:
    """Whether a ``task_module`` value names a file rather than a module."""
    return text.endswith(".py") or "/" in text or "\\" in text


def resolve(text: str, base: Path | None = None) -> str:
    """What a run stores for ``--task-module TEXT`` (or ``task_module`` in a file read from
    ``base``): a path made absolute (relative to ``base``, else the working folder); a module
    name as given if it is importable, else the absolute path of ``NAME.py`` beside ``base``
    or in the working folder, so that later processes find it from any folder."""
    text = str(text).strip()
    if not text:
        return ""
    where = (base or Path.cwd()).resolve()
    if is_path(text):
        path = (where / Path(text).expanduser()).resolve()
        if not path.is_file():
            raise ConfigError(f"task module {text}: no such file ({path})")
        return str(path)
    try:
        found = importlib.util.find_spec(text) is not None
    except (ImportError, ValueError):
        found = False
    if found:
        return text
    beside = where / (text.replace(".", "/") + ".py")
    if beside.is_file():
        return str(beside)
    raise ConfigError(
        f"task module {text!r} is not importable (not installed, not on PYTHONPATH, and no "
        f"{beside.name} in {where})"
    )


def import_module(spec: str) -> ModuleType:
    """Import a stored ``task_module`` once per process; one line for every failure."""
    with _LOCK:
        if spec in _IMPORTED:
            return _IMPORTED[spec]
        module = _load(spec)
        _IMPORTED[spec] = module
        return module


def _load(spec: str) -> ModuleType:
    try:
        if is_path(spec):
            path = Path(spec)
            if not path.is_absolute():
                raise ConfigError(
                    f"task_module {spec!r} is a relative path; give an absolute one (the "
                    "command line and plans resolve it for you)"
                )
            if not path.is_file():
                raise ConfigError(f"task module {spec} does not exist (moved or deleted?)")
            name = "codesign_task_module_" + hashlib.sha256(spec.encode()).hexdigest()[:16]
            loader = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(loader)
            sys.modules[name] = module
            try:
                loader.loader.exec_module(module)
            except BaseException:
                del sys.modules[name]
                raise
            return module
        return importlib.import_module(spec)
    except ConfigError:
        raise
    except ModuleNotFoundError as exc:
        if exc.name and spec.split(".")[0] == exc.name.split(".")[0]:
            raise ConfigError(f"task module {spec!r} is not importable ({exc})") from None
        raise ConfigError(
            f"task module {spec} failed on import: ModuleNotFoundError: {exc}"
        ) from None
    except Exception as exc:  # the user's code raised: one line naming it
        raise ConfigError(
            f"task module {spec} failed on import: {type(exc).__name__}: {exc}"
        ) from None


def fingerprint(task_id: str) -> dict[str, str]:
    """The registered task's definition, field by field (voxelgym.taskspec.fingerprint), or
    an EvoGym-style env's (its entry point, step limit and module source)."""
    import voxelgym
    from codesign import gymenvs

    if not gymenvs.is_registry_task(task_id):
        return gymenvs.fingerprint(task_id)
    return voxelgym.taskspec.fingerprint(voxelgym.task(task_id))


def fingerprint_text(task_id: str) -> str:
    return json.dumps(fingerprint(task_id), sort_keys=True)


def check_unchanged(stored: str | None, task_id: str, module: str, folder) -> None:
    """Refuse to go on with a run whose task (from ``module``) is not defined as when the run
    started; name the fields that changed."""
    if not stored:
        return
    then, now = json.loads(stored), fingerprint(task_id)
    changed = sorted(k for k in then.keys() | now.keys() if then.get(k) != now.get(k))
    if changed:
        raise StoreError(
            f"task {task_id} from task module {module} is not defined as when {folder} "
            f"started (changed: {', '.join(changed)}); restore the module, or start a new run"
        )


__all__ = ["check_unchanged", "fingerprint", "fingerprint_text", "import_module", "is_path",
           "resolve"]  # fmt: skip
