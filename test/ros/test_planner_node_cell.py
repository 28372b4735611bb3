"""planner_node in ur5_cell (fixed UR5): a verified plan over DDS and the `vistamp-call` command line against the same
running node."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from ros import helpers as H


pytestmark = pytest.mark.ros

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])  # the scene's start state: wrist pointing down
TABLE_TARGET = (0.55, 0.0, 0.85)  # on the table in front of the robot: the beam must turn up and forward
START_JSON = json.dumps(dict(zip(H.UR, HOME.tolist())))


@pytest.fixture(scope="module")
def models():
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    return load_robot("ur5_fixed"), load_scene("ur5_cell")


@pytest.fixture(scope="module")
def planner(ros, tmp_path_factory):
    d = tmp_path_factory.mktemp("planner_ur5_cell")
    params = {"scene": "ur5_cell", "robot": "ur5_fixed", "cache_dir": str(d / "cache"), "autosave_period": 0.0,
              "prebuild": False, "velocity_scale": 0.3, "acceleration_scale": 0.3}
    proc, peer = H.start_and_connect(ros, d / "planner.log", params, "test_planner_ur5_cell")
    try:
        yield proc, peer
    finally:
        peer.close()
        assert proc.terminate() == 0, proc.output()


def test_verified_plan_ur5_cell(planner, models):
    """Planning only (execution against the simulated controller: test_planner_node_execution.py)."""
    proc, peer = planner
    robot, scene = models
    req = H.make_request(center=TABLE_TARGET, start=HOME, names=H.UR, planner="fov_rrt", seed=1, time_limit=30.0)
    resp = peer.call(req)
    H.check_trajectory(resp, robot, scene, HOME, TABLE_TARGET, 0.1, vel_scale=0.3)
    assert len(resp.goal_state.name) == 6
    assert resp.trajectory_method in ("blended", "stop_at_waypoints") and resp.execution_time == 0.0
    for point in resp.trajectory.points:
        assert len(point.velocities) == len(point.accelerations) == 6
    assert max(np.abs(point.velocities).max() for point in resp.trajectory.points) <= np.pi * 0.3 + 1e-9


def test_execute_is_refused_while_execution_is_disabled(planner):
    """The node's default (execution_enabled false): refused at once, before planning, nothing sent."""
    from trajectory_msgs.msg import JointTrajectory

    from vistamp_ros.planning.status import Status

    proc, peer = planner
    driver = peer.collector(JointTrajectory, H.DRIVER_TOPIC)
    req = H.make_request(center=TABLE_TARGET, start=HOME, names=H.UR, planner="fov_rrt", seed=1, time_limit=30.0,
                         execute=True)
    resp = peer.call(req)
    assert resp.result_code == Status.EXECUTION_DISABLED, resp.message
    assert "execution_enabled" in resp.message and resp.planning_time < 1.0
    assert len(resp.trajectory.points) == 0 and driver.count() == 0


def _call(ros, *args, timeout=120):
    return subprocess.run([sys.executable, "-m", "vistamp_ros.ros.call", *args], env=ros.env,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout)


def test_vistamp_call_success_failure_and_cloud(planner, ros, tmp_path):
    out = _call(ros, "--center", *map(str, TABLE_TARGET), "--radius", "0.1", "--planner", "fov_rrt",
                "--start-json", START_JSON, "--time-limit", "30", "--seed", "4")
    assert out.returncode == 0, out.stdout + out.stderr
    assert "result: SUCCESS (1)" in out.stdout
    for line in ("planning time:", "path length:", "visible fraction:", "trajectory points:", "message: verified"):
        assert line in out.stdout, out.stdout
    n_points = int(out.stdout.split("trajectory points:")[1].split()[0])
    assert n_points >= 2

    out = _call(ros, "--center", "0.55", "0", "0.85", "--radius", "-1", "--planner", "fov_rrt",
                "--start-json", START_JSON)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "result: INVALID_TARGET (-16)" in out.stdout

    rng = np.random.default_rng(0)
    pts = np.array(TABLE_TARGET) + rng.uniform(-0.05, 0.05, size=(300, 3))
    np.save(tmp_path / "pts.npy", pts)
    out = _call(ros, "--cloud-file", str(tmp_path / "pts.npy"), "--planner", "fov_rrt", "--start-json", START_JSON,
                "--time-limit", "30", "--json")
    assert out.returncode == 0, out.stdout + out.stderr
    answer = json.loads(out.stdout)
    assert answer["result"] == "SUCCESS" and "cloud of 300 points" in answer["message"]
    assert answer["trajectory_points"] >= 2 and 0.75 <= answer["visible_fraction"] <= 1.0

    # no start state given and none on /joint_states: the node's code, exit 1
    out = _call(ros, "--center", *map(str, TABLE_TARGET), "--planner", "fov_rrt")
    assert out.returncode == 1 and "NO_START_STATE" in out.stdout, out.stdout + out.stderr


def test_vistamp_call_without_a_service_exits_3(tmp_path):
    from vistamp_ros.ros.selftest import DomainLease, ros_env

    with DomainLease() as empty:
        out = subprocess.run([sys.executable, "-m", "vistamp_ros.ros.call", "--center", "1", "0", "1",
                              "--timeout", "2"], env=ros_env(empty.domain_id), stdin=subprocess.DEVNULL,
                             capture_output=True, text=True, timeout=60)
    assert out.returncode == 3, out.stdout + out.stderr
    assert "not available within 2 s" in out.stderr


def _set(peer, atomically=False, **values):
    """set_parameters (or set_parameters_atomically) on /planner_node over DDS: the SetParametersResult list (one
    per parameter; atomically: one for all)."""
    import threading

    from rcl_interfaces.srv import SetParameters, SetParametersAtomically
    from rclpy.parameter import Parameter

    kind, name = ((SetParametersAtomically, "set_parameters_atomically") if atomically
                  else (SetParameters, "set_parameters"))
    client = peer.node.create_client(kind, f"/planner_node/{name}")
    try:
        assert client.wait_for_service(timeout_sec=H.DISCOVERY)
        request = kind.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        assert done.wait(30.0), f"no answer from {name}"
        answer = future.result()
        return [answer.result] if atomically else list(answer.results)
    finally:
        peer.node.destroy_client(client)


def test_parameters_read_only_refused_live_ones_checked_and_applied(planner):
    proc, peer = planner
    req = dict(center=TABLE_TARGET, start=HOME, names=H.UR, planner="fov_rrt", seed=1, time_limit=30.0)
    slow = peer.call(H.make_request(**req))
    assert slow.result_code == 1, slow.message
    for name, value, fragment in (("scene", "double_room", "read-only"), ("planning_frame", "map", "read-only"),
                                  ("max_time_limit", 1e9, "read-only"), ("velocity_scale", 5.0, "(0, 1]"),
                                  ("default_time_limit", -5.0, "time limit"), ("default_alpha", "abc", "number"),
                                  ("default_planner", "astar", "not one of"), ("use_sim_time", True, "system clock")):
        [result] = _set(peer, **{name: value})
        assert not result.successful and fragment in result.reason, (name, result.reason)
    # the live ones take effect for the next request: faster scales give a shorter trajectory of the same path
    [ok] = _set(peer, atomically=True, velocity_scale=0.9, acceleration_scale=0.9)
    assert ok.successful, ok.reason
    fast = peer.call(H.make_request(**req))
    assert fast.result_code == 1, fast.message

    def duration(resp):
        t = resp.trajectory.points[-1].time_from_start
        return t.sec + 1e-9 * t.nanosec

    assert duration(fast) < 0.6 * duration(slow)
    [ok] = _set(peer, default_planner="fov_rrt")
    assert ok.successful
    answer = peer.call(H.make_request(**{**req, "planner": ""}))
    assert answer.planner == "fov_rrt" and answer.result_code == 1, answer.message
    # an atomic call with one bad value changes nothing: the good one stays out too
    [refused] = _set(peer, atomically=True, velocity_scale=0.5, acceleration_scale=7.0)
    assert not refused.successful and "acceleration_scale" in refused.reason
    again = peer.call(H.make_request(**req))
    assert abs(duration(again) - duration(fast)) < 1e-6


def test_a_target_in_the_camera_frame_is_planned_in_the_world_frame(planner, ros, tmp_path):
    from scipy.spatial.transform import Rotation

    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv
    from vistamp_ros.ros.processes import LoggedProcess

    proc, peer = planner
    cam = np.eye(4)
    cam[:3, :3] = Rotation.from_euler("xyz", [0.0, 0.7, 0.0]).as_matrix()
    cam[:3, 3] = [-0.6, 0.0, 1.9]
    in_cam = np.linalg.solve(cam, np.r_[TABLE_TARGET, 1.0])[:3]
    req = dict(start=HOME, names=H.UR, planner="fov_rrt", seed=1, time_limit=30.0)
    # no transform yet: refused at once, both frames named
    missing = peer.call(H.make_request(center=in_cam, frame="zed_left_camera_frame", **req))
    assert missing.result_code == Status.FRAME_TRANSFORM_FAILURE
    assert "'zed_left_camera_frame'" in missing.message and "'world'" in missing.message
    static_tf = LoggedProcess([sys.executable, "-m", "vistamp_ros.ros.static_tf", "--parent", "world", "--child",
                               "zed_left_camera_frame", "--xyz", "-0.6", "0", "1.9", "--rpy", "0", "0.7", "0"],
                              ros.env, tmp_path / "static_tf.log")
    try:
        resp = None
        for _ in range(20):  # until /tf_static has reached the node (discovery)
            resp = peer.call(H.make_request(center=in_cam, frame="zed_left_camera_frame", **req))
            if resp.result_code != Status.FRAME_TRANSFORM_FAILURE:
                break
        assert resp.result_code == Status.SUCCESS, resp.message
        got = conv.sphere_from_msg(resp.planned_target, expected_frame="world")
        np.testing.assert_allclose(got.center, TABLE_TARGET, atol=1e-9)
        world = peer.call(H.make_request(center=TABLE_TARGET, **req))
        assert world.result_code == Status.SUCCESS and abs(world.visible_fraction - resp.visible_fraction) < 0.05
    finally:
        static_tf.proc.terminate()
        static_tf.proc.wait(timeout=20)
