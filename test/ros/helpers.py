"""Shared harness of the multi-process ROS tests (test/ros/test_*.py, imported as `from ros import helpers as H`):
a module-scoped ROS domain (`ModuleRos`), this process's peer node (`Peer`), a node subprocess with its output in a
file (`PlannerProcess`), `start_and_connect`, `wait_until`, plan requests and the trajectory checks."""

from __future__ import annotations

import contextlib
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

from vistamp_ros.ros.background import BackgroundNode
from vistamp_ros.ros.processes import LoggedProcess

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


class Peer(BackgroundNode):
    """This test process's node (own context on the module's domain), spun in a background thread, with a client of
    /plan_to_illuminate."""

    def __init__(self, domain_id: int, name: str):
        super().__init__(domain_id, name, num_threads=3)

    def setup(self):
        from vistamp_msgs.srv import PlanToIlluminate

        self.client = self.node.create_client(PlanToIlluminate, "/plan_to_illuminate")

    def wait_for_service(self, timeout: float = DISCOVERY) -> bool:
        return self.client.wait_for_service(timeout_sec=timeout)

    def call(self, request, timeout: float = 60.0, client=None):
        """The answer of ``client`` (default: /plan_to_illuminate's) to ``request``; TimeoutError without one."""
        client = client or self.client
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            client.remove_pending_request(future)
            raise TimeoutError(f"no answer from {client.srv_name} within {timeout} s")
        return future.result()

    def call_async(self, request):
        return self.client.call_async(request)

    def publisher(self, msg_type, topic: str):
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        return self.node.create_publisher(msg_type, topic, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))

    def collector(self, msg_type, topic: str, latched: bool = False) -> Collector:
        return Collector(self.node, msg_type, topic, latched)


@contextlib.contextmanager
def joint_states_published(peer, names, positions, period: float = 0.02):
    """Publish a JointState (names, positions) on /joint_states every ``period`` s from ``peer`` while the block
    runs, starting only once the node's subscription is matched and a few messages have gone out (a request sent
    at once could reach the node before any of them)."""
    from sensor_msgs.msg import JointState

    pub = peer.publisher(JointState, "/joint_states")
    assert wait_until(lambda: pub.get_subscription_count() >= 1, DISCOVERY), "the node's /joint_states not matched"
    msg = JointState(name=list(names), position=[float(v) for v in positions])
    timer = peer.node.create_timer(period, lambda: pub.publish(msg))
    try:
        time.sleep(10 * period)
        yield pub
    finally:
        timer.cancel()


def ros_args(params: dict) -> list[str]:
    """["--ros-args", "-p", "name:=value", ...]: bools as true/false, lists and tuples as [a, b]."""
    args = ["--ros-args"]
    for k, v in params.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        elif isinstance(v, (list, tuple)):
            v = "[" + ", ".join(str(x) for x in v) + "]"
        args += ["-p", f"{k}:={v}"]
    return args


class PlannerProcess(LoggedProcess):
    """`python -m vistamp_ros.ros.planner_node --ros-args -p ...` (or another module) with its output in a file."""

    def __init__(self, env: dict, log_path: Path, params: dict | None = None, module="vistamp_ros.ros.planner_node",
                 args: list[str] | None = None):
        super().__init__([sys.executable, "-m", module, *(args or []), *(ros_args(params) if params else [])], env,
                         log_path)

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
    # + start-up: imports, robot model, numba caches (a fresh clone compiles them; under CI's two busy workers a
    # calibrated UR10e node took over 45 s, 25 s alone)
    if not peer.wait_for_service(DISCOVERY + 90.0):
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
