"""Collision objects added to a scene at runtime (modelled on moveit_msgs/CollisionObject: an id, solid
primitives and meshes, each with a pose in the planning frame).

A ``CollisionObject`` becomes plain scene geometry (``with_objects``): a box whose pose keeps it axis-aligned is a
scene box, a rotated box and a cylinder are closed triangle meshes (the cylinder's polygon circumscribes the circle,
so the mesh contains the cylinder), a sphere is a scene ball, a mesh is a scene mesh. The objects' geometry is part
of the scene's content hash, so caches keyed by it never outlive a change.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np

from vistamp_ros.scene.model import MeshObstacle, Scene

CYLINDER_SECTIONS = 24  # sides of the polygon that replaces a cylinder's circle


@dataclass(frozen=True)
class Shape:
    """One solid of an object: ``kind`` "box" (dimensions = x, y, z sizes), "sphere" (radius), "cylinder"
    (height, radius; axis = the pose's z, as shape_msgs/SolidPrimitive) or "mesh" (``vertices`` in the shape's
    frame, ``faces``); ``pose`` (4, 4) places it in the planning frame."""

    kind: str
    dimensions: tuple[float, ...] = ()
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    def __post_init__(self) -> None:
        pose = np.asarray(self.pose, dtype=np.float64)
        need = {"box": 3, "sphere": 1, "cylinder": 2, "mesh": 0}
        if self.kind not in need:
            raise ValueError(f"shape kind {self.kind!r} is not one of {', '.join(need)}")
        if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
            raise ValueError(f"{self.kind} pose must be a finite 4x4 matrix")
        r = pose[:3, :3]
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise ValueError(f"{self.kind} pose rotation is not a rotation matrix")
        dims = tuple(float(d) for d in self.dimensions)
        if len(dims) != need[self.kind] or not all(np.isfinite(d) and d > 0 for d in dims):
            raise ValueError(f"{self.kind} needs {need[self.kind]} finite dimensions > 0, got {dims}")
        if self.kind == "mesh":
            v = np.asarray(self.vertices, dtype=np.float64)
            f = np.asarray(self.faces, dtype=np.int64)
            if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or f.ndim != 2 or f.shape[1] != 3 or len(f) < 4:
                raise ValueError("a mesh needs (V >= 4, 3) vertices and (F >= 4, 3) faces")
            if not np.all(np.isfinite(v)) or f.min() < 0 or f.max() >= len(v):
                raise ValueError("mesh vertices must be finite and faces must index them")
            object.__setattr__(self, "vertices", v)
            object.__setattr__(self, "faces", f)
        object.__setattr__(self, "pose", pose)
        object.__setattr__(self, "dimensions", dims)


@dataclass(frozen=True)
class CollisionObject:
    id: str
    shapes: tuple[Shape, ...]

    def __post_init__(self) -> None:
        if not self.id:
            raise ValueError("a collision object needs a non-empty id")
        if not self.shapes:
            raise ValueError(f"collision object {self.id!r} has no shapes")
        object.__setattr__(self, "shapes", tuple(self.shapes))


def box_corners(size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 8 corners and 12 outward triangles of a box of ``size`` centred at the origin."""
    h = 0.5 * np.asarray(size, dtype=np.float64)
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64) * h
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],
                  [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int64)
    return v, f


def cylinder_mesh(radius: float, height: float, sections: int = CYLINDER_SECTIONS) -> tuple[np.ndarray, np.ndarray]:
    """A closed prism about z that contains the cylinder (its polygon circumscribes the circle)."""
    r = radius / np.cos(np.pi / sections)
    a = 2.0 * np.pi * np.arange(sections) / sections
    ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    v = np.concatenate([np.c_[ring, np.full(sections, -0.5 * height)], np.c_[ring, np.full(sections, 0.5 * height)],
                        [[0.0, 0.0, -0.5 * height], [0.0, 0.0, 0.5 * height]]])
    k = np.arange(sections)
    n = (k + 1) % sections
    bottom, top = 2 * sections, 2 * sections + 1
    faces = np.concatenate([np.stack([k, n, sections + n], 1), np.stack([k, sections + n, sections + k], 1),
                            np.stack([np.full(sections, bottom), n, k], 1),
                            np.stack([np.full(sections, top), sections + k, sections + n], 1)])
    return v, faces.astype(np.int64)


def _place(vertices: np.ndarray, pose: np.ndarray) -> np.ndarray:
    return vertices @ pose[:3, :3].T + pose[:3, 3]


def _axis_aligned(pose: np.ndarray) -> bool:
    """The rotation only permutes or flips axes (a box stays an AABB)."""
    r = np.abs(pose[:3, :3])
    return bool(np.allclose(r, np.round(r), atol=1e-9))


def with_objects(scene: Scene, objects: Mapping[str, CollisionObject]) -> Scene:
    """``scene`` plus the geometry of ``objects`` (by id, in sorted order so the result does not depend on the
    order they were added in). Names are "<id>/<k>" for the object's k-th shape."""
    boxes, box_names = [np.asarray(scene.boxes).reshape(-1, 2, 3)], list(scene.box_names)
    spheres, sphere_names = [np.asarray(scene.spheres).reshape(-1, 4)], list(scene.sphere_names)
    meshes = list(scene.meshes)
    for oid in sorted(objects):
        for k, shape in enumerate(objects[oid].shapes):
            name, pose = f"{oid}/{k}", shape.pose
            if shape.kind == "sphere":
                spheres.append(np.array([[*pose[:3, 3], shape.dimensions[0]]]))
                sphere_names.append(name)
            elif shape.kind == "box" and _axis_aligned(pose):
                corners = _place(box_corners(shape.dimensions)[0], pose)
                boxes.append(np.stack([corners.min(axis=0), corners.max(axis=0)])[None])
                box_names.append(name)
            else:
                if shape.kind == "box":
                    v, f = box_corners(shape.dimensions)
                elif shape.kind == "cylinder":
                    v, f = cylinder_mesh(shape.dimensions[1], shape.dimensions[0])
                else:
                    v, f = shape.vertices, shape.faces
                meshes.append(MeshObstacle(name, _place(v, pose), f))
    return replace(scene, boxes=np.concatenate(boxes), box_names=tuple(box_names), spheres=np.concatenate(spheres),
                   sphere_names=tuple(sphere_names), meshes=tuple(meshes))
