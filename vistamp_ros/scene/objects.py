"""Collision objects added to a scene at runtime (modelled on moveit_msgs/CollisionObject: an id, an object pose
in the planning frame, solid primitives and meshes, each with a pose relative to the object's).

Changes follow MoveIt's operations (``apply_change``): ADD puts an object in (replacing one of the same id), REMOVE
takes it out (an empty id: every object), APPEND adds shapes to an object (creating it when missing), MOVE gives an
existing object a new pose and keeps its shapes.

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
    frame, ``faces``); ``pose`` (4, 4) places it in its object's frame (``CollisionObject.pose``)."""

    kind: str
    dimensions: tuple[float, ...] = ()
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    def __post_init__(self) -> None:
        need = {"box": 3, "sphere": 1, "cylinder": 2, "mesh": 0}
        if self.kind not in need:
            raise ValueError(f"shape kind {self.kind!r} is not one of {', '.join(need)}")
        pose = _checked_pose(self.pose, self.kind)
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


    def contains(self, points: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """Which of ``points`` (N, 3) lie inside the shape placed at ``pose @ self.pose`` (a mesh: inside its
        bounding box in its own frame, a superset of the mesh)."""
        world = np.asarray(pose, dtype=np.float64) @ self.pose
        local = (np.atleast_2d(points) - world[:3, 3]) @ world[:3, :3]
        if self.kind == "sphere":
            return np.linalg.norm(local, axis=1) <= self.dimensions[0]
        if self.kind == "box":
            return np.all(np.abs(local) <= 0.5 * np.asarray(self.dimensions), axis=1)
        if self.kind == "cylinder":
            height, radius = self.dimensions
            return (np.abs(local[:, 2]) <= 0.5 * height) & (np.linalg.norm(local[:, :2], axis=1) <= radius)
        return np.all((local >= self.vertices.min(axis=0)) & (local <= self.vertices.max(axis=0)), axis=1)


@dataclass(frozen=True)
class CollisionObject:
    """``pose`` places the object in the planning frame; each shape's pose is relative to it (MoveIt's
    ``CollisionObject.pose`` and ``primitive_poses``)."""

    id: str
    shapes: tuple[Shape, ...]
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        if not self.id:
            raise ValueError("a collision object needs a non-empty id")
        if not self.shapes:
            raise ValueError(f"collision object {self.id!r} has no shapes")
        object.__setattr__(self, "shapes", tuple(self.shapes))
        object.__setattr__(self, "pose", _checked_pose(self.pose, f"object {self.id!r}"))

    def placed_shapes(self) -> list[tuple[Shape, np.ndarray]]:
        """(shape, its pose in the planning frame) for every shape."""
        return [(shape, self.pose @ shape.pose) for shape in self.shapes]

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Which of ``points`` (N, 3) lie inside one of the object's shapes (``Shape.contains``)."""
        inside = np.zeros(len(np.atleast_2d(points)), dtype=bool)
        for shape in self.shapes:
            inside |= shape.contains(points, self.pose)
        return inside


ADD, REMOVE, APPEND, MOVE = 0, 1, 2, 3  # moveit_msgs/CollisionObject operations
OPERATION_NAMES = {ADD: "ADD", REMOVE: "REMOVE", APPEND: "APPEND", MOVE: "MOVE"}


@dataclass(frozen=True)
class ObjectChange:
    """One operation on the runtime objects: ``shapes`` for ADD / APPEND, ``pose`` for ADD / APPEND (of a new
    object) / MOVE."""

    operation: int
    id: str
    shapes: tuple[Shape, ...] = ()
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))


def pose_at(centre, yaw: float = 0.0) -> np.ndarray:
    """The 4x4 pose at ``centre`` turned by ``yaw`` about z."""
    pose = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    pose[:2, :2] = [[c, -s], [s, c]]
    pose[:3, 3] = np.asarray(centre, dtype=np.float64)
    return pose


def box_object(oid: str, size, centre, yaw: float = 0.0) -> CollisionObject:
    """A one-box object: ``size`` (x, y, z) m, centred at ``centre``, turned by ``yaw`` about z."""
    return CollisionObject(oid, (Shape("box", tuple(float(v) for v in size)),), pose_at(centre, yaw))


def apply_change(objects: Mapping[str, CollisionObject], change: ObjectChange) -> dict[str, CollisionObject]:
    """The objects after ``change`` (a new dict; ``objects`` is not modified). ValueError naming the problem when
    the change cannot be applied (unknown operation, REMOVE / MOVE of an unknown id, MOVE with shapes, ADD without
    shapes)."""
    out = dict(objects)
    op, oid = change.operation, change.id
    if op not in OPERATION_NAMES:
        raise ValueError(f"object {oid!r}: operation {op} is not ADD (0), REMOVE (1), APPEND (2) or MOVE (3)")
    if op == REMOVE:
        if not oid:
            return {}
        if oid not in out:
            raise ValueError(f"REMOVE of object {oid!r}: no such object (have: {', '.join(sorted(out)) or 'none'})")
        del out[oid]
    elif op == MOVE:
        if oid not in out:
            raise ValueError(f"MOVE of object {oid!r}: no such object (have: {', '.join(sorted(out)) or 'none'})")
        if change.shapes:
            raise ValueError(f"MOVE of object {oid!r} must not carry shapes (MoveIt: geometry arrays empty)")
        out[oid] = replace(out[oid], pose=change.pose)
    elif op == APPEND and oid in out:
        old = out[oid]
        moved = np.linalg.inv(old.pose) @ _checked_pose(change.pose, f"object {oid!r}")
        out[oid] = replace(old, shapes=old.shapes + tuple(replace(s, pose=moved @ s.pose) for s in change.shapes))
    else:
        out[oid] = CollisionObject(oid, change.shapes, change.pose)
    return out


def _checked_pose(pose, what: str) -> np.ndarray:
    pose = np.asarray(pose, dtype=np.float64)
    if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
        raise ValueError(f"{what} pose must be a finite 4x4 matrix")
    r = pose[:3, :3]
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
        raise ValueError(f"{what} pose rotation is not a rotation matrix")
    return pose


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
        for k, (shape, pose) in enumerate(objects[oid].placed_shapes()):
            name = f"{oid}/{k}"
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


def same_object(a: CollisionObject, b: CollisionObject, atol: float = 1e-9) -> bool:
    """The same geometry in the same place (to ``atol``: a pose sent through a quaternion comes back rounded)."""
    if a.id != b.id or len(a.shapes) != len(b.shapes) or not np.allclose(a.pose, b.pose, atol=atol):
        return False
    for s, t in zip(a.shapes, b.shapes):
        if s.kind != t.kind or not np.allclose(s.dimensions, t.dimensions, atol=atol):
            return False
        if not np.allclose(s.pose, t.pose, atol=atol):
            return False
        if s.kind == "mesh" and not (s.vertices.shape == t.vertices.shape and np.array_equal(s.faces, t.faces)
                                     and np.allclose(s.vertices, t.vertices, atol=atol)):
            return False
    return True
