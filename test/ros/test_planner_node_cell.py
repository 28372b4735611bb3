"""planner_node in ur5_cell (fixed UR5): a verified plan over DDS, execute to the driver's topic (no prefix), and the
`vistamp-call` command line against the same running node."""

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


def test_verified_plan_and_execute_ur5_cell(planner, models):
    from trajectory_msgs.msg import JointTrajectory

    from vistamp_ros.ros import conversions as conv

    proc, peer = planner
    robot, scene = models
    driver = peer.collector(JointTrajectory, H.DRIVER_TOPIC)
    assert H.wait_until(lambda: driver.sub.get_publisher_count() >= 1, H.DISCOVERY)
    req = H.make_request(center=TABLE_TARGET, start=HOME, names=H.UR, planner="fov_rrt", seed=1, time_limit=30.0,
                         execute=True)
    resp = peer.call(req)
    times, pos, goal = H.check_trajectory(resp, robot, scene, HOME, TABLE_TARGET, 0.1, vel_scale=0.3)
    assert len(resp.goal_state.name) == 6
    assert H.wait_until(lambda: driver.count() >= 1, 10.0), "the driver stand-in received nothing"
    msg = driver.snapshot()[-1]
    assert list(msg.joint_names) == list(H.UR)
    d_times, d_pos, _ = conv.trajectory_from_msg(msg, joint_names=H.UR)
    assert d_times[0] == 0.0 and np.all(np.diff(d_times) > 0)
    np.testing.assert_allclose(d_pos, pos, atol=1e-12)
    np.testing.assert_allclose(d_pos[0], HOME, atol=1e-12)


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
