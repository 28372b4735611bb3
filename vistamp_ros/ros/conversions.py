"""Pure conversions between the planning core's numpy/value types and ROS 2 messages.

No node is needed: every function takes and returns plain values and message instances. Errors are ValueError
subclasses with a message that says what is wrong (`CloudError`, `JointStateError`, `TrajectoryError`,
`FrameMismatchError`); the node maps them to result codes (INVALID_POINT_CLOUD, INVALID_JOINT_STATE, ...).

Conventions: float64 numpy arrays, metres and radians. Joint states and trajectories are matched BY NAME, never by
position; an optional `prefix` (the UR driver's `tf_prefix`, e.g. "ur_") is prepended to every ROS joint name.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Pose, Quaternion, Transform, Vector3
from sensor_msgs.msg import JointState, PointCloud2, PointField
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from vistamp_msgs.msg import TargetSphere

from vistamp_ros.geometry.primitives import Sphere

__all__ = [
    "CloudError",
    "JointStateError",
    "TrajectoryError",
    "FrameMismatchError",
    "to_time_msg",
    "time_to_sec",
    "duration_from_sec",
    "duration_to_sec",
    "sphere_to_msg",
    "sphere_from_msg",
    "points_from_cloud",
    "cloud_from_points",
    "cloud_given",
    "frame_matches",
    "joint_state_to_dict",
    "joint_state_to_config",
    "config_to_joint_state",
    "trajectory_to_msg",
    "trajectory_from_msg",
    "transform_to_matrix",
    "matrix_to_transform",
    "matrix_to_pose",
    "pose_to_matrix",
]


class CloudError(ValueError):
    """A sensor_msgs/PointCloud2 that cannot be read as x/y/z points."""


class JointStateError(ValueError):
    """A sensor_msgs/JointState that does not give every needed joint a finite position."""


class TrajectoryError(ValueError):
    """Trajectory arrays or a trajectory_msgs/JointTrajectory that are inconsistent."""


class FrameMismatchError(ValueError):
    """A message stamped in another frame than the one expected."""


# ---------------------------------------------------------------------------------------------------------------
# Time


def to_time_msg(stamp=None) -> Time:
    """builtin_interfaces/Time from None (zero), a Time message, an rclpy Time (has `to_msg`) or float seconds."""
    if stamp is None:
        return Time()
    if isinstance(stamp, Time):
        return Time(sec=stamp.sec, nanosec=stamp.nanosec)
    if hasattr(stamp, "to_msg"):
        return stamp.to_msg()
    seconds = float(stamp)
    if not np.isfinite(seconds) or seconds < 0:
        raise ValueError(f"stamp must be finite and >= 0 seconds, got {stamp!r}")
    total_ns = int(round(seconds * 1e9))
    return Time(sec=total_ns // 1_000_000_000, nanosec=total_ns % 1_000_000_000)


def time_to_sec(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def duration_from_sec(seconds: float) -> Duration:
    """builtin_interfaces/Duration, rounded to the nearest nanosecond (nanosec always in [0, 1e9))."""
    total_ns = int(round(float(seconds) * 1e9))
    return Duration(sec=total_ns // 1_000_000_000, nanosec=total_ns % 1_000_000_000)


def duration_to_sec(duration: Duration) -> float:
    return duration.sec + duration.nanosec * 1e-9


def _strip_frame(frame_id: str) -> str:
    return frame_id[1:] if frame_id.startswith("/") else frame_id


def frame_matches(frame_id: str, planning_frame: str) -> bool:
    """An empty frame id means the planning frame; a leading '/' is ignored."""
    f = _strip_frame(str(frame_id))
    return f == "" or f == _strip_frame(planning_frame)


# ---------------------------------------------------------------------------------------------------------------
# TargetSphere


def sphere_to_msg(sphere: Sphere, frame_id: str = "world", stamp=None, object_ids=()) -> TargetSphere:
    """vistamp_msgs/TargetSphere with `header.frame_id = frame_id`, `header.stamp` from `stamp` (see to_time_msg)
    and the ids of the runtime objects the ball was made of."""
    center = np.asarray(sphere.center, dtype=np.float64).reshape(3)
    return TargetSphere(
        header=Header(frame_id=frame_id, stamp=to_time_msg(stamp)),
        center=Point(x=float(center[0]), y=float(center[1]), z=float(center[2])),
        radius=float(sphere.radius),
        object_ids=[str(i) for i in object_ids],
    )


def sphere_from_msg(msg: TargetSphere, expected_frame: str | None = None, allow_empty_frame: bool = True) -> Sphere:
    """The Sphere of a TargetSphere (values are not validated: the caller checks finiteness and radius > 0).

    With `expected_frame`, raises FrameMismatchError unless `msg.header.frame_id` names that frame (a leading "/" is
    ignored); an empty frame_id is taken to mean the expected frame when `allow_empty_frame`.
    """
    if expected_frame is not None:
        got = _strip_frame(msg.header.frame_id)
        if not (got == _strip_frame(expected_frame) or (got == "" and allow_empty_frame)):
            raise FrameMismatchError(
                f"target is in frame '{msg.header.frame_id}' but the planner works in frame '{expected_frame}'"
            )
    return Sphere(center=np.array([msg.center.x, msg.center.y, msg.center.z], dtype=np.float64), radius=msg.radius)


# ---------------------------------------------------------------------------------------------------------------
# PointCloud2

_DATATYPE_NAMES = {
    PointField.INT8: "INT8",
    PointField.UINT8: "UINT8",
    PointField.INT16: "INT16",
    PointField.UINT16: "UINT16",
    PointField.INT32: "INT32",
    PointField.UINT32: "UINT32",
    PointField.FLOAT32: "FLOAT32",
    PointField.FLOAT64: "FLOAT64",
}
_FLOAT_FORMATS = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}


def cloud_given(cloud: PointCloud2) -> bool:
    """True when a request carries this cloud: points, or at least fields / data (the service's "not given" value is
    the default message; an *empty* cloud that declares fields is given, and an error)."""
    return int(cloud.width) * int(cloud.height) > 0 or len(cloud.fields) > 0 or len(cloud.data) > 0


def points_from_cloud(cloud: PointCloud2) -> np.ndarray:
    """The finite x/y/z points of a PointCloud2 as an (N,3) float64 array (N may be 0).

    Reads the fields named x, y, z by offset and datatype (FLOAT32 or FLOAT64, each may differ), any point_step and
    row_step (row padding is skipped), either byte order (`is_bigendian`). Points with any non-finite coordinate
    (NaN holes of organised clouds, inf) are dropped. Raises CloudError for missing or duplicated x/y/z fields,
    non-float datatypes, fields that do not fit in point_step, and data whose size does not match the layout.
    """
    width, height = int(cloud.width), int(cloud.height)
    point_step, row_step = int(cloud.point_step), int(cloud.row_step)
    fields = {}
    for f in cloud.fields:
        if f.name in ("x", "y", "z"):
            if f.name in fields:
                raise CloudError(f"point cloud has two fields named '{f.name}'")
            fields[f.name] = f
    missing = [n for n in ("x", "y", "z") if n not in fields]
    if missing:
        present = ", ".join(f"'{f.name}'" for f in cloud.fields) or "none"
        raise CloudError(f"point cloud has no {', '.join(repr(m) for m in missing)} field (fields: {present})")
    endian = ">" if cloud.is_bigendian else "<"
    formats, offsets = [], []
    for name in ("x", "y", "z"):
        f = fields[name]
        if f.datatype not in _FLOAT_FORMATS:
            kind = _DATATYPE_NAMES.get(f.datatype, f"unknown datatype {f.datatype}")
            raise CloudError(f"point cloud field '{name}' is {kind}; only FLOAT32 and FLOAT64 are supported")
        size = 4 if f.datatype == PointField.FLOAT32 else 8
        if f.offset + size > point_step:
            raise CloudError(
                f"point cloud field '{name}' ({_DATATYPE_NAMES[f.datatype]} at offset {f.offset}) does not fit in "
                f"point_step {point_step}"
            )
        formats.append(endian + _FLOAT_FORMATS[f.datatype])
        offsets.append(int(f.offset))

    n_bytes = len(cloud.data)
    if width * height == 0:
        if n_bytes != 0:
            raise CloudError(f"point cloud has width {width} x height {height} = 0 points but {n_bytes} data bytes")
        return np.empty((0, 3), dtype=np.float64)
    if row_step < width * point_step:
        raise CloudError(
            f"point cloud row_step {row_step} is smaller than width {width} x point_step {point_step} = "
            f"{width * point_step}"
        )
    if n_bytes != row_step * height:
        raise CloudError(
            f"point cloud data has {n_bytes} bytes but row_step {row_step} x height {height} = {row_step * height}"
        )

    raw = np.frombuffer(cloud.data, dtype=np.uint8) if not isinstance(cloud.data, list) else np.asarray(
        cloud.data, dtype=np.uint8
    )
    rows = raw.reshape(height, row_step)[:, : width * point_step]
    rows = np.ascontiguousarray(rows).reshape(-1)
    dtype = np.dtype({"names": ["x", "y", "z"], "formats": formats, "offsets": offsets, "itemsize": point_step})
    structured = rows.view(dtype)
    points = np.empty((structured.shape[0], 3), dtype=np.float64)
    points[:, 0] = structured["x"]
    points[:, 1] = structured["y"]
    points[:, 2] = structured["z"]
    return points[np.isfinite(points).all(axis=1)]


def cloud_from_points(points, frame_id: str = "world", stamp=None, dtype=np.float32) -> PointCloud2:
    """An unorganised (height 1), dense PointCloud2 with x, y, z fields of `dtype` (float32 or float64),
    little-endian, point_step 12 or 24."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise CloudError(f"points must have shape (N, 3), got {pts.shape}")
    dt = np.dtype(dtype)
    if dt == np.float32:
        datatype, size = PointField.FLOAT32, 4
    elif dt == np.float64:
        datatype, size = PointField.FLOAT64, 8
    else:
        raise CloudError(f"cloud dtype must be float32 or float64, got {dt}")
    data = np.ascontiguousarray(pts.astype(dt.newbyteorder("<")))
    n = pts.shape[0]
    return PointCloud2(
        header=Header(frame_id=frame_id, stamp=to_time_msg(stamp)),
        height=1,
        width=n,
        fields=[PointField(name=name, offset=i * size, datatype=datatype, count=1) for i, name in enumerate("xyz")],
        is_bigendian=False,
        point_step=3 * size,
        row_step=3 * size * n,
        data=data.tobytes(),
        is_dense=bool(np.isfinite(pts).all()),
    )


# ---------------------------------------------------------------------------------------------------------------
# JointState


def joint_state_to_dict(msg: JointState, what: str = "JointState") -> dict[str, float]:
    """name -> position of every entry of a JointState (non-finite values included). Raises JointStateError for
    names and positions (or non-empty velocities / efforts) of different lengths and for a name given twice;
    ``what`` names the message in the error text."""
    names = list(msg.name)
    n_pos = len(msg.position)
    if len(names) != n_pos:
        raise JointStateError(f"{what} has {len(names)} names but {n_pos} positions")
    for arr in ("velocity", "effort"):
        n = len(getattr(msg, arr))
        if n not in (0, len(names)):
            raise JointStateError(f"{what} has {len(names)} names but {n} {arr} values")
    out: dict[str, float] = {}
    for name, value in zip(names, msg.position):
        name = str(name)
        if name in out:
            raise JointStateError(f"{what} names joint '{name}' twice")
        out[name] = float(value)
    return out


def joint_state_to_config(msg: JointState, joint_names: Sequence[str], prefix: str = "") -> np.ndarray:
    """The configuration (len(joint_names),) float64 in the order of `joint_names`, read BY NAME from `msg`.

    The message may list the joints in any order and carry extra joints (ignored). ROS names are
    `prefix + joint_name`. Raises JointStateError for a malformed message (``joint_state_to_dict``), missing
    joints (all named) and non-finite positions of the needed joints (all named).
    """
    values = joint_state_to_dict(msg)
    wanted = [prefix + j for j in joint_names]
    missing = [w for w in wanted if w not in values]
    if missing:
        raise JointStateError(
            f"JointState lacks joint{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
            f"(it has: {', '.join(values) or 'none'})"
        )
    q = np.array([values[w] for w in wanted], dtype=np.float64)
    bad = [f"{w}={q[k]}" for k, w in enumerate(wanted) if not np.isfinite(q[k])]
    if bad:
        raise JointStateError(f"JointState has non-finite positions: {', '.join(bad)}")
    return q


def config_to_joint_state(q, joint_names: Sequence[str], stamp=None, prefix: str = "") -> JointState:
    """sensor_msgs/JointState with names `prefix + joint_names` and positions `q` (no velocities/efforts)."""
    q = np.asarray(q, dtype=np.float64).reshape(-1)
    if q.shape[0] != len(joint_names):
        raise JointStateError(f"configuration has {q.shape[0]} values for {len(joint_names)} joint names")
    return JointState(
        header=Header(stamp=to_time_msg(stamp)),
        name=[prefix + j for j in joint_names],
        position=[float(v) for v in q],
    )


# ---------------------------------------------------------------------------------------------------------------
# JointTrajectory


def _select(joint_names: Sequence[str], select_names: Iterable[str] | None) -> list[int]:
    if select_names is None:
        return list(range(len(joint_names)))
    position = {n: i for i, n in enumerate(joint_names)}
    select_names = list(select_names)
    missing = [n for n in select_names if n not in position]
    if missing:
        raise TrajectoryError(f"select_names {missing} are not among the joint names {list(joint_names)}")
    return [position[n] for n in select_names]


def trajectory_to_msg(
    times,
    positions,
    joint_names: Sequence[str],
    select_names: Iterable[str] | None = None,
    prefix: str = "",
    velocities=None,
    stamp=None,
    accelerations=None,
) -> JointTrajectory:
    """trajectory_msgs/JointTrajectory of K waypoints.

    `times` (K,) seconds from the start (finite, >= 0, non-decreasing), `positions` (K, dof) in the order of
    `joint_names`, optional `velocities` and `accelerations` (K, dof; accelerations only with velocities). `select_names` keeps only those joints, in that order (e.g. the
    six UR arm joints for the driver, dropping a mobile base); ROS names are `prefix + name`. Header stamp zero
    (= start now, for joint_trajectory_controller) unless `stamp` is given.
    """
    t = np.asarray(times, dtype=np.float64).reshape(-1)
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 2 or p.shape != (t.shape[0], len(joint_names)):
        raise TrajectoryError(
            f"positions must have shape (K, dof) = ({t.shape[0]}, {len(joint_names)}) for {t.shape[0]} times and "
            f"{len(joint_names)} joint names, got {p.shape}"
        )
    if not np.isfinite(t).all() or (t.size and t[0] < 0) or (np.diff(t) < 0).any():
        raise TrajectoryError(f"times must be finite, >= 0 and non-decreasing, got {t.tolist()}")
    if not np.isfinite(p).all():
        raise TrajectoryError("positions contain non-finite values")
    v = None
    if velocities is not None:
        v = np.asarray(velocities, dtype=np.float64)
        if v.shape != p.shape:
            raise TrajectoryError(f"velocities must have the shape of positions {p.shape}, got {v.shape}")
        if not np.isfinite(v).all():
            raise TrajectoryError("velocities contain non-finite values")
    a = None
    if accelerations is not None:
        if v is None:
            raise TrajectoryError("accelerations need velocities too (joint_trajectory_controller ignores them alone)")
        a = np.asarray(accelerations, dtype=np.float64)
        if a.shape != p.shape or not np.isfinite(a).all():
            raise TrajectoryError(f"accelerations must be finite with the shape of positions {p.shape}, got {a.shape}")
    cols = _select(joint_names, select_names)
    msg = JointTrajectory(header=Header(stamp=to_time_msg(stamp)), joint_names=[prefix + joint_names[c] for c in cols])
    points = []
    for k in range(t.shape[0]):
        point = JointTrajectoryPoint(positions=[float(x) for x in p[k, cols]], time_from_start=duration_from_sec(t[k]))
        if v is not None:
            point.velocities = [float(x) for x in v[k, cols]]
        if a is not None:
            point.accelerations = [float(x) for x in a[k, cols]]
        points.append(point)
    msg.points = points
    return msg


def trajectory_from_msg(
    msg: JointTrajectory, joint_names: Sequence[str] | None = None, prefix: str = ""
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """(times (K,), positions (K, n), names) of a JointTrajectory.

    Without `joint_names`, the message's own joint order (with `prefix` stripped) is returned. With `joint_names`,
    columns are reordered BY NAME into that order; TrajectoryError names missing joints. Also raises TrajectoryError
    for waypoints whose position count differs from the joint count.
    """
    ros_names = list(msg.joint_names)
    if prefix:
        bad = [n for n in ros_names if not n.startswith(prefix)]
        if bad:
            raise TrajectoryError(f"trajectory joints {bad} lack the prefix '{prefix}'")
    names = [n[len(prefix):] for n in ros_names]
    if len(set(names)) != len(names):
        raise TrajectoryError(f"trajectory names a joint twice: {ros_names}")
    k = len(msg.points)
    times = np.empty(k, dtype=np.float64)
    positions = np.empty((k, len(names)), dtype=np.float64)
    for i, point in enumerate(msg.points):
        if len(point.positions) != len(names):
            raise TrajectoryError(
                f"trajectory point {i} has {len(point.positions)} positions for {len(names)} joints"
            )
        times[i] = duration_to_sec(point.time_from_start)
        positions[i] = point.positions
    if joint_names is None:
        return times, positions, tuple(names)
    index = {n: i for i, n in enumerate(names)}
    missing = [j for j in joint_names if j not in index]
    if missing:
        raise TrajectoryError(f"trajectory lacks joints {missing} (it has {names})")
    return times, positions[:, [index[j] for j in joint_names]], tuple(joint_names)


# ---------------------------------------------------------------------------------------------------------------
# Transform


def transform_to_matrix(msg: Transform) -> np.ndarray:
    """The 4x4 homogeneous matrix of a geometry_msgs/Transform (the quaternion is normalised). ValueError for a
    non-finite transform or a zero quaternion."""
    from pytransform3d.rotations import matrix_from_quaternion

    t = np.array([msg.translation.x, msg.translation.y, msg.translation.z], dtype=np.float64)
    q = np.array([msg.rotation.w, msg.rotation.x, msg.rotation.y, msg.rotation.z], dtype=np.float64)
    norm = float(np.linalg.norm(q))
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q)) and norm > 1e-9):
        raise ValueError(f"transform is not finite or has a zero quaternion: t {t.tolist()}, q (w, x, y, z) "
                         f"{q.tolist()}")
    m = np.eye(4)
    m[:3, :3] = matrix_from_quaternion(q / norm)
    m[:3, 3] = t
    return m


def _translation_and_quaternion(matrix) -> tuple[list[float], Quaternion]:
    """The translation and the unit quaternion (w >= 0) of a 4x4 rigid transform."""
    from pytransform3d.rotations import quaternion_from_matrix

    m = np.asarray(matrix, dtype=np.float64).reshape(4, 4)
    q = quaternion_from_matrix(m[:3, :3])
    if q[0] < 0:
        q = -q
    return [float(v) for v in m[:3, 3]], Quaternion(w=float(q[0]), x=float(q[1]), y=float(q[2]), z=float(q[3]))


def matrix_to_transform(matrix) -> Transform:
    """geometry_msgs/Transform of a 4x4 rigid transform (quaternion with w >= 0)."""
    (x, y, z), q = _translation_and_quaternion(matrix)
    return Transform(translation=Vector3(x=x, y=y, z=z), rotation=q)


def matrix_to_pose(matrix) -> Pose:
    """geometry_msgs/Pose of a 4x4 rigid transform (quaternion with w >= 0)."""
    (x, y, z), q = _translation_and_quaternion(matrix)
    return Pose(position=Point(x=x, y=y, z=z), orientation=q)


def pose_to_matrix(pose: Pose) -> np.ndarray:
    """4x4 matrix of a geometry_msgs/Pose; an all-zero quaternion (an unset Pose()) counts as the identity, as in
    MoveIt. ValueError for non-finite values."""
    from pytransform3d.rotations import matrix_from_quaternion

    t = np.array([pose.position.x, pose.position.y, pose.position.z], dtype=np.float64)
    q = np.array([pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z], dtype=np.float64)
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise ValueError(f"pose is not finite: position {t.tolist()}, orientation (w, x, y, z) {q.tolist()}")
    norm = float(np.linalg.norm(q))
    m = np.eye(4)
    if norm > 1e-9:
        m[:3, :3] = matrix_from_quaternion(q / norm)
    m[:3, 3] = t
    return m
