"""codesign: co-design runs of voxel soft robots (GA over bodies, PPO over controllers,
AdaControl or a baseline schedule), stored in resumable run folders.

Library use mirrors the command line: ``start(folder, RunConfig(...), workers, reporter)``,
``resume(folder, ...)``, ``reevaluate(folder, ...)``, and :class:`RunStore` to read results.
"""

from codesign._version import __version__
from codesign.config import PRESETS, ConfigError, RunConfig, preset
from codesign.store import RunStore, StoreError


def start(*args, **kwargs):
    """Create a run folder and run it to the end (see :func:`codesign.run.start`)."""
    from codesign.run import start as _start

    return _start(*args, **kwargs)


def resume(*args, **kwargs):
    """Continue a run folder (see :func:`codesign.run.resume`)."""
    from codesign.run import resume as _resume

    return _resume(*args, **kwargs)


def reevaluate(*args, **kwargs):
    """Retrain chosen bodies with strong control (see :func:`codesign.run.reevaluate`)."""
    from codesign.run import reevaluate as _reevaluate

    return _reevaluate(*args, **kwargs)


__all__ = [
    "PRESETS",
    "ConfigError",
    "RunConfig",
    "RunStore",
    "StoreError",
    "__version__",
    "preset",
    "reevaluate",
    "resume",
    "start",
]
