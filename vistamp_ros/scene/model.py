"""The in-memory scene: obstacles, workspace bounds, target regions and start states.

A scene is immutable once loaded. Obstacles come in three kinds, each stored as flat numpy arrays
so that the collision and ray-casting kernels can consume them directly:

* axis-aligned boxes, ``boxes[i] = (lo, hi)``, shape (N, 2, 3);
* spheres, ``spheres[i] = (cx, cy, cz, r)``, shape (M, 4);
* triangle meshes, each a ``MeshObstacle`` (vertices (V, 3), faces (F, 3)) already placed in the world.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class MeshObstacle:
    name: str
    vertices: np.ndarray  # (V, 3) float64, world frame
    faces: np.ndarray  # (F, 3) int64

    @property
    def triangles(self) -> np.ndarray:
        """(F, 3, 3) corner coordinates."""
        return self.vertices[self.faces]

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) lo/hi of the mesh's AABB."""
        return np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)])


@dataclass(frozen=True)
class TargetRegion:
    """A box from which target centres are drawn; ``group`` names the room ("window", "door", "table", ...)."""

    name: str
    lo: np.ndarray
    hi: np.ndarray
    group: str = ""


@dataclass(frozen=True)
class StartState:
    name: str
    robot: str
    q: np.ndarray


@dataclass(frozen=True)
class Scene:
    name: str
    workspace_lo: np.ndarray  # (3,)
    workspace_hi: np.ndarray  # (3,)
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))
    box_names: tuple[str, ...] = ()
    spheres: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    sphere_names: tuple[str, ...] = ()
    meshes: tuple[MeshObstacle, ...] = ()
    target_regions: dict[str, TargetRegion] = field(default_factory=dict)
    start_states: dict[str, StartState] = field(default_factory=dict)
    default_robot: str = ""
    source: str = ""  # file the scene was loaded from, for messages

    def all_triangles(self) -> np.ndarray:
        """Every mesh triangle in the scene, (T, 3, 3)."""
        if not self.meshes:
            return np.zeros((0, 3, 3))
        return np.concatenate([m.triangles for m in self.meshes])

    def content_hash(self) -> str:
        """A stable hash of the geometry and bounds (not of names): keys cached VI-trees and roadmaps."""
        h = hashlib.sha256()
        for arr in (self.workspace_lo, self.workspace_hi, self.boxes, self.spheres):
            h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
        for mesh in self.meshes:
            h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
            h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
        return h.hexdigest()[:16]
