"""Runtime obstacles in a running planner_node (ur5_cell) over DDS: the apply / get services and the
/collision_object topic, scene markers, objects in a camera frame, and detected objects from a perception_node
process. Every plan made after a change is checked here against the exact meshes with the objects in the scene."""

from __future__ import annotations

import numpy as np
import pytest

from ros import helpers as H
from ros.test_perception import make_msg, make_object
from ros.test_perception_node import NodeProcess

pytestmark = pytest.mark.ros

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
TABLE_TARGET = (0.55, 0.0, 0.85)
APPLY, GET = "/vistamp/apply_collision_objects", "/vistamp/get_collision_objects"


@pytest.fixture(scope="module")
def models():
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    return load_robot("ur5_fixed"), load_scene("ur5_cell")


@pytest.fixture(scope="module")
def planner(ros, tmp_path_factory):
    from tf2_msgs.msg import TFMessage
    from vistamp_msgs.msg import CollisionObject
    from vistamp_msgs.srv import ApplyCollisionObjects, GetCollisionObjects
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from visualization_msgs.msg import MarkerArray

    d = tmp_path_factory.mktemp("planner_objects")
    params = {"scene": "ur5_cell", "robot": "ur5_fixed", "cache_dir": str(d / "cache"), "autosave_period": 0.0}
    proc, peer = H.start_and_connect(ros, d / "planner.log", params, "test_planner_objects")
    peer.apply = peer.node.create_client(ApplyCollisionObjects, APPLY)
    peer.get = peer.node.create_client(GetCollisionObjects, GET)
    peer.topic = peer.publisher(CollisionObject, "/collision_object")
    peer.tf_static = peer.node.create_publisher(TFMessage, "/tf_static", QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    peer.markers = peer.collector(MarkerArray, "/vistamp/scene_markers", latched=True)
    assert peer.apply.wait_for_service(timeout_sec=H.DISCOVERY) and peer.get.wait_for_service(timeout_sec=H.DISCOVERY)
    try:
        yield proc, peer, d
    finally:
        peer.close()
        assert proc.terminate() == 0, proc.output()


def _apply(peer, *msgs):
    from vistamp_msgs.srv import ApplyCollisionObjects

    return peer.call(ApplyCollisionObjects.Request(objects=list(msgs)), client=peer.apply)


def _objects(peer) -> dict:
    """The planner's runtime objects, as core values in the planning frame."""
    from vistamp_msgs.srv import GetCollisionObjects

    from vistamp_ros.ros.collision_objects import change_from_msg
    from vistamp_ros.scene.objects import apply_change

    out = {}
    for msg in peer.call(GetCollisionObjects.Request(), client=peer.get).objects:
        assert msg.header.frame_id == "world"
        out = apply_change(out, change_from_msg(msg))
    return out


def _plan(peer, seed=1, center=TABLE_TARGET, radius=0.1, **kw):
    return peer.call(H.make_request(center=center, radius=radius, start=HOME, names=H.UR, planner="fov_prm",
                                    seed=seed, time_limit=30.0, **kw), timeout=90.0)


def _path(resp, robot):
    from vistamp_ros.ros import conversions as conv

    return conv.trajectory_from_msg(resp.trajectory, joint_names=tuple(robot.joint_names))[1]


def _checker(models, objects):
    from vistamp_ros.collision.exact import ExactChecker
    from vistamp_ros.scene.objects import with_objects

    robot, scene = models
    return ExactChecker(robot, with_objects(scene, objects))


def _box_across(models, path, size: float, padding: float = 0.0):
    """The centre of a cube (size + 2 padding) around a wrist where ``path`` passes, clear of its ends (the
    robot's link frames from FK, the exact meshes decide)."""
    from vistamp_ros.robot.kinematics import link_poses
    from vistamp_ros.scene.objects import box_object

    robot, _scene = models
    for seg in np.argsort(-np.linalg.norm(np.diff(path, axis=0), axis=1)):
        for t in (0.5, 0.35, 0.65):
            q = path[seg] + t * (path[seg + 1] - path[seg])
            for link in (-2, -3, 4):
                centre = link_poses(robot, q)[link, :3, 3]
                exact = _checker(models, {"c": box_object("c", (size + 2 * padding,) * 3, centre)})
                if exact.state_valid(path[0]) and exact.state_valid(path[-1]) and not exact.state_valid(q):
                    return centre
    pytest.fail("no place on the path for a box that clears its ends")


def _crate_msg(oid, centre, size, frame="world", operation=0):
    from vistamp_msgs.msg import CollisionObject

    from vistamp_ros.ros.collision_objects import object_to_msg
    from vistamp_ros.scene.objects import box_object

    return object_to_msg(box_object(oid, (size,) * 3, centre), CollisionObject, frame, operation=operation)


def _remove_all():
    from vistamp_msgs.msg import CollisionObject

    return CollisionObject(id="", operation=CollisionObject.REMOVE)  # MoveIt: an empty id matches every object


def test_a_box_across_the_path_is_avoided_then_removed_over_the_topic(planner, models):
    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros.markers import OBJECTS_NAMESPACE, SCENE_NAMESPACE

    proc, peer, _d = planner
    robot, scene = models
    assert H.wait_until(lambda: peer.markers.count() >= 1, H.DISCOVERY)
    first = peer.markers.snapshot()[-1].markers
    assert sum(m.ns == SCENE_NAMESPACE for m in first) == len(scene.boxes) + len(scene.spheres) + len(scene.meshes)
    assert not any(m.ns == OBJECTS_NAMESPACE for m in first)

    before = _plan(peer)
    assert before.result_code == Status.SUCCESS, before.message
    old_path = _path(before, robot)
    centre = _box_across(models, old_path, 0.08)
    added = _apply(peer, _crate_msg("crate", centre, 0.08))
    assert added.result_code == Status.SUCCESS, added.message
    assert list(added.object_ids) == ["crate"] and added.roadmap_nodes == before.roadmap_nodes
    assert added.invalid_nodes < added.roadmap_nodes and added.repair_time > 0
    objects = _objects(peer)
    np.testing.assert_allclose(objects["crate"].pose[:3, 3], centre, atol=1e-9)
    assert H.wait_until(lambda: any(m.ns == OBJECTS_NAMESPACE for m in peer.markers.snapshot()[-1].markers), 5.0)

    after = _plan(peer)
    assert after.result_code == Status.SUCCESS, after.message
    exact = _checker(models, objects)
    new_path = _path(after, robot)
    assert exact.first_invalid_segment(new_path, 0.005) < 0  # verified here, with the crate in the scene
    assert exact.first_invalid_segment(old_path, 0.005) >= 0  # the old path hits it

    # bad changes are refused with the reason, and nothing stored is lost
    cone = _crate_msg("cone", centre, 0.05)
    cone.primitives[0].type = 4
    refused = _apply(peer, _crate_msg("fine", centre + 0.5, 0.05), cone)
    assert refused.result_code == Status.INVALID_OBJECT and "CONE is not supported" in refused.message
    missing = _apply(peer, _crate_msg("ghost", centre, 0.05, operation=1))
    assert missing.result_code == Status.INVALID_OBJECT and "no such object" in missing.message
    assert list(missing.object_ids) == ["crate"] and list(_objects(peer)) == ["crate"]

    # REMOVE over MoveIt's topic: applied between queries by the node's timer
    peer.topic.publish(_crate_msg("crate", centre, 0.08, operation=1))
    assert H.wait_until(lambda: _objects(peer) == {}, 10.0)
    assert H.wait_until(lambda: not any(m.ns == OBJECTS_NAMESPACE for m in peer.markers.snapshot()[-1].markers), 5.0)
    again = _plan(peer)
    assert again.result_code == Status.SUCCESS, again.message


def test_an_object_in_the_camera_frame_lands_in_the_planning_frame(planner):
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros.conversions import matrix_to_transform

    proc, peer, _d = planner
    camera = np.eye(4)
    camera[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    camera[:3, 3] = [0.2, -0.4, 1.9]
    extrinsic = TransformStamped(child_frame_id="cell_camera", transform=matrix_to_transform(camera))
    extrinsic.header.frame_id = "world"
    peer.tf_static.publish(TFMessage(transforms=[extrinsic]))
    got = _apply(peer, _crate_msg("seen", (0.3, 0.1, -1.0), 0.1, frame="cell_camera"))
    assert got.result_code == Status.SUCCESS, got.message
    np.testing.assert_allclose(_objects(peer)["seen"].pose[:3, 3], camera[:3, :3] @ [0.3, 0.1, -1.0] + camera[:3, 3],
                               atol=1e-9)
    lost = _apply(peer, _crate_msg("lost", (0.0, 0.0, 1.0), 0.1, frame="nowhere"))
    assert lost.result_code == Status.FRAME_TRANSFORM_FAILURE and "nowhere" in lost.message
    assert list(lost.object_ids) == ["seen"]
    assert _apply(peer, _remove_all()).result_code == Status.SUCCESS
    assert _objects(peer) == {}


def test_a_detected_object_where_the_path_went_is_avoided(planner, models, ros):
    """perception_node (a process) sees the mug and, later, a box standing where the last plan's path went; both
    become obstacles; the next plan, from the same start, avoids the box and is verified with both in the scene."""
    from vistamp_msgs.msg import TargetSphere
    from zed_msgs.msg import ObjectsStamped

    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros.conversions import sphere_from_msg

    proc, peer, d = planner
    robot, _scene = models
    perception = NodeProcess(ros.env, d / "perception.log", {"detections_qos": "reliable", "labels": ["mug"]})
    try:
        detections = peer.publisher(ObjectsStamped, "/zed/zed_node/obj_det/objects")
        targets = peer.collector(TargetSphere, "/vistamp/target_sphere", latched=True)
        mug = make_object("mug", center=(0.55, 0.0, 0.80), label_id=1, yaw=0.0)
        assert H.wait_until(lambda: detections.get_subscription_count() >= 1, H.DISCOVERY), perception.output()
        detections.publish(make_msg(mug))
        assert H.wait_until(lambda: "detected/mug_1" in _objects(peer), 10.0), perception.output()
        assert H.wait_until(lambda: targets.count() >= 1, 5.0)
        target = sphere_from_msg(targets.snapshot()[-1])
        before = _plan(peer, center=tuple(target.center), radius=target.radius)
        assert before.result_code == Status.SUCCESS, before.message  # the mug does not hide its own ball
        old_path = _path(before, robot)
        centre = _box_across(models, old_path, 0.06, padding=0.03)  # perception pads by 3 cm per side
        box = make_object("box", center=tuple(centre), whl=(0.06, 0.06, 0.06), yaw=0.0, label_id=7)
        detections.publish(make_msg(mug, box))
        assert H.wait_until(lambda: "detected/box_7" in _objects(peer), 10.0), perception.output()
        objects = _objects(peer)
        assert sorted(objects) == ["detected/box_7", "detected/mug_1"]
        assert objects["detected/box_7"].contains(centre[None])[0]
        after = _plan(peer, center=tuple(target.center), radius=target.radius)
        assert after.result_code == Status.SUCCESS, after.message
        exact = _checker(models, objects)
        assert exact.first_invalid_segment(_path(after, robot), 0.005) < 0
        assert exact.first_invalid_segment(old_path, 0.005) >= 0
    finally:
        perception.stop()
    _apply(peer, _remove_all())


def test_vistamp_objects_adds_lists_refuses_and_removes(planner, ros):
    import json
    import subprocess
    import sys

    def run(*args):
        return subprocess.run([sys.executable, "-m", "vistamp_ros.ros.objects_cli", *args], env=ros.env,
                              stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120)

    out = run("add", "tote", "--box", "0.3", "0.2", "0.1", "--at", "0.6", "-0.4", "1.3", "--yaw", "0.5")
    assert out.returncode == 0 and "SUCCESS" in out.stdout and "tote" in out.stdout, out.stdout + out.stderr
    assert run("move", "tote", "--at", "0.6", "-0.45", "1.3").returncode == 0
    listed = run("list", "--json")
    assert listed.returncode == 0, listed.stderr
    rows = json.loads(listed.stdout)
    assert [r["id"] for r in rows] == ["tote"] and rows[0]["position"] == pytest.approx([0.6, -0.45, 1.3])
    assert rows[0]["shapes"] == [{"type": 1, "dimensions": pytest.approx([0.3, 0.2, 0.1])}]
    refused = run("remove", "nothing-here")
    assert refused.returncode == 1 and "INVALID_OBJECT" in refused.stdout and "no such object" in refused.stdout
    assert run("add", "bad", "--at", "0", "0", "1").returncode == 2  # no shape given
    assert run("remove", "--all").returncode == 0
    assert json.loads(run("list", "--json").stdout) == []


def test_a_burst_of_concurrent_requests_is_answered_every_one(planner, ros):
    """4 clients x 6 requests at once (each planned for up to 0.3 s): more than the default service queue of 10
    waits at a time, and every request gets its answer."""
    from vistamp_ros.planning.status import Status

    proc, peer, _d = planner
    clients = [H.Peer(ros.domain_id, f"burst_{k}") for k in range(4)]
    try:
        assert all(c.wait_for_service() for c in clients)
        futures = [c.call_async(H.make_request(center=(0.55, 0.01 * k, 0.85), radius=0.1, start=HOME, names=H.UR,
                                               planner="fov_rrt", seed=k, time_limit=0.3))
                   for k in range(6) for c in clients]
        H.wait_until(lambda: all(f.done() for f in futures), 60.0)
        assert sum(f.done() for f in futures) == 24, proc.output()[-3000:]
        codes = [f.result().result_code for f in futures]
        assert all(c in (Status.SUCCESS, Status.TIMED_OUT) for c in codes), codes
    finally:
        for c in clients:
            c.close()
