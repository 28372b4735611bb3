"""Pure conversions between collision object messages and the core's ``scene.objects`` values (no node).

The message is ``vistamp_msgs/CollisionObject`` (the part of ``moveit_msgs/CollisionObject`` vistamp uses, same
field names and operations); the functions read fields by name, so ``moveit_msgs/msg/CollisionObject`` itself works
where it is installed (its ``planes`` must be empty; ``type`` and ``subframe_*`` are ignored).

Frames: the object's ``pose`` is in ``header.frame_id``; ``change_from_msg`` takes the 4x4 transform from that
frame to the planning frame (None: already the planning frame). Shape poses are relative to the object's pose, as
in MoveIt. Problems raise ``ObjectError`` naming the object and what is wrong.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from shape_msgs.msg import Mesh, MeshTriangle, SolidPrimitive
from std_msgs.msg import Header

from vistamp_ros.ros.conversions import matrix_to_pose, pose_to_matrix
from vistamp_ros.scene.objects import (ADD, APPEND, MOVE, OPERATION_NAMES, REMOVE, CollisionObject, ObjectChange,
                                       Shape)

# shape_msgs/SolidPrimitive types -> our shape kinds (the dimensions' order is the message's: BOX_X/Y/Z,
# SPHERE_RADIUS, CYLINDER_HEIGHT/RADIUS)
_KINDS = {SolidPrimitive.BOX: "box", SolidPrimitive.SPHERE: "sphere", SolidPrimitive.CYLINDER: "cylinder"}
_TYPES = {kind: code for code, kind in _KINDS.items()}
_UNSUPPORTED = {SolidPrimitive.CONE: "CONE", SolidPrimitive.PRISM: "PRISM"}


class ObjectError(ValueError):
    pass


def operation_of(msg) -> int:
    """The ``operation`` byte as an int (rclpy gives ``byte`` fields as 1-byte ``bytes``)."""
    op = msg.operation
    return int(op[0]) if isinstance(op, (bytes, bytearray)) else int(op)


def _shapes(msg, oid: str) -> tuple[Shape, ...]:
    if len(msg.primitives) != len(msg.primitive_poses):
        raise ObjectError(f"object {oid!r}: {len(msg.primitives)} primitives but {len(msg.primitive_poses)} "
                          "primitive_poses (one pose per primitive)")
    if len(msg.meshes) != len(msg.mesh_poses):
        raise ObjectError(f"object {oid!r}: {len(msg.meshes)} meshes but {len(msg.mesh_poses)} mesh_poses")
    if len(getattr(msg, "planes", ())):
        raise ObjectError(f"object {oid!r}: planes (unbounded half-spaces) are not supported; use a box")
    shapes = []
    for k, (prim, pose) in enumerate(zip(msg.primitives, msg.primitive_poses)):
        kind = _KINDS.get(int(prim.type))
        if kind is None:
            name = _UNSUPPORTED.get(int(prim.type), f"type {int(prim.type)}")
            raise ObjectError(f"object {oid!r} primitive {k}: {name} is not supported (BOX, SPHERE, CYLINDER)")
        try:
            shapes.append(Shape(kind, tuple(float(d) for d in prim.dimensions), pose_to_matrix(pose)))
        except ValueError as exc:
            raise ObjectError(f"object {oid!r} primitive {k}: {exc}") from None
    for k, (mesh, pose) in enumerate(zip(msg.meshes, msg.mesh_poses)):
        vertices = np.array([[p.x, p.y, p.z] for p in mesh.vertices], dtype=np.float64).reshape(-1, 3)
        faces = np.array([list(t.vertex_indices) for t in mesh.triangles], dtype=np.int64).reshape(-1, 3)
        try:
            shapes.append(Shape("mesh", (), pose_to_matrix(pose), vertices, faces))
        except ValueError as exc:
            raise ObjectError(f"object {oid!r} mesh {k}: {exc}") from None
    return tuple(shapes)


def change_from_msg(msg, to_planning: np.ndarray | None = None) -> ObjectChange:
    """A CollisionObject message -> ``ObjectChange`` in the planning frame. ObjectError when it is malformed."""
    oid = str(msg.id)
    op = operation_of(msg)
    if op not in OPERATION_NAMES:
        raise ObjectError(f"object {oid!r}: operation {op} is not ADD (0), REMOVE (1), APPEND (2) or MOVE (3)")
    if op != REMOVE and not oid:
        raise ObjectError(f"{OPERATION_NAMES[op]} needs a non-empty object id")
    if op == REMOVE:
        return ObjectChange(REMOVE, oid)
    try:
        pose = pose_to_matrix(msg.pose)
    except ValueError as exc:
        raise ObjectError(f"object {oid!r}: {exc}") from None
    if to_planning is not None:
        pose = np.asarray(to_planning, dtype=np.float64) @ pose
    shapes = _shapes(msg, oid)
    if op == MOVE and shapes:
        raise ObjectError(f"MOVE of object {oid!r} must leave the geometry arrays empty (MoveIt's rule)")
    if op in (ADD, APPEND) and not shapes:
        raise ObjectError(f"{OPERATION_NAMES[op]} of object {oid!r} has no primitives and no meshes")
    return ObjectChange(op, oid, shapes, pose)


def object_to_msg(obj: CollisionObject, msg_cls, frame_id: str, stamp=None, operation: int = ADD):
    """``obj`` as a ``msg_cls`` (vistamp_msgs/msg/CollisionObject or a type with its fields) in ``frame_id``."""
    from vistamp_ros.ros.conversions import to_time_msg

    msg = msg_cls()
    msg.header = Header(frame_id=frame_id, stamp=to_time_msg(stamp))
    msg.id = obj.id
    msg.pose = matrix_to_pose(obj.pose)
    for shape in obj.shapes:
        if shape.kind == "mesh":
            msg.meshes.append(Mesh(triangles=[MeshTriangle(vertex_indices=[int(i) for i in f]) for f in shape.faces],
                                   vertices=[Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))
                                             for v in shape.vertices]))
            msg.mesh_poses.append(matrix_to_pose(shape.pose))
        else:
            msg.primitives.append(SolidPrimitive(type=_TYPES[shape.kind], dimensions=list(shape.dimensions)))
            msg.primitive_poses.append(matrix_to_pose(shape.pose))
    msg.operation = bytes([operation])
    return msg


__all__ = ["ADD", "APPEND", "MOVE", "REMOVE", "ObjectError", "change_from_msg", "matrix_to_pose",
           "object_to_msg", "operation_of", "pose_to_matrix"]
