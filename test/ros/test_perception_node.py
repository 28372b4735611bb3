"""perception_node in a subprocess over DDS on loopback: detections in, TargetSphere (+ Marker, + plan requests) out.

This test process is the other side (its own rclpy context on the domain leased by the `ros_env` fixture).
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.ros.background import BackgroundNode
from vistamp_ros.ros.perception import TRACKING_SEARCHING, target_sphere_from_objects

from ros.helpers import ros_args, wait_until
from ros.test_perception import make_msg, make_object

pytestmark = pytest.mark.ros

DISCOVERY = 15.0
FIXTURES = Path(__file__).resolve().parent.parent / "fixtures" / "bags"
DETECTIONS = "/zed/zed_node/obj_det/objects"
TARGET = "/vistamp/target_sphere"
MARKER = "/vistamp/target_marker"


class Collector:
    def __init__(self, peer: BackgroundNode, topic: str, msg_type):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        self.msgs = []
        self.times = []
        self._lock = threading.Lock()
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.sub = peer.node.create_subscription(msg_type, topic, self._cb, qos)

    def _cb(self, msg):
        with self._lock:
            self.msgs.append(msg)
            self.times.append(time.monotonic())

    def snapshot(self):
        with self._lock:
            return list(self.msgs)


class NodeProcess:
    def __init__(self, env, log_path: Path, params: dict, module="vistamp_ros.ros.perception_node"):
        args = [sys.executable, "-m", module, *ros_args(params)]
        self.log_path = log_path
        self._log = open(log_path, "w")
        self.proc = subprocess.Popen(args, env=env, stdout=self._log, stderr=subprocess.STDOUT)

    def output(self) -> str:
        self._log.flush()
        return self.log_path.read_text()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(subprocess.signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        self._log.close()


@pytest.fixture
def peer(ros_env):
    p = BackgroundNode(ros_env.domain_id, "perception_test_peer", num_threads=3)
    try:
        yield p
    finally:
        p.close()


def _stamp_key(header) -> int:
    return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)


def _publisher_matched(pub, node_proc, timeout=DISCOVERY):
    ok = wait_until(lambda: pub.get_subscription_count() > 0 or node_proc.proc.poll() is not None, timeout)
    if not ok or node_proc.proc.poll() is not None:
        pytest.fail(f"perception_node did not subscribe within {timeout} s; exit {node_proc.proc.poll()}, "
                    f"output:\n{node_proc.output()}")


def test_node_publishes_the_sphere_of_each_message(ros_env, peer, tmp_path):
    from rclpy.qos import QoSProfile
    from visualization_msgs.msg import Marker
    from vistamp_msgs.msg import TargetSphere
    from zed_msgs.msg import ObjectsStamped

    node = NodeProcess(ros_env.env, tmp_path / "node.log", {"hold_time": 0.0})
    try:
        spheres = Collector(peer, TARGET, TargetSphere)
        markers = Collector(peer, MARKER, Marker)
        pub = peer.node.create_publisher(ObjectsStamped, DETECTIONS, QoSProfile(depth=50))
        _publisher_matched(pub, node)

        pen = dict(label="pen_holder", center=(0.62, 0.15, 0.81), whl=(0.07, 0.11, 0.07), label_id=1)
        cases = {
            0: make_msg(make_object(), make_object(**pen)),  # both kept
            1: make_msg(make_object(confidence=30), make_object(**pen)),  # mug below the threshold
            2: make_msg(make_object(confidence=30), make_object("cup")),  # nothing usable
            3: make_msg(make_object(), frame="zed_left_camera_frame"),  # not the planning frame
            4: make_msg(make_object(corners="zero", center=(0.4, -0.1, 0.8)), make_object(**pen)),  # fallback
            5: make_msg(make_object(state=TRACKING_SEARCHING), make_object(**pen)),  # SEARCHING dropped
        }
        expected = {}
        for i, msg in cases.items():
            msg.header.stamp.sec = 100 + i
            if i not in (2, 3):
                expected[_stamp_key(msg.header)] = target_sphere_from_objects(msg)

        def got_all():
            return expected.keys() <= {_stamp_key(m.header) for m in spheres.snapshot()}

        for _round in range(3):  # resend a message lost before the subscription matched
            for i, msg in cases.items():
                pub.publish(msg)
                time.sleep(0.1)
            if wait_until(got_all, 3.0):
                break
        assert got_all(), f"spheres missing; node output:\n{node.output()}"
        got = {}
        for m in spheres.snapshot():
            got[_stamp_key(m.header)] = m
        assert set(got) == set(expected), "a message without usable object or in another frame gave a sphere"
        for key, sphere in expected.items():
            m = got[key]
            assert m.header.frame_id == "world"
            np.testing.assert_allclose([m.center.x, m.center.y, m.center.z], sphere.center, rtol=0, atol=1e-12)
            assert m.radius == pytest.approx(sphere.radius, abs=1e-12)
        assert wait_until(lambda: len(markers.snapshot()) >= len(expected), 5.0)
        mk = markers.snapshot()[-1]
        assert mk.type == Marker.SPHERE
        assert mk.scale.x == pytest.approx(2 * got[_stamp_key(mk.header)].radius)

        out = node.output()
        assert "no usable object" in out and "0 of 2 objects kept" in out and "confidence 30.0 < 50" in out
        assert "no transform from frame 'zed_left_camera_frame' to frame 'world'" in out  # no /tf_static here
        assert node.proc.poll() is None, "the node died on bad input"
    finally:
        node.stop()


def test_detections_in_the_camera_frame_become_a_world_sphere(ros_env, peer, tmp_path):
    """With the camera's extrinsic on /tf_static, detections in zed_left_camera_frame give the sphere of the same
    boxes in the world frame."""
    from geometry_msgs.msg import TransformStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from scipy.spatial.transform import Rotation
    from tf2_msgs.msg import TFMessage
    from vistamp_msgs.msg import TargetSphere
    from zed_msgs.msg import ObjectsStamped

    from ros.test_perception import f32_corners
    from vistamp_ros.ros.conversions import matrix_to_transform
    from vistamp_ros.ros.perception import sphere_from_boxes

    cam = np.eye(4)
    cam[:3, :3] = Rotation.from_euler("xyz", [0.0, 0.7, 0.0]).as_matrix()
    cam[:3, 3] = [-0.6, 0.0, 1.9]
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    tf_pub = peer.node.create_publisher(TFMessage, "/tf_static", latched)
    t = TransformStamped(child_frame_id="zed_left_camera_frame", transform=matrix_to_transform(cam))
    t.header.frame_id = "world"
    tf_pub.publish(TFMessage(transforms=[t]))
    node = NodeProcess(ros_env.env, tmp_path / "node.log", {"hold_time": 0.0})
    try:
        spheres = Collector(peer, TARGET, TargetSphere)
        pub = peer.node.create_publisher(ObjectsStamped, DETECTIONS, QoSProfile(depth=50))
        _publisher_matched(pub, node)
        world_objects = [make_object(), make_object("pen_holder", center=(0.62, 0.15, 0.81), label_id=1)]
        want = sphere_from_boxes([f32_corners(o) for o in world_objects])
        to_cam = np.linalg.inv(cam)
        cam_objects = [make_object(o.label, corners=f32_corners(o) @ to_cam[:3, :3].T + to_cam[:3, 3],
                                   label_id=o.label_id) for o in world_objects]
        msg = make_msg(*cam_objects, frame="zed_left_camera_frame")
        msg.header.stamp.sec = 200
        for _round in range(20):  # /tf_static must have reached the node first
            pub.publish(msg)
            if wait_until(lambda: len(spheres.snapshot()) > 0, 0.5):
                break
        assert spheres.snapshot(), f"no sphere; node output:\n{node.output()}"
        got = spheres.snapshot()[-1]
        assert got.header.frame_id == "world"
        np.testing.assert_allclose([got.center.x, got.center.y, got.center.z], want.center, atol=1e-5)
        assert got.radius == pytest.approx(want.radius, abs=1e-5)  # float32 corners through the transform
    finally:
        node.stop()


def test_node_on_a_replayed_bag_finds_the_ground_truth_sphere(ros_env, peer, tmp_path):
    import sys

    from vistamp_msgs.msg import TargetSphere

    bag = FIXTURES / "shelf2_s2"
    gt = yaml.safe_load((bag / "ground_truth.yaml").read_text())["target_sphere"]
    spheres = Collector(peer, TARGET, TargetSphere)
    node = NodeProcess(ros_env.env, tmp_path / "node.log", {})  # default filters, hold_time 1 s
    log = open(tmp_path / "replay.log", "w")
    try:
        # the node's target publisher must be matched with our subscription before the bag starts
        assert wait_until(lambda: peer.node.count_publishers(TARGET) > 0, DISCOVERY), node.output()
        time.sleep(0.5)
        replay = subprocess.run(
            [sys.executable, "-m", "vistamp_ros.ros.bags.replay", str(bag), "--wait-for-subscribers", str(DISCOVERY),
             "--topics", DETECTIONS],
            env=ros_env.env, stdout=log, stderr=subprocess.STDOUT, timeout=60,
        )
        assert replay.returncode == 0, (tmp_path / "replay.log").read_text()
        assert wait_until(lambda: len(spheres.snapshot()) >= 40, 5.0), (
            f"{len(spheres.snapshot())} spheres; node:\n{node.output()}\nreplay:\n{(tmp_path / 'replay.log').read_text()}"
        )
        msgs = spheres.snapshot()
        truth = yaml.safe_load((bag / "ground_truth.yaml").read_text())
        mug = next(o for o in truth["objects"] if o["label"] == "mug")
        mug_only = minimum_enclosing_sphere(np.array(mug["corners"]))

        def err(m, ref_center, ref_radius):
            c = np.array([m.center.x, m.center.y, m.center.z])
            return max(np.linalg.norm(c - ref_center), abs(m.radius - ref_radius))

        e_gt = np.array([err(m, gt["center"], gt["radius"]) for m in msgs])
        e_mug = np.array([err(m, mug_only.center, mug_only.radius) for m in msgs])
        near_gt, near_mug = e_gt < 0.035, e_mug < 0.035  # the two references are 8+ cm apart
        # noise is ~5 mm per box (x2 when SEARCHING); the 1 s hold keeps both objects through low-confidence and
        # SEARCHING frames; the pen holder's track ends (TERMINATE) for ~0.6 s of the bag: then the target is the
        # mug alone
        assert np.all(near_gt | near_mug), np.round(np.stack([e_gt, e_mug], axis=1), 3).tolist()
        assert near_gt.mean() >= 0.7
        assert np.median(e_gt[near_gt]) < 0.012, np.median(e_gt[near_gt])
        assert any(near_mug), "the lost pen holder track never showed"
    finally:
        node.stop()
        log.close()


def test_auto_plan_requests_asynchronously_on_movement(ros_env, peer, tmp_path):
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.qos import QoSProfile
    from vistamp_msgs.msg import TargetSphere
    from zed_msgs.msg import ObjectsStamped
    from vistamp_msgs.srv import PlanToIlluminate

    requests = []

    def serve(req, resp):
        requests.append((time.monotonic(), req))
        time.sleep(1.5)  # a slow planner: the node must keep publishing meanwhile
        resp.result_code = PlanToIlluminate.Response.SUCCESS
        resp.message = f"fake plan {len(requests)}"
        return resp

    peer.node.create_service(PlanToIlluminate, "/test_plan", serve, callback_group=ReentrantCallbackGroup())
    spheres = Collector(peer, TARGET, TargetSphere)
    node = NodeProcess(ros_env.env, tmp_path / "node.log", {
        "hold_time": 0.0, "auto_plan": True, "service_name": "/test_plan", "debounce": 0.5,
        "replan_distance": 0.05, "planner": "fov_rrt", "seed": 7,
    })
    try:
        pub = peer.node.create_publisher(ObjectsStamped, DETECTIONS, QoSProfile(depth=50))
        _publisher_matched(pub, node)
        rng = np.random.default_rng(0)

        def send_for(seconds, center):
            t_end = time.monotonic() + seconds
            k = 0
            while time.monotonic() < t_end:
                c = np.asarray(center) + rng.normal(0, 0.002, 3)  # jitter far below replan_distance
                msg = make_msg(make_object(center=c))
                msg.header.stamp.sec = int(time.time())
                pub.publish(msg)
                k += 1
                time.sleep(0.1)

        # the service shows up in the node's graph a little after its start: wait for the first request
        t0 = time.monotonic()
        while not requests and time.monotonic() - t0 < DISCOVERY:
            send_for(0.5, (0.5, 0.0, 0.8))
        assert requests, f"no plan request; node output:\n{node.output()}"
        first = requests[0][0]
        send_for(3.0, (0.5, 0.0, 0.8))
        assert len(requests) == 1, "a stationary target was requested again"
        during = [t for t in spheres.times if first < t < first + 1.4]
        assert len(during) >= 5, "the node stopped publishing while its plan request was in flight"
        assert wait_until(lambda: "plan result 1 (SUCCESS): fake plan 1" in node.output(), 5.0), node.output()

        send_for(2.5, (0.5, 0.2, 0.8))  # moved by 0.2 m > replan_distance
        assert len(requests) == 2, f"{len(requests)} requests; node output:\n{node.output()}"
        req = requests[1][1]
        assert req.target.center.y == pytest.approx(0.2, abs=0.02)
        assert req.target.header.frame_id == "world"
        assert req.planner == "fov_rrt" and req.seed == 7 and not req.execute
        assert len(req.start_state.name) == 0  # the planner node uses its latest /joint_states
    finally:
        node.stop()


def test_a_detection_type_that_is_not_installed_is_a_clear_fatal_error(ros_env, tmp_path):
    node = NodeProcess(ros_env.env, tmp_path / "node.log", {"message_type": "acme_msgs/msg/ObjectsStamped"})
    try:
        node.proc.wait(timeout=30)
        out = node.output()
        assert node.proc.returncode == 2, out
        assert "acme_msgs/msg/ObjectsStamped" in out and "not installed" in out
    finally:
        node.stop()


def test_parameters_are_parsed_leniently_and_bad_ones_are_clear(ros_env):
    import rclpy
    from rclpy.parameter import Parameter

    from vistamp_ros.ros.perception_node import PerceptionConfigError, PerceptionNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_env.domain_id)
    try:
        def make(**params):
            return PerceptionNode(context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])

        pn = make()
        assert pn.labels == ["mug", "pen_holder"] and pn.tracking_states == [1] and pn.min_confidence == 50.0
        assert pn.detections_topic == DETECTIONS and pn.target_topic == TARGET and not pn.auto_plan
        pn.node.destroy_node()
        pn = make(labels=[], allowed_tracking_states=[1, 2], min_confidence=40, hold_time=0)
        assert pn.labels == [] and pn.tracking_states == [1, 2] and pn.min_confidence == 40.0
        pn.node.destroy_node()
        pn = make(labels=["*"], allowed_tracking_states="1, 2")
        assert pn.labels == [] and pn.tracking_states == [1, 2]
        pn.node.destroy_node()
        with pytest.raises(PerceptionConfigError, match="detections_qos"):
            make(detections_qos="fast")
        with pytest.raises(PerceptionConfigError, match="replan_distance must be finite and >= 0"):
            make(replan_distance=-1.0)
        with pytest.raises(PerceptionConfigError, match="min_confidence must be a number"):
            make(min_confidence="high")
        with pytest.raises(PerceptionConfigError, match="allowed_tracking_states must be a list of integers"):
            make(allowed_tracking_states=["ok"])
        with pytest.raises(PerceptionConfigError, match="not of the form"):
            make(message_type="ObjectsStamped")
        with pytest.raises(PerceptionConfigError, match="has no 'objects' field"):
            make(message_type="sensor_msgs/msg/JointState")
    finally:
        ctx.try_shutdown()


def test_a_message_with_hundreds_of_objects_arrives_with_the_default_qos(ros_env, peer, tmp_path):
    """400 detections (~1 MB with their skeleton arrays), published once: received whole by the default (reliable)
    subscription; all share (label, label_id) (no tracking) and with hold_time > 0 none hides another: the sphere
    encloses every box."""
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message
    from vistamp_msgs.msg import TargetSphere
    from zed_msgs.msg import ObjectsStamped

    node = NodeProcess(ros_env.env, tmp_path / "node.log", {"hold_time": 1.0})
    try:
        spheres = Collector(peer, TARGET, TargetSphere)
        pub = peer.node.create_publisher(ObjectsStamped, DETECTIONS, QoSProfile(depth=5))
        _publisher_matched(pub, node)
        objects = [make_object(center=(0.3 + 0.001 * i, -0.2 + 0.001 * i, 0.8), label_id=0) for i in range(400)]
        msg = make_msg(*objects)
        msg.header.stamp.sec = 777
        assert len(serialize_message(msg)) > 600_000
        expected = target_sphere_from_objects(msg)
        pub.publish(msg)
        assert wait_until(lambda: any(m.header.stamp.sec == 777 for m in spheres.snapshot()), 10.0), node.output()
        got = next(m for m in spheres.snapshot() if m.header.stamp.sec == 777)
        np.testing.assert_allclose([got.center.x, got.center.y, got.center.z], expected.center, atol=1e-9)
        assert got.radius == pytest.approx(expected.radius, abs=1e-9) and got.radius > 0.3
    finally:
        node.stop()
