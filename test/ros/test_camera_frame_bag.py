"""The same scene recorded twice by vistamp-make-bag (same seed): detections in `world`, and detections in the ZED
wrapper's `zed_left_camera_frame` with the camera's extrinsic on /tf_static. Both replay into perception_node +
planner_node (processes, DDS on loopback) and give the same target, the same obstacles and the same plan; a frame
TF cannot resolve plans nothing: FRAME_TRANSFORM_FAILURE for a request, no target from perception."""

from __future__ import annotations

import numpy as np
import pytest

from ros import helpers as H
from ros.test_replay_pipeline import CELL_PARAMS, OBJECTS_TOPIC, TARGET_TOPIC, planner_overrides

pytestmark = pytest.mark.ros

SEED = 10  # the replay pipeline's: a goal with margin on this scene


def _stamp_ns(header) -> int:
    return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    from vistamp_ros.ros.bags.generate import generate_bag

    d = tmp_path_factory.mktemp("camera_bags")
    generate_bag(d / "world", seed=1, placement="table")
    gt = generate_bag(d / "camera", seed=1, placement="table", camera_frame="zed_left_camera_frame")
    return d / "world", d / "camera", np.array(gt["camera"]["extrinsic"])


def _last_detection_stamp(bag) -> int:
    from rosbags.rosbag2 import Reader

    from vistamp_ros.ros.bags.types import make_typestore

    store, last = make_typestore(), None
    with Reader(bag) as reader:
        for conn, _t, data in reader.messages():
            if conn.topic == OBJECTS_TOPIC:
                last = _stamp_ns(store.deserialize_cdr(data, conn.msgtype).header)
    return last


def test_a_camera_frame_bag_plans_as_the_world_frame_bag(bags, tmp_path):
    from vistamp_msgs.msg import TargetSphere
    from vistamp_msgs.srv import GetCollisionObjects, PlanToIlluminate

    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv
    from vistamp_ros.ros.collision_objects import change_from_msg

    world_bag, camera_bag, extrinsic = bags
    assert not np.allclose(extrinsic[:3, :3], np.eye(3))  # a real rotation and offset between the frames
    ros = H.ModuleRos()
    procs, peer = {}, None
    try:
        procs["planner"] = H.PlannerProcess(ros.env, tmp_path / "planner.log", planner_overrides(tmp_path / "cache"),
                                            args=["--ros-args", "--params-file", str(CELL_PARAMS)])
        procs["perception"] = H.PlannerProcess(ros.env, tmp_path / "perception.log", {"detections_qos": "reliable"},
                                               module="vistamp_ros.ros.perception_node")
        peer = H.Peer(ros.domain_id, "camera_bag_test")
        get = peer.node.create_client(GetCollisionObjects, "/vistamp/get_collision_objects")
        targets = peer.collector(TargetSphere, TARGET_TOPIC, latched=True)
        assert peer.wait_for_service(H.DISCOVERY + 45.0), procs["planner"].output()
        assert H.wait_until(lambda: peer.node.count_publishers(TARGET_TOPIC) >= 1, H.DISCOVERY + 30.0)
        last = _last_detection_stamp(world_bag)
        assert last == _last_detection_stamp(camera_bag)

        def replay_and_plan(bag, name):
            before = len(targets.snapshot())
            replay = H.PlannerProcess(ros.env, tmp_path / f"replay_{name}.log", module="vistamp_ros.ros.bags.replay",
                                      args=[str(bag), "--wait-for-subscribers", str(H.DISCOVERY)])
            assert replay.proc.wait(timeout=120) == 0, replay.output()
            replay.terminate()
            assert H.wait_until(lambda: any(_stamp_ns(m.header) == last for m in targets.snapshot()[before:]), 30.0)
            target = [m for m in targets.snapshot()[before:] if _stamp_ns(m.header) == last][-1]
            assert target.header.frame_id == "world"  # perception transformed the camera's boxes
            objects = {}
            for msg in peer.call(GetCollisionObjects.Request(), client=get).objects:
                objects[msg.id] = change_from_msg(msg)
            resp = peer.call(PlanToIlluminate.Request(target=target, planner="fov_rrt", seed=SEED, time_limit=30.0),
                             timeout=120.0)
            return target, objects, resp

        t_world, o_world, r_world = replay_and_plan(world_bag, "world")
        t_cam, o_cam, r_cam = replay_and_plan(camera_bag, "camera")
        # float32 detections in two frames: the same target and obstacles to ~1e-7 m
        a, b = conv.sphere_from_msg(t_world), conv.sphere_from_msg(t_cam)
        np.testing.assert_allclose(b.center, a.center, atol=1e-6)
        assert b.radius == pytest.approx(a.radius, abs=1e-6)
        assert sorted(t_cam.object_ids) == sorted(t_world.object_ids) and len(t_world.object_ids) == 2
        assert sorted(o_cam) == sorted(o_world) == sorted(t_world.object_ids)
        for oid in o_world:
            np.testing.assert_allclose(o_cam[oid].pose, o_world[oid].pose, atol=1e-5)
        assert r_world.result_code == r_cam.result_code == Status.SUCCESS, (r_world.message, r_cam.message)
        _, p_world, _ = conv.trajectory_from_msg(r_world.trajectory)
        _, p_cam, _ = conv.trajectory_from_msg(r_cam.trajectory)
        assert p_world.shape == p_cam.shape
        np.testing.assert_allclose(p_cam, p_world, atol=1e-4)  # the same plan, to the inputs' rounding

        # a frame TF cannot resolve: the planner refuses the request, perception publishes no target for it
        lost = conv.sphere_to_msg(a, frame_id="zed_right_camera_frame")
        resp = peer.call(PlanToIlluminate.Request(target=lost, planner="fov_rrt", time_limit=5.0))
        assert resp.result_code == Status.FRAME_TRANSFORM_FAILURE, resp.message
        assert "zed_right_camera_frame" in resp.message and "world" in resp.message
        from zed_msgs.msg import ObjectsStamped

        from ros.test_perception import make_msg, make_object

        before = len(targets.snapshot())
        pub = peer.publisher(ObjectsStamped, OBJECTS_TOPIC)
        assert H.wait_until(lambda: pub.get_subscription_count() >= 1, H.DISCOVERY)
        pub.publish(make_msg(make_object("mug", label_id=3), frame="zed_right_camera_frame"))
        assert H.wait_until(lambda: "zed_right_camera_frame" in procs["perception"].output(), 10.0)
        assert len(targets.snapshot()) == before
    finally:
        if peer is not None:
            peer.close()
        for p in procs.values():
            p.terminate()
        ros.close()
