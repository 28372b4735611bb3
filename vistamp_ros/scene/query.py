"""Small geometric queries on a loaded scene's boxes (tests, rendering, start-state sanity checks)."""

from __future__ import annotations

import numpy as np

from vistamp_ros.scene.model import Scene


def points_in_boxes(scene: Scene, points, pad: float = 0.0) -> np.ndarray:
    """(P,) bool: the point lies in some closed box grown by ``pad`` (negative ``pad`` shrinks)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(scene.boxes) == 0:
        return np.zeros(len(pts), dtype=bool)
    lo, hi = scene.boxes[:, 0] - pad, scene.boxes[:, 1] + pad
    inside = np.all((pts[:, None, :] >= lo[None]) & (pts[:, None, :] <= hi[None]), axis=2)
    return inside.any(axis=1)


def boxes_overlapping(scene: Scene, lo, hi, strict: bool = True) -> list[str]:
    """Names of boxes meeting the box [lo, hi]; ``strict`` ignores boxes that only touch it."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    if len(scene.boxes) == 0:
        return []
    blo, bhi = scene.boxes[:, 0], scene.boxes[:, 1]
    hit = np.all((blo < hi) & (bhi > lo), axis=1) if strict else np.all((blo <= hi) & (bhi >= lo), axis=1)
    return [scene.box_names[i] for i in np.flatnonzero(hit)]


def box(scene: Scene, name: str) -> np.ndarray:
    """(2, 3) lo/hi of the box called ``name``."""
    try:
        return scene.boxes[scene.box_names.index(name)]
    except ValueError:
        raise KeyError(f"scene {scene.name!r} has no box {name!r}") from None
