"""Morphological diversity (paper: mean pairwise edit distance of the top 5 % of bodies)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from morph_evolve.bodies import EMPTY, as_body


def _bbox_align(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Crop both to their non-empty bounding box and pad to a common shape, bottom-left
    anchored (bodies stand on the ground), so that a shifted copy has distance 0."""
    out = []
    for g in (a, b):
        rows, cols = np.flatnonzero((g != EMPTY).any(1)), np.flatnonzero((g != EMPTY).any(0))
        out.append(g[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1] if rows.size else g[:0, :0])
    h = max(o.shape[0] for o in out)
    w = max(o.shape[1] for o in out)
    padded = []
    for o in out:
        p = np.zeros((h, w), dtype=np.int64)
        p[h - o.shape[0] :, : o.shape[1]] = o
        padded.append(p)
    return padded[0], padded[1]


def edit_distance(a: ArrayLike, b: ArrayLike, align: str = "none") -> int:
    """Number of cells whose materials differ.

    Args:
        a, b: Bodies of the same shape (``align="none"``, the default and the paper's
            definition) or of any shapes (``align="bbox"``: both cropped to their bounding
            boxes and compared bottom-left aligned, so translations do not count).
    """
    ga, gb = as_body(a, "a"), as_body(b, "b")
    if align == "bbox":
        ga, gb = _bbox_align(ga, gb)
    elif align != "none":
        raise ValueError(f"align must be 'none' or 'bbox', got {align!r}")
    if ga.shape != gb.shape:
        raise ValueError(f"bodies must have the same shape, got {ga.shape} and {gb.shape}")
    return int((ga != gb).sum())


def diversity(bodies: Sequence[ArrayLike], align: str = "none") -> float:
    """Mean edit distance over all unordered pairs of ``bodies`` (at least 2)."""
    grids = [as_body(b, f"bodies[{i}]") for i, b in enumerate(bodies)]
    if len(grids) < 2:
        raise ValueError(f"diversity needs at least 2 bodies, got {len(grids)}")
    total, pairs = 0, 0
    for i in range(len(grids)):
        for j in range(i + 1, len(grids)):
            total += edit_distance(grids[i], grids[j], align)
            pairs += 1
    return total / pairs


def high_performers(
    bodies: Sequence[ArrayLike], scores: ArrayLike, top_fraction: float = 0.05
) -> list[np.ndarray]:
    """The best ``ceil(top_fraction * n)`` bodies (at least 1) by score, best first."""
    s = np.asarray(scores, dtype=np.float64)
    if s.shape != (len(bodies),):
        raise ValueError(f"scores must have one entry per body ({len(bodies)}), got {s.shape}")
    if not np.isfinite(s).all():
        raise ValueError("scores must be finite")
    if not 0.0 < top_fraction <= 1.0:
        raise ValueError(f"top_fraction must be in (0, 1], got {top_fraction}")
    k = max(1, math.ceil(top_fraction * len(bodies) - 1e-9))
    order = np.argsort(-s, kind="stable")[:k]
    return [as_body(bodies[i]) for i in order]
