"""``codesign render``: a stored controller driving its body, as an animation, and a picture
of a run's best bodies."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from codesign.engine import one_thread
from codesign.store import RunStore, StoreError, best_body
from codesign.training import _load, evaluation_episode, member_envs, ppo_config
from voxelsim.constants import MATERIAL_COLORS

VOXEL_COLORS = {  # voxelsim's colour of each robot material, as matplotlib takes it
    code: tuple(channel / 255 for channel in rgb) for code, rgb in MATERIAL_COLORS.items()
}


def chosen_body(store: RunStore) -> int:
    """The body ``render`` shows by default: the best by true potential when re-evaluated,
    else by the highest fitness it was selected with (:func:`store.best_body`'s rule)."""
    reev = store.reevaluations()
    best = (best_body({b: r["fitness"] for b, r in reev.items()}) if reev
            else best_body({r["body_id"]: r["fitness"] for r in store.evaluations()}))  # fmt: skip
    if best is None:
        raise StoreError(f"{store.folder} has no evaluated bodies yet")
    return best[0]


def controller_for(store: RunStore, body: int, iterations: int | None) -> tuple[str, Path, int]:
    """(kind, file, budget) of the stored controller of ``body`` trained to ``iterations``
    (default: the longest-trained one)."""
    found = []
    for kind in ("run", "reeval"):
        c = store.controllers(kind).get(body)
        if c is not None:
            found.append((kind, c[1], c[0]))
    if not found:
        raise StoreError(f"body {body} has no stored controller in {store.folder}")
    if iterations is None:
        return max(found, key=lambda f: f[2])
    for f in found:
        if f[2] == iterations:
            return f
    have = ", ".join(f"{f[2]} ({f[0]})" for f in found)
    raise StoreError(f"body {body} has controllers trained to {have}, not {iterations}")


def animate(folder, body: int | None, iterations: int | None, out, every: int = 2) -> dict:
    """Run the stored controller deterministically for one episode and write every
    ``every``-th frame to ``out`` (GIF, or MP4 with ffmpeg)."""
    import ppo_lite as pl
    import voxelgym

    with RunStore.open(folder, readonly=True) as store:
        cfg = store.config
        body = chosen_body(store) if body is None else int(body)
        bodies = store.bodies()
        if body not in bodies:
            raise StoreError(f"no body {body} in {store.folder}")
        kind, path, budget = controller_for(store, body, iterations)
        if not path.is_file():
            raise StoreError(
                f"body {body}'s {kind} controller ({path.name}) is not in {store.folder}: a "
                "slim pack keeps only the controllers resuming reads; render from the full "
                "folder or a full pack"
            )
        state = _load(path.read_bytes())
    grid = bodies[body]["grid"]
    ppo = ppo_config(cfg.eval_interval)
    env = member_envs(cfg.task, [grid], ppo.num_envs, ppo.action_shift)
    view = member_envs(cfg.task, [grid], 1, ppo.action_shift, render_mode="rgb_array")
    trainer = pl.PopulationTrainer(env, view, 1, ppo, keys=[state["key"]])
    trainer.load_member(0, state)
    frames = []

    def grab(t: int) -> None:  # the reset state and every ``every``-th step
        if t % every == 0:
            frames.append(view.render()[0])

    with one_thread():  # as the episode was stepped in a worker
        (episode,) = evaluation_episode(trainer, view, 1.0, on_step=grab)
    voxelgym.save_animation(frames, out, fps=max(1, round(100 / every)))
    return {
        "body": body,
        "kind": kind,
        "budget": budget,
        "return": episode["return"],
        "steps": episode["steps"],
    }


def draw_bodies(folder, out, top: int = 10) -> list[int]:
    """A grid of the run's ``top`` bodies by final fitness, drawn as coloured voxels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    with RunStore.open(folder, readonly=True) as store:
        last = {r["body_id"]: r["fitness"] for r in store.evaluations()}
        reev = store.reevaluations()
        bodies = store.bodies()
    if not last:
        raise StoreError(f"{folder} has no evaluated bodies yet")
    ids = sorted(last, key=lambda b: (-last[b], b))[:top]
    cols = min(5, len(ids))
    rows = math.ceil(len(ids) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.2 * cols, 2.5 * rows), squeeze=False)
    cmap = ListedColormap([VOXEL_COLORS[i] for i in range(5)])
    for ax in axes.ravel():
        ax.axis("off")
    for ax, b in zip(axes.ravel(), ids, strict=False):
        grid = np.asarray(bodies[b]["grid"])
        ax.imshow(grid, cmap=cmap, vmin=-0.5, vmax=4.5)
        h, w = grid.shape
        for y in range(h):
            for x in range(w):
                if grid[y, x]:
                    ax.add_patch(plt.Rectangle((x - 0.5, y - 0.5), 1, 1, fill=False, lw=0.8))
        title = f"body {b}\nfitness {last[b]:.3g}"
        if b in reev:
            title += f", true {reev[b]['fitness']:.3g}"
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return ids
