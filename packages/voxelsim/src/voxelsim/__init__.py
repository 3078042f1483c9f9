"""voxelsim: a numba voxel soft-body engine re-implementing Evolution Gym's physics.

Build a world from :class:`WorldObject` grids (read from an EvoGym world file with
:mod:`voxelsim.worldfile`, or take a task world from :mod:`voxelsim.worlds`), then step many
worlds at once with :class:`Simulator`.
"""

__version__ = "0.1.0"

# Loaded on first use, so that ``voxelsim.constants`` (material codes and colours) costs no
# numba import: the engine's names and submodules come from here when first asked for.
_LAZY = {
    "WorldModel": "voxelsim._build",
    "WorldObject": "voxelsim._build",
    "build_world": "voxelsim._build",
    "full_connectivity": "voxelsim._build",
    "is_connected": "voxelsim._build",
    "Simulator": "voxelsim._sim",
    "orientation": "voxelsim._sim",
    "worldfile": None,
    "worlds": None,
}


def __getattr__(name: str):
    import importlib

    if name not in _LAZY:
        raise AttributeError(f"module 'voxelsim' has no attribute {name!r}")
    module = importlib.import_module(_LAZY[name] or f"voxelsim.{name}")
    value = module if _LAZY[name] is None else getattr(module, name)
    globals()[name] = value
    return value


__all__ = [
    "Simulator",
    "WorldModel",
    "WorldObject",
    "__version__",
    "build_world",
    "full_connectivity",
    "is_connected",
    "orientation",
    "worldfile",
    "worlds",
]
