"""planner_node in a subprocess over DDS on loopback, double_room (UR5 on a mobile base): verified plans, the UR
driver's topic, markers, and every kind of bad input against ONE running node.

This file also holds the harness (`Peer`, `PlannerProcess`, `check_trajectory`) used by the other
test_planner_node_*.py modules (loaded by path, as test_perception_node.py does with its helpers).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.ros

UR = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
BASE = ("base_x", "base_y", "base_yaw")
MOBILE = (*BASE, *UR)
DISCOVERY = 15.0
DRIVER_TOPIC = "/scaled_joint_trajectory_controller/joint_trajectory"
FULL_PLAN_TOPIC = "/vistamp/planned_trajectory"
MARKER_TOPIC = "/vistamp/markers"
# The scene's start state (corridor, facing the rooms) and a target beside the robot in the corridor: the beam
# has to turn (a real motion), fov_rrt solves it in well under a second.
START = np.array([3.6, 0.0, math.pi, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])
SIDE_TARGET = (3.6, 1.5, 0.8)


# ------------------------------------------------------------------------------------------------------ harness

def wait_until(pred, timeout: float, period: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(period)
    return bool(pred())


class ModuleRos:
    """A ROS_DOMAIN_ID leased for one test module (never the session's) and the env for its subprocesses."""

    def __init__(self):
        from vistamp_ros.ros.selftest import DomainLease, ros_env

        self.lease = DomainLease(exclude=(int(os.environ["ROS_DOMAIN_ID"]),))
        self.domain_id = self.lease.domain_id
        self.env = ros_env(self.domain_id)
        self.env["PYTHONFAULTHANDLER"] = "1"  # a hung node dumps every thread's stack on SIGABRT (see terminate)

    def close(self):
        self.lease.release()


class Collector:
    def __init__(self, node, msg_type, topic: str, latched: bool = False):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        self.msgs = []
        self._lock = threading.Lock()
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        self.sub = node.create_subscription(msg_type, topic, self._cb, qos)

    def _cb(self, msg):
        with self._lock:
            self.msgs.append(msg)

    def snapshot(self):
        with self._lock:
            return list(self.msgs)

    def count(self) -> int:
        with self._lock:
            return len(self.msgs)


class Peer:
    """This test process's node (own context on the module's domain), spun in a background thread."""

    def __init__(self, domain_id: int, name: str):
        import rclpy
        from rclpy.executors import MultiThreadedExecutor
        from vistamp_msgs.srv import PlanToIlluminate

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.client = self.node.create_client(PlanToIlluminate, "/plan_to_illuminate")
        self.executor = MultiThreadedExecutor(num_threads=3, context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - shutdown races
            pass

    def wait_for_service(self, timeout: float = DISCOVERY) -> bool:
        return self.client.wait_for_service(timeout_sec=timeout)

    def call(self, request, timeout: float = 60.0):
        done = threading.Event()
        future = self.client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            self.client.remove_pending_request(future)
            raise TimeoutError(f"no answer from /plan_to_illuminate within {timeout} s")
        return future.result()

    def call_async(self, request):
        return self.client.call_async(request)

    def publisher(self, msg_type, topic: str):
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        return self.node.create_publisher(msg_type, topic, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))

    def collector(self, msg_type, topic: str, latched: bool = False) -> Collector:
        return Collector(self.node, msg_type, topic, latched)

    def close(self):
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self.context.try_shutdown()
        self._thread.join(timeout=5.0)


def ros_args(params: dict) -> list[str]:
    args = ["--ros-args"]
    for k, v in params.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        args += ["-p", f"{k}:={v}"]
    return args


class PlannerProcess:
    """`python -m vistamp_ros.ros.planner_node --ros-args -p ...` (or another module) with its output in a file."""

    def __init__(self, env: dict, log_path: Path, params: dict | None = None, module="vistamp_ros.ros.planner_node",
                 args: list[str] | None = None):
        cmd = [sys.executable, "-m", module, *(args or []), *(ros_args(params) if params else [])]
        self.log_path = Path(log_path)
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL, stdout=self._log,
                                     stderr=subprocess.STDOUT)

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def terminate(self, sig=signal.SIGTERM, timeout: float = 60.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.send_signal(signal.SIGABRT)
                try:
                    self.proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait(timeout=10)
                raise AssertionError(f"process ignored signal {sig} for {timeout} s:\n{self.output()}")
        self._log.close()
        return self.proc.returncode

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)
        self._log.close()


def start_and_connect(ros: ModuleRos, log_path: Path, params: dict, peer_name: str, **kw):
    """(process, peer) once the service is visible; fails with the node's output otherwise."""
    proc = PlannerProcess(ros.env, log_path, params, **kw)
    peer = Peer(ros.domain_id, peer_name)
    if not peer.wait_for_service(DISCOVERY + 30.0):  # + start-up: imports, robot model, numba caches
        out = proc.output()
        peer.close()
        proc.kill()
        pytest.fail(f"/plan_to_illuminate did not appear (exit {proc.proc.poll()}); node output:\n{out}")
    return proc, peer


def make_request(center=SIDE_TARGET, radius=0.1, frame="world", start=None, names=MOBILE, **kw):
    from sensor_msgs.msg import JointState
    from vistamp_msgs.srv import PlanToIlluminate

    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.ros import conversions as conv

    req = PlanToIlluminate.Request(**kw)
    if np.all(np.isfinite(center)):
        req.target = conv.sphere_to_msg(Sphere(center, radius), frame_id=frame)
    else:
        req.target = conv.sphere_to_msg(Sphere((0, 0, 0), 1.0), frame_id=frame)
        req.target.center.x, req.target.center.y, req.target.center.z = (float(c) for c in center)
    req.target.radius = float(radius)
    if start is not None:
        req.start_state = JointState(name=list(names), position=[float(v) for v in start])
    return req


def check_trajectory(resp, robot, scene, start_q, target_center, target_radius, alpha=0.75, vel_scale=0.5):
    """SUCCESS, first point = (clamped) start, strictly increasing times, within limits and velocity limits, last
    point = goal_state, and the goal's beam sees the target (recomputed here from goal_state)."""
    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.planning.status import Status
    from vistamp_ros.planning.verify import reference_visible_fraction
    from vistamp_ros.robot.kinematics import flashlight_ray
    from vistamp_ros.ros import conversions as conv

    assert resp.result_code == Status.SUCCESS, resp.message
    names = tuple(robot.joint_names)
    assert tuple(resp.trajectory.joint_names) == names
    times, pos, _ = conv.trajectory_from_msg(resp.trajectory, joint_names=names)
    assert len(times) >= 2, "expected a real motion"
    assert times[0] == 0.0 and np.all(np.diff(times) > 0), times
    np.testing.assert_allclose(pos[0], robot.clamp(start_q), atol=1e-9)
    assert np.all(pos >= robot.lower - 1e-9) and np.all(pos <= robot.upper + 1e-9)
    mean_speed = np.abs(np.diff(pos, axis=0)) / np.diff(times)[:, None]
    assert np.all(mean_speed <= robot.velocity_limits * vel_scale * (1 + 1e-6)), mean_speed.max(axis=0)
    goal = conv.joint_state_to_config(resp.goal_state, names)
    np.testing.assert_allclose(pos[-1], goal, atol=1e-12)
    apex, axis = flashlight_ray(robot, goal)
    target = Sphere(target_center, target_radius)
    fraction = reference_visible_fraction(apex, axis, robot.fov, target, scene)
    assert fraction >= alpha, f"goal sees {fraction:.3f} < {alpha}"
    assert resp.visible_fraction == pytest.approx(fraction, abs=1e-9)
    got = conv.sphere_from_msg(resp.planned_target, expected_frame="world")
    np.testing.assert_allclose(got.center, target.center, atol=1e-12)
    assert resp.path_length > 0 and resp.planning_time > 0
    return times, pos, goal


# --------------------------------------------------------------------------------------------------- fixtures

@pytest.fixture(scope="module")
def ros():
    r = ModuleRos()
    yield r
    r.close()


@pytest.fixture(scope="module")
def models():
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    return load_robot("ur5_mobile"), load_scene("double_room")


@pytest.fixture(scope="module")
def planner(ros, tmp_path_factory):
    """ONE planner_node for the whole module (double_room), and this process's peer node."""
    d = tmp_path_factory.mktemp("planner_double_room")
    params = {"scene": "double_room", "robot": "ur5_mobile", "cache_dir": str(d / "cache"), "autosave_period": 0.0,
              "prebuild": False, "driver_joint_prefix": "ur_", "default_time_limit": 30.0}
    proc, peer = start_and_connect(ros, d / "planner.log", params, "test_planner_double_room")
    try:
        yield proc, peer
    finally:
        peer.close()
        rc = proc.terminate()
        assert rc == 0, proc.output()


# ------------------------------------------------------------------------------------------------------ tests

def test_verified_plan_double_room(planner, models):
    proc, peer = planner
    robot, scene = models
    resp = peer.call(make_request(start=START, planner="fov_rrt", seed=1, time_limit=30.0))
    check_trajectory(resp, robot, scene, START, SIDE_TARGET, 0.1)
    assert resp.planner == "fov_rrt"
    assert "start from request" in resp.message
    assert proc.alive()


def test_execute_sends_six_prefixed_arm_joints_to_the_driver(planner, models):
    from trajectory_msgs.msg import JointTrajectory
    from visualization_msgs.msg import Marker, MarkerArray

    from vistamp_ros.ros import conversions as conv

    proc, peer = planner
    robot, scene = models
    driver = peer.collector(JointTrajectory, DRIVER_TOPIC)
    full = peer.collector(JointTrajectory, FULL_PLAN_TOPIC, latched=True)
    markers = peer.collector(MarkerArray, MARKER_TOPIC, latched=True)
    assert wait_until(lambda: driver.sub.get_publisher_count() >= 1 and full.sub.get_publisher_count() >= 1,
                      DISCOVERY), "the node's trajectory publishers were not discovered"
    # a shuffled start state with an extra joint: read by name
    order = [4, 0, 8, 2, 6, 1, 3, 7, 5]
    req = make_request(start=[START[i] for i in order] + [0.3], names=[MOBILE[i] for i in order] + ["gripper"],
                       planner="fov_rrt", seed=2, time_limit=30.0, execute=True)
    resp = peer.call(req)
    times, pos, goal = check_trajectory(resp, robot, scene, START, SIDE_TARGET, 0.1)
    assert "sent to the driver" in resp.message
    assert wait_until(lambda: driver.count() >= 1 and full.count() >= 1, 10.0), "no trajectory received"
    msg = driver.snapshot()[-1]
    assert list(msg.joint_names) == ["ur_" + n for n in UR]
    d_times, d_pos, _ = conv.trajectory_from_msg(msg, joint_names=UR, prefix="ur_")
    assert np.all(np.diff(d_times) > 0) and d_times[0] == 0.0
    np.testing.assert_allclose(d_times, times, atol=1e-9)
    np.testing.assert_allclose(d_pos, pos[:, 3:], atol=1e-12)  # the arm part of the full plan, base dropped
    np.testing.assert_allclose(d_pos[-1], goal[3:], atol=1e-12)
    f_times, f_pos, _ = conv.trajectory_from_msg(full.snapshot()[-1], joint_names=MOBILE)
    np.testing.assert_allclose(f_pos, pos, atol=1e-12)
    assert wait_until(lambda: markers.count() >= 1, 10.0)
    kinds = {m.type for m in markers.snapshot()[-1].markers if m.action == Marker.ADD}
    assert {Marker.SPHERE, Marker.TRIANGLE_LIST, Marker.LINE_STRIP} <= kinds
    # without execute nothing more goes to the driver
    n = driver.count()
    assert peer.call(make_request(start=START, planner="fov_rrt", seed=3, time_limit=30.0)).result_code == 1
    time.sleep(0.5)
    assert driver.count() == n


def test_every_bad_input_gets_its_code_and_the_node_keeps_serving(planner, models):
    """All the bad inputs against the same node, then good requests; nothing published to /joint_states before."""
    from sensor_msgs.msg import JointState

    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv

    proc, peer = planner
    robot, scene = models

    def code(req, expect: Status, fragment: str = ""):
        resp = peer.call(req)
        assert resp.result_code == expect, (Status(resp.result_code).name, resp.message)
        assert fragment in resp.message, resp.message
        return resp

    # 0. a good prm request first: the roadmap it leaves must not shrink
    first = code(make_request(start=START, planner="prm", seed=1, time_limit=60.0), Status.SUCCESS)
    assert first.roadmap_nodes > 0
    n_nodes = first.roadmap_nodes

    rrt = dict(planner="fov_rrt", time_limit=20.0)
    code(make_request(**rrt), Status.NO_START_STATE, "no /joint_states")
    code(make_request(center=(math.nan, 1.0, 1.0), start=START, **rrt), Status.INVALID_TARGET, "not finite")
    code(make_request(center=(3.0, math.inf, 1.0), start=START, **rrt), Status.INVALID_TARGET, "not finite")
    code(make_request(radius=0.0, start=START, **rrt), Status.INVALID_TARGET, "radius")
    code(make_request(radius=-0.5, start=START, **rrt), Status.INVALID_TARGET, "radius")
    code(make_request(radius=50.0, start=START, **rrt), Status.INVALID_TARGET, "absurdly large")

    def with_cloud(cloud):
        req = make_request(start=START, **rrt)
        req.target_cloud = cloud
        return req

    code(with_cloud(conv.cloud_from_points(np.zeros((0, 3)))), Status.INVALID_POINT_CLOUD, "empty")
    code(with_cloud(conv.cloud_from_points(np.full((100, 3), np.nan))), Status.INVALID_POINT_CLOUD,
         "no finite point")
    wrong = conv.cloud_from_points(np.array([[3.6, 1.5, 0.8], [3.7, 1.5, 0.8]]))
    wrong.fields[2].name = "intensity"
    code(with_cloud(wrong), Status.INVALID_POINT_CLOUD, "'z'")
    code(with_cloud(conv.cloud_from_points(np.array([[3.6, 1.5, 0.8]]), frame_id="zed_camera_link")),
         Status.FRAME_MISMATCH, "zed_camera_link")
    code(make_request(frame="base_link", start=START, **rrt), Status.FRAME_MISMATCH, "'base_link'")
    code(make_request(center=(10.0, 0.0, 1.0), start=START, **rrt), Status.TARGET_OUTSIDE_WORKSPACE, "workspace")
    code(make_request(center=(0.0, 0.0, 1.0), start=START, **rrt), Status.TARGET_IN_COLLISION, "obstacle")
    in_wall = START.copy()
    in_wall[0] = 2.2  # the base box inside the windows room's east wall
    code(make_request(start=in_wall, **rrt), Status.START_STATE_IN_COLLISION, "collision")
    far_out = START.copy()
    far_out[3] = 10.0  # shoulder_pan limits are +-2 pi
    code(make_request(start=far_out, **rrt), Status.START_STATE_OUT_OF_BOUNDS, "shoulder_pan_joint")
    code(make_request(start=START, planner="astar"), Status.UNKNOWN_PLANNER, "astar")
    for alpha in (1.5, -0.2, math.nan):
        code(make_request(start=START, min_visible_fraction=alpha, planner="fov_rrt"), Status.INVALID_ALPHA)
    code(make_request(start=START, planner="fov_rrt", time_limit=-1.0), Status.INVALID_TIME_LIMIT)
    bad_start = make_request(start=START, **rrt)
    bad_start.start_state.position = list(START[:8])
    code(bad_start, Status.INVALID_JOINT_STATE, "9 names but 8 positions")

    # /joint_states: missing joints, then mismatched arrays (the messages cross processes: retry until seen)
    js_pub = peer.publisher(JointState, "/joint_states")
    assert wait_until(lambda: js_pub.get_subscription_count() >= 1, DISCOVERY), "node's /joint_states not matched"

    def after_publish(msg, expect: Status, previous: set, fragment: str = ""):
        deadline = time.monotonic() + 15.0
        while True:
            js_pub.publish(msg)
            time.sleep(0.1)
            resp = peer.call(make_request(**rrt))
            if resp.result_code == expect or time.monotonic() > deadline:
                break
            assert resp.result_code in previous, (Status(resp.result_code).name, resp.message)
        assert resp.result_code == expect, (Status(resp.result_code).name, resp.message)
        assert fragment in resp.message, resp.message
        return resp

    after_publish(JointState(name=list(UR[:5]), position=list(START[3:8])), Status.INVALID_JOINT_STATE,
                  {Status.NO_START_STATE}, "lacks joint wrist_3_joint")
    after_publish(JointState(name=list(MOBILE), position=list(START[:7])), Status.INVALID_JOINT_STATE,
                  {Status.INVALID_JOINT_STATE}, "9 names but 7 positions")
    assert proc.alive()

    # good requests afterwards: arm-only /joint_states -> the scene's start base; a full state -> used as is
    resp = after_publish(JointState(name=list(UR), position=list(START[3:])), Status.SUCCESS,
                         {Status.INVALID_JOINT_STATE}, "scene's start state")
    check_trajectory(resp, robot, scene, START, SIDE_TARGET, 0.1)
    moved = START.copy()
    moved[1] = -0.4
    resp = after_publish(JointState(name=list(MOBILE), position=list(moved)), Status.SUCCESS, {Status.SUCCESS})
    deadline = time.monotonic() + 10.0
    while not np.allclose(conv.trajectory_from_msg(resp.trajectory, joint_names=MOBILE)[1][0], moved):
        assert time.monotonic() < deadline, "the full /joint_states was not used"
        resp = peer.call(make_request(**rrt))
    check_trajectory(resp, robot, scene, moved, SIDE_TARGET, 0.1)
    # a start a hair outside the limits is clamped: base_yaw = pi + 5e-4 (upper limit pi)
    hair = START.copy()
    hair[2] = math.pi + 5e-4
    resp = code(make_request(start=hair, **rrt), Status.SUCCESS)
    check_trajectory(resp, robot, scene, hair, SIDE_TARGET, 0.1)
    # and the roadmap survived everything
    last = code(make_request(start=START, planner="prm", seed=2, time_limit=60.0), Status.SUCCESS)
    assert last.roadmap_nodes >= n_nodes
    assert proc.alive()
    out = proc.output()
    assert "Traceback" not in out, out
