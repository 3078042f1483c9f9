"""EvoGym 2.0.0's ``evogym.viewer.EvoViewer``, headless: images without OpenGL or a display.

``render('img')`` / ``render('rgb_array')`` return an ``(h, w, 3)`` uint8 array drawn with
Pillow. The camera is EvoGym's: ``pos`` (its centre) and ``view_size`` in voxels,
``resolution`` in pixels, and ``track_objects`` recentres it on the tracked objects' bounding
box before each render (EvoGym also eases the view size along; here the size stays as set).
``render('screen' | 'human')`` shows the frame in a matplotlib window where a display and a
GUI backend exist, and otherwise raises one line saying how to render to an array instead.
"""

from __future__ import annotations

import time

import numpy as np

from voxelgym.evogym.sim import EvoSim
from voxelgym.evogym.utils import Timer
from voxelgym.render import Window, render_view

BACKGROUND = (255, 250, 235)  # EvoGym's cream-coloured background
MODES = ("screen", "human", "img", "rgb_array")


class EvoViewer:
    """Render an :class:`EvoSim` (EvoGym's ``EvoViewer``)."""

    def __init__(
        self,
        sim_to_view: EvoSim,
        target_rps: int | None = 50,
        pos: tuple[float, float] = (12, 4),
        view_size: tuple[float, float] = (40, 20),
        resolution: tuple[int, int] = (1200, 600),
    ) -> None:
        if not isinstance(sim_to_view, EvoSim):
            raise TypeError(f"EvoViewer needs an EvoSim, got {type(sim_to_view).__name__}")
        self._sim = sim_to_view
        self._tracking: list[str] = []
        self._padding = (5, 3)
        self._window = None
        self.set_target_rps(target_rps)
        self.set_pos(pos)
        self.set_view_size(view_size)
        self.set_resolution(resolution)

    def set_pos(self, pos: tuple[float, float]) -> None:
        """Centre of the view, in voxels ``(x, y)``."""
        if not isinstance(pos, tuple):
            raise TypeError(f"pos of camera must be of type tuple. Got type {type(pos)}")
        self.pos = pos

    def set_view_size(self, view_size: tuple[float, float]) -> None:
        """Voxels the camera sees ``(w, h)``."""
        if not isinstance(view_size, tuple):
            raise TypeError(f"view size of camera must be of type tuple. Got type "
                            f"{type(view_size)}")  # fmt: skip
        self.view_size = view_size

    def set_resolution(self, resolution: tuple[int, int]) -> None:
        """Image size in pixels ``(w, h)``."""
        if not isinstance(resolution, tuple):
            raise TypeError(f"resolution of camera must be of type tuple. Got type "
                            f"{type(resolution)}")  # fmt: skip
        self.resolution = resolution

    def set_target_rps(self, target_rps: int | None) -> None:
        """Renders per second to wait for between frames (None: as fast as possible)."""
        self._target_rps = int(target_rps) if target_rps is not None else None
        if self._target_rps is not None and self._target_rps <= 1:
            raise ValueError("The lowest supported target rps is 2")
        self._timer = Timer(self._target_rps)

    def track_objects(self, *objects: str) -> None:
        """Objects whose bounding box the view centres on before each render."""
        self._tracking = list(objects)

    def set_tracking_settings(self, **settings) -> None:
        """``padding=(x, y)`` in voxels around the tracked box; EvoGym's ``scale`` and
        ``lock_*`` are accepted and have no effect here (the view size stays as set)."""
        valid = ["padding", "scale", "lock_x", "lock_y", "lock_width", "lock_height"]
        for arg, value in settings.items():
            if arg not in valid:
                raise ValueError(f"invalid tracking setting argument {arg}. The valid "
                                 f"arguments are {valid}")  # fmt: skip
            if arg == "padding":
                self._padding = tuple(value)

    def show_debug_window(self) -> None:
        """Open the window now (it opens at the first ``render('screen')`` otherwise)."""
        self._show(self._draw(False, False, False))

    def hide_debug_window(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None

    def close(self) -> None:
        self.hide_debug_window()

    def render(
        self,
        mode: str = "screen",
        verbose: bool = False,
        hide_background: bool = False,
        hide_grid: bool = False,
        hide_edges: bool = False,
        hide_voxels: bool = False,
    ) -> np.ndarray | None:
        """An image array for ``img`` / ``rgb_array``; a window frame for ``screen`` /
        ``human``."""
        if mode not in MODES:
            raise ValueError(f"mode {mode} is not a valid mode. The valid modes are "
                             f"{list(MODES)}")  # fmt: skip
        self._follow()
        frame = self._draw(hide_background, hide_edges, hide_voxels)
        out = None
        if mode in ("img", "rgb_array"):
            out = frame
        else:
            self._show(frame)
        self._timer.step(verbose=verbose)
        while not self._timer.should_step():
            time.sleep(0.001)
        return out

    # -- drawing
    def _follow(self) -> None:
        if not self._tracking:
            return
        t = self._sim.get_time()
        boxes = [self._sim.object_pos_at_time(t, name) for name in self._tracking]
        xs = np.concatenate([b[0] for b in boxes])
        ys = np.concatenate([b[1] for b in boxes])
        self.pos = (float(xs.min() + xs.max()) / 2, float(ys.min() + ys.max()) / 2)

    def _draw(self, hide_background: bool, hide_edges: bool, hide_voxels: bool) -> np.ndarray:
        voxel = EvoSim.VOXEL_SIZE
        width, height = self.view_size[0] * voxel, self.view_size[1] * voxel
        x0 = self.pos[0] * voxel - width / 2
        y0 = self.pos[1] * voxel - height / 2
        ppu = self.resolution[0] / width
        background = (255, 255, 255) if hide_background else BACKGROUND
        frame = render_view(self._sim.simulator, 0, (x0, y0, width, height), ppu, background,
                            edges=not hide_edges, voxels=not hide_voxels)  # fmt: skip
        if frame.shape[:2] != (self.resolution[1], self.resolution[0]):
            from PIL import Image

            frame = np.asarray(Image.fromarray(frame).resize(self.resolution))
        return frame

    def _show(self, frame: np.ndarray) -> None:
        if self._window is None:
            self._window = Window()
        self._window.show(frame)
