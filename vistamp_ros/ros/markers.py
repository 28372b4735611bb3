"""RViz markers of a plan and of the planning scene (pure: values in, a visualization_msgs/MarkerArray out; no node).

Plans: namespace `vistamp_plan`, fixed ids so every new plan replaces the previous one:
  0 target sphere (SPHERE; yellow on success, red when planning failed),
  1 the beam cone at the goal (TRIANGLE_LIST: side fan from the apex to the rim at the beam range, plus the cap),
  2 the flashlight apex path along the trajectory (LINE_STRIP),
  3 the beam axis at the goal (LINE_LIST, apex to range).
The scene (``scene_markers``): the loaded scene's obstacles and the runtime collision objects.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from vistamp_ros.geometry.primitives import FieldOfView, Sphere

NAMESPACE = "vistamp_plan"
TARGET_ID, CONE_ID, PATH_ID, AXIS_ID = 0, 1, 2, 3


def _pt(v) -> Point:
    return Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _marker(header: Header, mid: int, mtype: int, rgba) -> Marker:
    m = Marker(header=header, ns=NAMESPACE, id=mid, type=mtype, action=Marker.ADD)
    m.pose.orientation.w = 1.0
    m.color = ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))
    return m


def target_marker(target: Sphere, header: Header, ok: bool = True) -> Marker:
    m = _marker(header, TARGET_ID, Marker.SPHERE, (1.0, 0.85, 0.1, 0.5) if ok else (1.0, 0.1, 0.1, 0.5))
    m.pose.position = _pt(target.center)
    m.scale.x = m.scale.y = m.scale.z = 2.0 * float(target.radius)
    return m


def cone_triangles(apex, axis, fov: FieldOfView, n_segments: int = 24) -> np.ndarray:
    """(2 * n_segments * 3, 3) vertices of the cone's side fan and cap, in triangle-list order."""
    apex = np.asarray(apex, dtype=np.float64)
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    h = float(fov.range)
    rim_r = h * np.tan(float(fov.half_angle))
    centre = apex + h * axis
    ang = np.linspace(0.0, 2.0 * np.pi, n_segments + 1)
    rim = centre + rim_r * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)
    tris = []
    for k in range(n_segments):
        tris += [apex, rim[k], rim[k + 1]]
        tris += [centre, rim[k + 1], rim[k]]
    return np.asarray(tris)


def plan_markers(target: Sphere, frame_id: str, stamp=None, goal_ray=None, fov: FieldOfView | None = None,
                 apex_path=None, ok: bool = True) -> MarkerArray:
    """The markers of one answer. `goal_ray` = (apex, axis) at the goal; `apex_path` (K,3) flashlight apex positions
    along the trajectory. Without them (failure) only the target is drawn and the other ids are deleted."""
    from vistamp_ros.ros.conversions import to_time_msg

    header = Header(frame_id=frame_id, stamp=to_time_msg(stamp))
    out = MarkerArray()
    out.markers.append(target_marker(target, header, ok))
    if goal_ray is None or fov is None:
        for mid in (CONE_ID, PATH_ID, AXIS_ID):
            out.markers.append(Marker(header=header, ns=NAMESPACE, id=mid, action=Marker.DELETE))
        return out
    apex, axis = (np.asarray(a, dtype=np.float64) for a in goal_ray)
    cone = _marker(header, CONE_ID, Marker.TRIANGLE_LIST, (1.0, 1.0, 0.6, 0.25))
    cone.scale.x = cone.scale.y = cone.scale.z = 1.0
    cone.points = [_pt(p) for p in cone_triangles(apex, axis, fov)]
    out.markers.append(cone)
    path = _marker(header, PATH_ID, Marker.LINE_STRIP, (0.1, 0.6, 1.0, 1.0))
    path.scale.x = 0.01
    pts = np.asarray(apex_path if apex_path is not None else apex[None], dtype=np.float64).reshape(-1, 3)
    if len(pts) == 1:  # a LINE_STRIP needs two points
        pts = np.vstack([pts, pts])
    path.points = [_pt(p) for p in pts]
    out.markers.append(path)
    axis_m = _marker(header, AXIS_ID, Marker.LINE_LIST, (1.0, 0.6, 0.0, 1.0))
    axis_m.scale.x = 0.005
    axis_m.points = [_pt(apex), _pt(apex + float(fov.range) * axis / np.linalg.norm(axis))]
    out.markers.append(axis_m)
    return out


# ---------------------------------------------------------------------------------------------------------------
# The scene the planner believes in (namespaces `vistamp_scene`: the loaded scene, grey; `vistamp_objects`: the
# runtime collision objects, orange, one id per shape). The array starts with DELETEALL, so removed objects vanish.
SCENE_NAMESPACE, OBJECTS_NAMESPACE = "vistamp_scene", "vistamp_objects"
SCENE_RGBA, OBJECT_RGBA = (0.6, 0.6, 0.65, 0.35), (1.0, 0.5, 0.1, 0.6)


def _pose_msg(matrix):
    from vistamp_ros.ros.collision_objects import matrix_to_pose

    return matrix_to_pose(matrix)


def _mesh_points(vertices: np.ndarray, faces: np.ndarray) -> list[Point]:
    return [_pt(p) for p in np.asarray(vertices)[np.asarray(faces).reshape(-1)]]


def scene_markers(scene, objects, frame_id: str, stamp=None) -> MarkerArray:
    """Markers of ``scene`` (a ``scene.model.Scene``: boxes, balls, meshes) and of ``objects`` (id ->
    ``scene.objects.CollisionObject``) in ``frame_id``."""
    from vistamp_ros.ros.conversions import to_time_msg

    header = Header(frame_id=frame_id, stamp=to_time_msg(stamp))
    out = MarkerArray(markers=[Marker(header=header, action=Marker.DELETEALL)])

    def add(ns, mtype, rgba, pose=None, scale=(1.0, 1.0, 1.0), points=None):
        m = _marker(header, len(out.markers) - 1, mtype, rgba)
        m.ns = ns
        if pose is not None:
            m.pose = _pose_msg(pose)
        m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
        if points is not None:
            m.points = points
        out.markers.append(m)

    for lo, hi in np.asarray(scene.boxes).reshape(-1, 2, 3):
        pose = np.eye(4)
        pose[:3, 3] = 0.5 * (lo + hi)
        add(SCENE_NAMESPACE, Marker.CUBE, SCENE_RGBA, pose, hi - lo)
    for x, y, z, r in np.asarray(scene.spheres).reshape(-1, 4):
        pose = np.eye(4)
        pose[:3, 3] = (x, y, z)
        add(SCENE_NAMESPACE, Marker.SPHERE, SCENE_RGBA, pose, (2 * r,) * 3)
    for mesh in scene.meshes:
        add(SCENE_NAMESPACE, Marker.TRIANGLE_LIST, SCENE_RGBA, points=_mesh_points(mesh.vertices, mesh.faces))
    for oid in sorted(objects):
        for shape, pose in objects[oid].placed_shapes():
            d = shape.dimensions
            if shape.kind == "box":
                add(OBJECTS_NAMESPACE, Marker.CUBE, OBJECT_RGBA, pose, d)
            elif shape.kind == "sphere":
                add(OBJECTS_NAMESPACE, Marker.SPHERE, OBJECT_RGBA, pose, (2 * d[0],) * 3)
            elif shape.kind == "cylinder":  # RViz's cylinder: axis z, scale x/y the diameter (d = height, radius)
                add(OBJECTS_NAMESPACE, Marker.CYLINDER, OBJECT_RGBA, pose, (2 * d[1], 2 * d[1], d[0]))
            else:
                placed = shape.vertices @ pose[:3, :3].T + pose[:3, 3]
                add(OBJECTS_NAMESPACE, Marker.TRIANGLE_LIST, OBJECT_RGBA, points=_mesh_points(placed, shape.faces))
    return out
