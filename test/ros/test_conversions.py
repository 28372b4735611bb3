"""Round trips and error cases of vistamp_ros.ros.conversions (pure functions, no node)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Duration, Time
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState, PointCloud2, PointField
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.ros import conversions as conv

UR = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
MOBILE = ("base_x", "base_y", "base_yaw", *UR)


def wire(msg):
    """The message after a trip through CDR, as it arrives in another process."""
    return deserialize_message(serialize_message(msg), type(msg))


# ----------------------------------------------------------------------------------------------------------- time

@pytest.mark.parametrize("seconds", [0.0, 1e-9, 0.5, 1.999999999, 12.25, 86400.0 + 0.123456789])
def test_duration_round_trip(seconds):
    d = conv.duration_from_sec(seconds)
    assert 0 <= d.nanosec < 1_000_000_000
    assert conv.duration_to_sec(d) == pytest.approx(seconds, abs=1e-9)


def test_to_time_msg_variants():
    assert conv.to_time_msg(None) == Time()
    assert conv.to_time_msg(Time(sec=3, nanosec=4)) == Time(sec=3, nanosec=4)
    assert conv.to_time_msg(2.5) == Time(sec=2, nanosec=500_000_000)
    with pytest.raises(ValueError, match="stamp"):
        conv.to_time_msg(float("nan"))
    from rclpy.time import Time as RclpyTime

    assert conv.to_time_msg(RclpyTime(seconds=7, nanoseconds=8)) == Time(sec=7, nanosec=8)


# --------------------------------------------------------------------------------------------------------- sphere

def test_sphere_round_trip_with_frame_and_stamp():
    s = Sphere([1.0, -0.5, 0.625], 0.1)
    msg = wire(conv.sphere_to_msg(s, frame_id="world", stamp=Time(sec=10, nanosec=20)))
    assert msg.header.frame_id == "world"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (10, 20)
    back = conv.sphere_from_msg(msg, expected_frame="world")
    assert back.center.dtype == np.float64
    np.testing.assert_array_equal(back.center, s.center)
    assert back.radius == s.radius


def test_sphere_frame_checks():
    msg = conv.sphere_to_msg(Sphere([0, 0, 0], 1.0), frame_id="camera")
    with pytest.raises(conv.FrameMismatchError, match="'camera'.*'world'"):
        conv.sphere_from_msg(msg, expected_frame="world")
    assert conv.sphere_from_msg(msg).radius == 1.0  # no expectation: no check
    msg.header.frame_id = "/world"
    assert conv.sphere_from_msg(msg, expected_frame="world").radius == 1.0
    msg.header.frame_id = ""
    assert conv.sphere_from_msg(msg, expected_frame="world").radius == 1.0
    with pytest.raises(conv.FrameMismatchError):
        conv.sphere_from_msg(msg, expected_frame="world", allow_empty_frame=False)


# ---------------------------------------------------------------------------------------------------------- cloud

@pytest.fixture
def points():
    return np.random.default_rng(1).uniform(-2.0, 2.0, size=(500, 3))


def test_cloud_round_trip_float64_exact(points):
    cloud = wire(conv.cloud_from_points(points, frame_id="world", stamp=1.5, dtype=np.float64))
    assert [f.datatype for f in cloud.fields] == [PointField.FLOAT64] * 3
    assert cloud.point_step == 24 and cloud.width == 500 and cloud.height == 1
    assert cloud.header.frame_id == "world" and cloud.header.stamp.sec == 1
    back = conv.points_from_cloud(cloud)
    assert back.dtype == np.float64 and back.shape == (500, 3)
    np.testing.assert_array_equal(back, points)


def test_cloud_round_trip_float32(points):
    cloud = conv.cloud_from_points(points)
    assert cloud.point_step == 12 and [f.name for f in cloud.fields] == ["x", "y", "z"]
    back = conv.points_from_cloud(wire(cloud))
    np.testing.assert_array_equal(back, points.astype(np.float32).astype(np.float64))


def _custom_cloud(points, *, big_endian=False, formats=("f4", "f4", "f4"), offsets=(0, 4, 8), point_step=32,
                  width=None, height=1, row_pad=0, extra_fields=()):
    """A cloud with an arbitrary layout, built byte by byte independently of cloud_from_points."""
    n = points.shape[0]
    width = n // height if width is None else width
    e = ">" if big_endian else "<"
    dt = np.dtype({"names": ["x", "y", "z"], "formats": [e + f for f in formats], "offsets": list(offsets),
                   "itemsize": point_step})
    rec = np.zeros(n, dtype=dt)
    rec["x"], rec["y"], rec["z"] = points[:, 0], points[:, 1], points[:, 2]
    rows = rec.tobytes()
    row_bytes = width * point_step
    data = b"".join(rows[r * row_bytes:(r + 1) * row_bytes] + b"\xab" * row_pad for r in range(height))
    code = {"f4": PointField.FLOAT32, "f8": PointField.FLOAT64}
    fields = [PointField(name=name, offset=o, datatype=code[f], count=1) for name, f, o in zip("xyz", formats, offsets)]
    fields = list(extra_fields) + fields[::-1]  # field order must not matter
    return PointCloud2(height=height, width=width, fields=fields, is_bigendian=big_endian, point_step=point_step,
                       row_step=row_bytes + row_pad, data=data, is_dense=False)


@pytest.mark.parametrize("big_endian", [False, True])
def test_cloud_mixed_types_offsets_padding_endianness(points, big_endian):
    pts = points[:240]
    cloud = _custom_cloud(pts, big_endian=big_endian, formats=("f8", "f4", "f8"), offsets=(16, 4, 24),
                          point_step=40, height=12, row_pad=6,
                          extra_fields=[PointField(name="rgb", offset=0, datatype=PointField.FLOAT32, count=1)])
    back = conv.points_from_cloud(wire(cloud))
    expected = pts.copy()
    expected[:, 1] = expected[:, 1].astype(np.float32)
    np.testing.assert_array_equal(back, expected)


def test_cloud_drops_non_finite_points(points):
    pts = points[:10].copy()
    pts[2, 0] = np.nan
    pts[5, 2] = np.inf
    pts[7] = np.nan  # an organised cloud's hole
    back = conv.points_from_cloud(conv.cloud_from_points(pts, dtype=np.float64))
    np.testing.assert_array_equal(back, np.delete(pts, [2, 5, 7], axis=0))
    all_nan = conv.points_from_cloud(conv.cloud_from_points(np.full((4, 3), np.nan)))
    assert all_nan.shape == (0, 3)


def test_empty_cloud():
    empty = PointCloud2()
    assert not conv.cloud_given(empty)  # the request's default: no cloud
    with pytest.raises(conv.CloudError, match="no 'x', 'y', 'z' field"):
        conv.points_from_cloud(empty)  # a default message has no fields at all
    c = conv.cloud_from_points(np.empty((0, 3)))
    assert conv.cloud_given(c)  # fields but no points: given, and an error for the parser
    assert conv.points_from_cloud(c).shape == (0, 3)
    assert conv.cloud_given(conv.cloud_from_points(np.zeros((1, 3))))


def test_cloud_missing_field(points):
    cloud = conv.cloud_from_points(points)
    cloud.fields = [f for f in cloud.fields if f.name != "y"]
    with pytest.raises(conv.CloudError, match=r"no 'y' field \(fields: 'x', 'z'\)"):
        conv.points_from_cloud(cloud)


def test_cloud_wrong_datatype(points):
    cloud = conv.cloud_from_points(points)
    cloud.fields[2].datatype = PointField.UINT16
    with pytest.raises(conv.CloudError, match="field 'z' is UINT16; only FLOAT32 and FLOAT64"):
        conv.points_from_cloud(cloud)


def test_cloud_inconsistent_sizes(points):
    cloud = conv.cloud_from_points(points)
    cloud.data = bytes(cloud.data)[:-3]
    with pytest.raises(conv.CloudError, match=r"data has 5997 bytes but row_step 6000 x height 1 = 6000"):
        conv.points_from_cloud(cloud)

    cloud = conv.cloud_from_points(points)
    cloud.row_step = 11
    with pytest.raises(conv.CloudError, match="row_step 11 is smaller than width 500 x point_step 12"):
        conv.points_from_cloud(cloud)

    cloud = conv.cloud_from_points(points, dtype=np.float64)
    cloud.point_step = 20  # z (FLOAT64 at 16) sticks out
    cloud.row_step = 20 * 500
    with pytest.raises(conv.CloudError, match="field 'z' .* does not fit in point_step 20"):
        conv.points_from_cloud(cloud)

    cloud = conv.cloud_from_points(points)
    cloud.fields = list(cloud.fields) + [PointField(name="x", offset=0, datatype=PointField.FLOAT32, count=1)]
    with pytest.raises(conv.CloudError, match="two fields named 'x'"):
        conv.points_from_cloud(cloud)

    cloud = conv.cloud_from_points(np.empty((0, 3)))
    cloud.data = b"\x00" * 12
    with pytest.raises(conv.CloudError, match="0 points but 12 data bytes"):
        conv.points_from_cloud(cloud)


def test_cloud_errors_are_value_errors():
    assert issubclass(conv.CloudError, ValueError)
    assert issubclass(conv.JointStateError, ValueError)
    assert issubclass(conv.TrajectoryError, ValueError)
    with pytest.raises(conv.CloudError, match=r"shape \(N, 3\)"):
        conv.cloud_from_points(np.zeros((4, 2)))
    with pytest.raises(conv.CloudError, match="float32 or float64"):
        conv.cloud_from_points(np.zeros((4, 3)), dtype=np.int32)


# ---------------------------------------------------------------------------------------------------- joint state

def test_joint_state_round_trip():
    q = np.array([0.5, -1.0, 0.25, 0.1, -0.2, 0.3, 1.5, -0.75, 3.0])
    msg = wire(conv.config_to_joint_state(q, MOBILE, stamp=Time(sec=5)))
    assert list(msg.name) == list(MOBILE) and msg.header.stamp.sec == 5
    np.testing.assert_array_equal(conv.joint_state_to_config(msg, MOBILE), q)


def test_joint_state_by_name_shuffled_with_extra_joints():
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, size=6)
    order = rng.permutation(6)
    names = [UR[i] for i in order] + ["gripper_joint", "camera_tilt"]
    positions = [q[i] for i in order] + [np.nan, 9.0]  # extra joints are ignored, even non-finite ones
    msg = wire(JointState(name=names, position=positions))
    got = conv.joint_state_to_config(msg, UR)
    np.testing.assert_array_equal(got, q)
    # a subset in any requested order
    np.testing.assert_array_equal(conv.joint_state_to_config(msg, UR[::-1]), q[::-1])


def test_joint_state_prefix():
    msg = conv.config_to_joint_state(np.arange(6.0), UR, prefix="ur_")
    assert msg.name[0] == "ur_shoulder_pan_joint"
    np.testing.assert_array_equal(conv.joint_state_to_config(msg, UR, prefix="ur_"), np.arange(6.0))
    with pytest.raises(conv.JointStateError, match="lacks joints shoulder_pan_joint"):
        conv.joint_state_to_config(msg, UR)


def test_joint_state_errors():
    with pytest.raises(conv.JointStateError, match="lacks joints base_x, base_y, base_yaw"):
        conv.joint_state_to_config(conv.config_to_joint_state(np.zeros(6), UR), MOBILE)
    with pytest.raises(conv.JointStateError, match="lacks joint wrist_3_joint \\(it has"):
        conv.joint_state_to_config(JointState(name=list(UR[:5]), position=[0.0] * 5), UR)
    with pytest.raises(conv.JointStateError, match="has 6 names but 5 positions"):
        conv.joint_state_to_config(JointState(name=list(UR), position=[0.0] * 5), UR)
    with pytest.raises(conv.JointStateError, match="non-finite positions: elbow_joint=nan, wrist_2_joint=inf"):
        conv.joint_state_to_config(JointState(name=list(UR), position=[0, 0, math.nan, 0, math.inf, 0]), UR)
    with pytest.raises(conv.JointStateError, match="names joint 'elbow_joint' twice"):
        conv.joint_state_to_config(JointState(name=[*UR, "elbow_joint"], position=[0.0] * 7), UR)
    with pytest.raises(conv.JointStateError, match="lacks joints"):
        conv.joint_state_to_config(JointState(), UR)
    with pytest.raises(conv.JointStateError, match="3 values for 6 joint names"):
        conv.config_to_joint_state(np.zeros(3), UR)


# ----------------------------------------------------------------------------------------------------- trajectory

def test_trajectory_round_trip():
    rng = np.random.default_rng(4)
    times = np.array([0.0, 0.4, 1.0, 2.123456789])
    positions = rng.uniform(-3, 3, size=(4, 9))
    velocities = rng.uniform(-1, 1, size=(4, 9))
    msg = wire(conv.trajectory_to_msg(times, positions, MOBILE, velocities=velocities))
    assert list(msg.joint_names) == list(MOBILE)
    assert msg.header.stamp == Time()  # zero stamp: start now
    assert msg.points[3].time_from_start == Duration(sec=2, nanosec=123456789)
    np.testing.assert_array_equal(np.array([p.velocities for p in msg.points]), velocities)
    t, p, names = conv.trajectory_from_msg(msg)
    np.testing.assert_allclose(t, times, atol=1e-9, rtol=0)
    np.testing.assert_array_equal(p, positions)
    assert names == MOBILE


def test_trajectory_select_and_prefix_and_reorder():
    times = np.array([0.0, 1.0, 2.0])
    positions = np.arange(27.0).reshape(3, 9)
    msg = wire(conv.trajectory_to_msg(times, positions, MOBILE, select_names=UR, prefix="ur_"))
    assert list(msg.joint_names) == ["ur_" + n for n in UR]
    assert list(msg.points[1].positions) == list(positions[1, 3:])
    t, p, names = conv.trajectory_from_msg(msg, joint_names=UR[::-1], prefix="ur_")
    assert names == UR[::-1]
    np.testing.assert_array_equal(p, positions[:, 3:][:, ::-1])
    # a shuffled message maps back by name
    shuffled = JointTrajectory(joint_names=["elbow_joint", "shoulder_pan_joint"],
                               points=[JointTrajectoryPoint(positions=[2.0, 1.0])])
    _, p, _ = conv.trajectory_from_msg(shuffled, joint_names=["shoulder_pan_joint", "elbow_joint"])
    assert p.tolist() == [[1.0, 2.0]]


def test_trajectory_errors():
    with pytest.raises(conv.TrajectoryError, match=r"shape \(K, dof\) = \(2, 6\)"):
        conv.trajectory_to_msg([0.0, 1.0], np.zeros((2, 5)), UR)
    with pytest.raises(conv.TrajectoryError, match="non-decreasing"):
        conv.trajectory_to_msg([0.0, 2.0, 1.0], np.zeros((3, 6)), UR)
    with pytest.raises(conv.TrajectoryError, match=">= 0"):
        conv.trajectory_to_msg([-1.0], np.zeros((1, 6)), UR)
    with pytest.raises(conv.TrajectoryError, match="non-finite"):
        conv.trajectory_to_msg([0.0], np.full((1, 6), np.nan), UR)
    with pytest.raises(conv.TrajectoryError, match=r"select_names \['gripper'\]"):
        conv.trajectory_to_msg([0.0], np.zeros((1, 6)), UR, select_names=["gripper"])
    with pytest.raises(conv.TrajectoryError, match="velocities must have the shape"):
        conv.trajectory_to_msg([0.0], np.zeros((1, 6)), UR, velocities=np.zeros((1, 5)))
    bad = JointTrajectory(joint_names=list(UR), points=[JointTrajectoryPoint(positions=[0.0] * 5)])
    with pytest.raises(conv.TrajectoryError, match="point 0 has 5 positions for 6 joints"):
        conv.trajectory_from_msg(bad)
    ok = conv.trajectory_to_msg([0.0], np.zeros((1, 6)), UR)
    with pytest.raises(conv.TrajectoryError, match="lacks joints \\['base_x'"):
        conv.trajectory_from_msg(ok, joint_names=MOBILE)
    with pytest.raises(conv.TrajectoryError, match="lack the prefix 'ur_'"):
        conv.trajectory_from_msg(ok, prefix="ur_")


def test_transform_round_trip_and_bad_transforms():
    from geometry_msgs.msg import Transform
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(5)
    for _ in range(50):
        m = np.eye(4)
        m[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        m[:3, 3] = rng.normal(size=3)
        msg = conv.matrix_to_transform(m)
        assert msg.rotation.w >= 0.0
        np.testing.assert_allclose(conv.transform_to_matrix(msg), m, atol=1e-12)
    scaled = conv.matrix_to_transform(np.eye(4))
    scaled.rotation.w = 2.0  # a non-unit quaternion is normalised
    np.testing.assert_allclose(conv.transform_to_matrix(scaled), np.eye(4), atol=1e-12)
    zero = Transform()
    zero.rotation.w = 0.0
    with pytest.raises(ValueError, match="zero quaternion"):
        conv.transform_to_matrix(zero)
    bad = conv.matrix_to_transform(np.eye(4))
    bad.translation.x = float("nan")
    with pytest.raises(ValueError, match="not finite"):
        conv.transform_to_matrix(bad)
