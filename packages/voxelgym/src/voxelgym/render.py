"""Drawing voxel worlds without a display (Pillow) and writing episodes to GIF or MP4."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

import voxelsim as vs
from voxelsim.constants import MATERIAL_COLORS

COLORS = MATERIAL_COLORS  # voxelsim's colour of each material (the one table of them)
# Objects that are neither the robot nor fixed terrain (a package, a beam, blocks) each get
# one colour of this cycle, by their order in the world, so that they can be told apart.
OBJECT_COLORS = ((112, 173, 71), (165, 105, 189), (72, 160, 170), (214, 96, 77), (225, 190, 60))
BOX_COLOR = OBJECT_COLORS[0]  # the first such object: Carrier's and Pusher's package
SKY = (255, 255, 255)


def camera_for(resolution: tuple[int, int]) -> Camera:
    """The default view (4 sim units = 40 voxels wide, EvoGym's) at ``resolution = (width,
    height)`` pixels: its height in sim units follows the frame's aspect."""
    if (
        not isinstance(resolution, tuple | list) or len(resolution) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in resolution)
    ):  # fmt: skip
        raise ValueError(f"resolution must be (width, height) in pixels, got {resolution!r}")
    width_px, height_px = resolution
    return Camera(width=Camera.width, height=Camera.width * height_px / width_px,
                  ppu=width_px / Camera.width)  # fmt: skip


@dataclass
class Camera:
    """A view ``width`` x ``height`` sim units at ``ppu`` pixels per unit. It follows the
    tracked objects' mean centre of mass in x and, once that rises above the view's middle
    or falls below it, in y; ``y0`` is the lowest the view's bottom edge goes."""

    width: float = 4.0
    height: float = 2.0
    ppu: float = 160.0
    y0: float = -0.3


def render_world(
    sim: vs.Simulator,
    world: int,
    camera: Camera | None = None,
    tracked: Sequence[str] = ("robot",),
    background: tuple[int, int, int] = SKY,
    edges: bool = True,
    voxels: bool = True,
) -> np.ndarray:
    """RGB frame ``(H, W, 3)`` uint8 of ``world``'s current snapshot, centred on ``tracked``
    (cells outlined unless ``edges`` is false; the background alone unless ``voxels``)."""
    cam = camera or Camera()
    names = sim.models[world].names
    follow = [n for n in tracked if n in names]
    if follow:
        centre = np.mean([sim.com(world, n) for n in follow], axis=0)
    else:
        centre = sim.positions(world).mean(axis=0)
    x0 = float(centre[0]) - cam.width / 2
    y_bottom = max(cam.y0, float(centre[1]) - cam.height / 2)
    return render_view(sim, world, (x0, y_bottom, cam.width, cam.height), cam.ppu, background,
                       edges, voxels)  # fmt: skip


def render_view(
    sim: vs.Simulator,
    world: int,
    view: tuple[float, float, float, float],
    ppu: float,
    background: tuple[int, int, int] = SKY,
    edges: bool = True,
    voxels: bool = True,
) -> np.ndarray:
    """RGB frame of the rectangle ``view = (x_left, y_bottom, width, height)`` (sim units) of
    ``world``'s current snapshot at ``ppu`` pixels per unit (no cells drawn unless
    ``voxels``: EvoGym's ``hide_voxels``)."""
    model = sim.models[world]
    pos = sim.positions(world)
    x0, y_bottom, width, height = view
    W, H = round(width * ppu), round(height * ppu)
    img = Image.new("RGB", (W, H), background)
    if not voxels:
        return np.asarray(img)
    draw = ImageDraw.Draw(img)

    def px(p):
        return [((x - x0) * ppu, H - (y - y_bottom) * ppu) for x, y in p]

    fixed = [bool((info.structure[info.structure > 0] == 5).all()) for info in model.objects]
    tint, k = {}, 0
    for i, info in enumerate(model.objects):
        if not info.is_robot and not fixed[i]:
            tint[i] = OBJECT_COLORS[k % len(OBJECT_COLORS)]
            k += 1
    order = sorted(range(len(model.objects)), key=lambda i: model.objects[i].is_robot)
    outline = (20, 20, 20) if edges else None
    for oi in order:  # terrain and objects first, the robot on top
        info = model.objects[oi]
        for c in range(info.cells.start, info.cells.stop):
            tl, tr, bl, br = model.cell_corners[c]
            quad = pos[[tl, tr, br, bl]]
            if quad[:, 0].max() < x0 - 0.2 or quad[:, 0].min() > x0 + width + 0.2:
                continue
            if quad[:, 1].max() < y_bottom - 0.2 or quad[:, 1].min() > y_bottom + height + 0.2:
                continue
            color = tint.get(oi, COLORS[int(model.cell_material[c])])
            draw.polygon(px(quad), fill=color, outline=outline)
    return np.asarray(img)


class Window:
    """A matplotlib window that shows frames as they come (``render_mode="human"``); without
    a display it raises one line saying how to render to an array instead."""

    def __init__(self) -> None:
        self._figure = self._image = None

    def show(self, frame: np.ndarray) -> None:
        if self._figure is None:
            import os

            if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
                raise RuntimeError(
                    "no display to open a window on; render to an RGB array instead "
                    "(render_mode='rgb_array', or render('img') in voxelgym.evogym); "
                    "voxelgym.save_animation writes frames to a GIF"
                )
            try:
                import matplotlib.pyplot as plt

                plt.ion()
                self._figure, axes = plt.subplots()
            except Exception as exc:  # no GUI backend: one line, how to do without
                raise RuntimeError(
                    f"cannot open a window ({type(exc).__name__}: {exc}); render to an RGB "
                    "array instead (render_mode='rgb_array')"
                ) from None
            axes.axis("off")
            self._image = axes.imshow(frame)
        else:
            self._image.set_data(frame)
        self._figure.canvas.draw_idle()
        self._figure.canvas.flush_events()

    def close(self) -> None:
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = self._image = None


def save_animation(frames: Sequence[np.ndarray], path: str | Path, fps: int = 50) -> Path:
    """Write frames to ``path``: ``.gif`` with Pillow, ``.mp4`` through ffmpeg if installed."""
    path = Path(path)
    if not frames:
        raise ValueError("no frames to save")
    if path.suffix.lower() == ".gif":
        images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
        images[0].save(
            path,
            save_all=True,
            append_images=images[1:],
            duration=max(1, round(1000 / fps)),
            loop=0,
            optimize=False,
        )
        return path
    if path.suffix.lower() == ".mp4":
        ffmpeg = shutil.which("ffmpeg")
        if ffmpeg is None:
            raise ValueError("writing .mp4 needs ffmpeg on PATH; use a .gif path instead")
        h, w = frames[0].shape[:2]
        cmd = [
            ffmpeg,
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{w}x{h}",
            "-r",
            str(fps),
            "-i",
            "-",
            "-pix_fmt",
            "yuv420p",
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            str(path),
        ]
        data = b"".join(np.ascontiguousarray(f, dtype=np.uint8).tobytes() for f in frames)
        subprocess.run(cmd, input=data, check=True)
        return path
    raise ValueError(f"unsupported animation format {path.suffix!r}: use .gif or .mp4")
