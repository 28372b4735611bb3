"""Collision object messages <-> scene.objects values (ros/collision_objects.py), detected objects as padded boxes
and the changes perception sends for them (ros/detected_obstacles.py), and the scene markers. Pure: no node."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from scipy.spatial.transform import Rotation
from shape_msgs.msg import SolidPrimitive
from visualization_msgs.msg import Marker
from vistamp_msgs.msg import CollisionObject as CollisionObjectMsg

from vistamp_ros.ros.collision_objects import ObjectError, change_from_msg, object_to_msg, pose_to_matrix
from vistamp_ros.ros.detected_obstacles import ObstacleTracker, padded_box
from vistamp_ros.ros.perception import box_corners
from vistamp_ros.scene.objects import ADD, APPEND, MOVE, REMOVE, CollisionObject, Shape, apply_change, same_object


def _pose(rng):
    m = np.eye(4)
    m[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
    m[:3, 3] = rng.normal(size=3)
    return m


def _wire(msg):
    return deserialize_message(serialize_message(msg), type(msg))


def _thing(rng) -> CollisionObject:
    v = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]], dtype=float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return CollisionObject("thing", (Shape("box", (0.1, 0.2, 0.3), _pose(rng)), Shape("sphere", (0.05,), _pose(rng)),
                                     Shape("cylinder", (0.3, 0.04), _pose(rng)), Shape("mesh", (), _pose(rng), v, f)),
                           _pose(rng))


def test_every_shape_kind_round_trips_through_the_wire():
    rng = np.random.default_rng(1)
    obj = _thing(rng)
    msg = _wire(object_to_msg(obj, CollisionObjectMsg, "world"))
    assert msg.operation == CollisionObjectMsg.ADD and msg.header.frame_id == "world"
    change = change_from_msg(msg)
    assert change.operation == ADD and change.id == "thing"
    back = apply_change({}, change)["thing"]
    assert same_object(back, obj)
    # in another frame: the object's pose is carried into the planning frame, the shapes stay relative to it
    to_planning = _pose(rng)
    moved = apply_change({}, change_from_msg(msg, to_planning))["thing"]
    np.testing.assert_allclose(moved.pose, to_planning @ obj.pose, atol=1e-9)
    probe = obj.placed_shapes()[1][1][:3, 3]  # the sphere's centre
    assert moved.contains((to_planning[:3, :3] @ probe + to_planning[:3, 3])[None])[0]


def test_operations_and_an_unset_orientation():
    msg = CollisionObjectMsg(id="crate")
    msg.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.1, 0.1, 0.1])]
    msg.primitive_poses = [msg.pose]  # all-zero quaternions, as `ros2 topic pub` leaves them: the identity
    msg.pose.position.x = 0.5
    change = change_from_msg(msg)
    np.testing.assert_allclose(change.pose[:3, :3], np.eye(3))
    msg.operation = CollisionObjectMsg.MOVE
    with pytest.raises(ObjectError, match="MOVE of object 'crate' must leave the geometry arrays empty"):
        change_from_msg(msg)
    msg.primitives, msg.primitive_poses = [], []
    assert change_from_msg(msg).operation == MOVE
    msg.operation = CollisionObjectMsg.REMOVE
    assert change_from_msg(msg).operation == REMOVE
    msg.operation = CollisionObjectMsg.APPEND
    with pytest.raises(ObjectError, match="APPEND of object 'crate' has no primitives and no meshes"):
        change_from_msg(msg)
    assert APPEND == 2


@pytest.mark.parametrize("edit, match", [
    (lambda m: m.primitive_poses.pop(), "1 primitives but 0 primitive_poses"),
    (lambda m: setattr(m.primitives[0], "type", SolidPrimitive.CONE), "CONE is not supported"),
    (lambda m: setattr(m.primitives[0], "dimensions", [0.1, 0.1]), "needs 3 finite dimensions"),
    (lambda m: setattr(m.primitives[0], "dimensions", [0.1, 0.0, 0.1]), "dimensions > 0"),
    (lambda m: setattr(m.pose.position, "x", float("nan")), "pose is not finite"),
    (lambda m: setattr(m, "id", ""), "needs a non-empty object id"),
    (lambda m: setattr(m, "operation", bytes([9])), "operation 9"),
])
def test_malformed_objects_are_refused_naming_the_problem(edit, match):
    msg = CollisionObjectMsg(id="crate")
    msg.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.1, 0.1, 0.1])]
    msg.primitive_poses = [msg.pose]
    edit(msg)
    with pytest.raises(ObjectError, match=match):
        change_from_msg(msg)


def test_a_moveit_like_message_with_planes_is_refused():
    msg = SimpleNamespace(id="floor", operation=bytes([ADD]), pose=CollisionObjectMsg().pose, primitives=[],
                          primitive_poses=[], meshes=[], mesh_poses=[], planes=[object()])
    with pytest.raises(ObjectError, match="planes .* are not supported"):
        change_from_msg(msg)


def test_padded_box_holds_every_corner_of_a_turned_box():
    rng = np.random.default_rng(2)
    for _ in range(50):
        half = rng.uniform(0.01, 0.3, size=3)
        rot = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        centre = rng.normal(size=3)
        corners = box_corners(np.zeros(3), half) @ rot.T + centre
        size, pose = padded_box(rng.permutation(corners), 0.03)
        np.testing.assert_allclose(np.sort(size), np.sort(2 * half + 0.06), atol=1e-9)  # the box itself, padded
        obj = CollisionObject("b", (Shape("box", tuple(size)),), pose)
        assert obj.contains(corners).all()
        faces = np.concatenate([rot.T * (half + 0.029)[:, None], -rot.T * (half + 0.029)[:, None]])
        assert obj.contains(centre + faces).all()  # 3 cm of padding on every side, no more
        assert not obj.contains(centre + faces * ((half + 0.031) / (half + 0.029))[[0, 1, 2, 0, 1, 2], None]).any()
    flat = box_corners(np.zeros(3), np.array([0.1, 0.1, 0.0]))  # a degenerate box: axis-aligned, still padded
    size, pose = padded_box(flat, 0.02)
    np.testing.assert_allclose(size, [0.24, 0.24, 0.04])


def test_tracker_adds_once_updates_on_movement_and_removes_ended_or_unseen_tracks():
    tracker = ObstacleTracker(padding=0.03, hold_time=1.0, update_distance=0.02, prefix="d/")
    mug = box_corners(np.array([0.5, 0.0, 0.8]), np.array([0.04, 0.04, 0.05]))
    s = 1_000_000_000
    first = tracker.update({"d/mug_1": mug}, 0)
    assert [(c.operation, c.id) for c in first] == [(ADD, "d/mug_1")]
    assert tracker.update({"d/mug_1": mug + 0.005}, s // 10) == []  # jitter below update_distance
    moved = tracker.update({"d/mug_1": mug + np.array([0.05, 0.0, 0.0])}, s // 5)
    assert [c.operation for c in moved] == [ADD] and np.allclose(moved[0].pose[0, 3], 0.55)
    bottle = box_corners(np.array([0.2, 0.3, 0.8]), np.array([0.03, 0.03, 0.1]))
    assert [c.id for c in tracker.update({"d/bottle_2": bottle}, s // 2)] == ["d/bottle_2"]
    # the mug unseen for longer than hold_time: removed; the bottle's track ends: removed
    assert [(c.operation, c.id) for c in tracker.update({"d/bottle_2": bottle}, 2 * s)] == [(REMOVE, "d/mug_1")]
    assert [(c.operation, c.id) for c in tracker.update({}, 2 * s, ended={"d/bottle_2"})] == [(REMOVE, "d/bottle_2")]
    assert tracker.current() == []


def test_scene_markers_draw_the_scene_and_each_object_shape():
    from vistamp_ros.ros.markers import OBJECTS_NAMESPACE, SCENE_NAMESPACE, scene_markers
    from vistamp_ros.scene.loader import load_scene

    scene = load_scene("ur5_cell")
    obj = _thing(np.random.default_rng(4))
    markers = scene_markers(scene, {"thing": obj}, "world").markers
    assert markers[0].action == Marker.DELETEALL
    static = [m for m in markers if m.ns == SCENE_NAMESPACE]
    assert len(static) == len(scene.boxes) + len(scene.spheres) + len(scene.meshes)
    mine = [m for m in markers if m.ns == OBJECTS_NAMESPACE]
    assert [m.type for m in mine] == [Marker.CUBE, Marker.SPHERE, Marker.CYLINDER, Marker.TRIANGLE_LIST]
    assert len({(m.ns, m.id) for m in markers[1:]}) == len(markers) - 1
    cube = mine[0]
    np.testing.assert_allclose(pose_to_matrix(cube.pose), obj.placed_shapes()[0][1], atol=1e-9)
    assert (cube.scale.x, cube.scale.y, cube.scale.z) == pytest.approx((0.1, 0.2, 0.3))
    assert len(mine[3].points) == 3 * len(obj.shapes[3].faces)
