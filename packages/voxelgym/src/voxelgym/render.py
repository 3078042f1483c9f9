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

# EvoGym-like material colours: empty, rigid, soft, H-actuator, V-actuator, fixed
COLORS = {
    1: (38, 38, 38),
    2: (189, 189, 189),
    3: (254, 158, 68),
    4: (134, 183, 232),
    5: (90, 75, 65),
}
BOX_COLOR = (112, 173, 71)
SKY = (255, 255, 255)


@dataclass
class Camera:
    """A view ``width`` x ``height`` sim units at ``ppu`` pixels per unit, following the robot."""

    width: float = 4.0
    height: float = 2.0
    ppu: float = 160.0
    y0: float = -0.3


def render_world(sim: vs.Simulator, world: int, camera: Camera | None = None) -> np.ndarray:
    """RGB frame ``(H, W, 3)`` uint8 of ``world``'s current snapshot, centred on the robot."""
    cam = camera or Camera()
    model = sim.models[world]
    pos = sim.positions(world)
    names = model.names
    cx = float(sim.com(world, "robot")[0]) if "robot" in names else float(pos[:, 0].mean())
    x0 = cx - cam.width / 2
    W, H = round(cam.width * cam.ppu), round(cam.height * cam.ppu)
    img = Image.new("RGB", (W, H), SKY)
    draw = ImageDraw.Draw(img)

    def px(p):
        return [((x - x0) * cam.ppu, H - (y - cam.y0) * cam.ppu) for x, y in p]

    order = sorted(range(len(model.objects)), key=lambda i: model.objects[i].is_robot)
    for oi in order:  # terrain and boxes first, the robot on top
        info = model.objects[oi]
        for c in range(info.cells.start, info.cells.stop):
            tl, tr, bl, br = model.cell_corners[c]
            quad = pos[[tl, tr, br, bl]]
            if quad[:, 0].max() < x0 - 0.2 or quad[:, 0].min() > x0 + cam.width + 0.2:
                continue
            mat = int(model.cell_material[c])
            color = BOX_COLOR if info.name == "package" else COLORS[mat]
            draw.polygon(px(quad), fill=color, outline=(20, 20, 20))
    return np.asarray(img)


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
