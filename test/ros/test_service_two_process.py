"""plan_to_illuminate across two processes over DDS on loopback: a test server (vistamp_ros.ros.selftest --serve)
in a subprocess, this test process as the client with its own rclpy context and a leased ROS_DOMAIN_ID."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from vistamp_msgs.srv import PlanToIlluminate

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.status import Status
from vistamp_ros.ros import conversions as conv
from vistamp_ros.ros.selftest import DISCOVERY_TIMEOUT, PlanClient, ServerProcess

pytestmark = pytest.mark.ros

UR = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")


@pytest.fixture
def server(ros_env, tmp_path):
    proc = ServerProcess.start(ros_env.env, lifetime=120.0, log_dir=str(tmp_path))
    try:
        yield proc
    finally:
        proc.stop()
        assert proc.proc.poll() is not None, "server process survived stop()"


@pytest.fixture
def client(ros_env, server):
    c = PlanClient(domain_id=ros_env.domain_id, name="test_plan_client")
    try:
        assert c.context.get_domain_id() == ros_env.domain_id
        if not c.wait_for_service(DISCOVERY_TIMEOUT):
            pytest.fail(f"/plan_to_illuminate not found within {DISCOVERY_TIMEOUT} s on domain "
                        f"{ros_env.domain_id}; server exit {server.proc.poll()}, output:\n{server.output()}")
        yield c
    finally:
        c.close()


def _request(center=(1.0, 0.5, 0.6), radius=0.1, frame="world", **kw):
    req = PlanToIlluminate.Request(**kw)
    req.target = conv.sphere_to_msg(Sphere(center, radius), frame_id=frame)
    return req


def test_round_trip(client, server):
    resp = client.call(_request(planner="fov_rrt", seed=3))
    assert resp.result_code == PlanToIlluminate.Response.SUCCESS == Status.SUCCESS
    assert resp.planner == "fov_rrt"
    assert resp.planned_target.header.frame_id == "world"
    got = conv.sphere_from_msg(resp.planned_target)
    np.testing.assert_array_equal(got.center, [1.0, 0.5, 0.6])
    assert got.radius == 0.1
    assert resp.planning_time >= 0.0
    assert "READY" in server.output()  # it really was the subprocess that answered

    # defaults and failures through the same server
    assert client.call(_request()).planner == "fov_prm"
    bad = client.call(_request(radius=0.0))
    assert bad.result_code == Status.INVALID_TARGET
    assert "radius" in bad.message
    assert client.call(_request(radius=-1.0)).result_code == Status.INVALID_TARGET
    assert client.call(_request(center=(np.nan, 0, 0))).result_code == Status.INVALID_TARGET
    assert client.call(_request(frame="camera")).result_code == Status.FRAME_TRANSFORM_FAILURE
    assert client.call(_request(planner="astar")).result_code == Status.UNKNOWN_PLANNER
    assert client.call(_request(min_visible_fraction=1.5)).result_code == Status.INVALID_ALPHA
    assert client.call(_request(time_limit=-2.0)).result_code == Status.INVALID_TIME_LIMIT


def test_cloud_and_joint_state_cross_processes(client):
    rng = np.random.default_rng(5)
    pts = np.array([0.5, 0.2, 1.0]) + rng.uniform(-0.1, 0.1, size=(20000, 3))
    pts[::100] = np.nan  # dropped by the server
    req = _request(radius=0.0)  # ignored: the cloud wins
    req.target_cloud = conv.cloud_from_points(pts, frame_id="world", dtype=np.float64)
    shuffled = [4, 0, 2, 5, 1, 3]
    q = np.linspace(-1.0, 1.0, 6)
    req.start_state = JointState(name=[UR[i] for i in shuffled], position=[q[i] for i in shuffled])
    resp = client.call(req)
    assert resp.result_code == Status.SUCCESS, resp.message
    assert "cloud of 19800 points" in resp.message
    ball = conv.sphere_from_msg(resp.planned_target)
    finite = pts[np.isfinite(pts).all(axis=1)]
    assert np.linalg.norm(finite - ball.center, axis=1).max() <= ball.radius + 1e-12
    assert conv.joint_state_to_config(resp.goal_state, UR).tolist() == q.tolist()
    _, positions, names = conv.trajectory_from_msg(resp.trajectory, joint_names=UR)
    assert positions[-1].tolist() == q.tolist()

    broken = _request()
    broken.target_cloud = conv.cloud_from_points(pts)
    broken.target_cloud.fields = broken.target_cloud.fields[:2]
    resp = client.call(broken)
    assert resp.result_code == Status.INVALID_POINT_CLOUD
    assert "no 'z' field" in resp.message

    bad_joints = _request()
    bad_joints.start_state = JointState(name=list(UR), position=[0.0] * 5)
    resp = client.call(bad_joints)
    assert resp.result_code == Status.INVALID_JOINT_STATE
    assert "6 names but 5 positions" in resp.message


def test_other_domain_does_not_see_the_server(ros_env, server):
    """The domain id isolates runs: a client on another leased domain must not find this server."""
    from vistamp_ros.ros.selftest import DomainLease

    with DomainLease(exclude=(ros_env.domain_id,)) as other:
        with PlanClient(domain_id=other.domain_id, name="test_other_domain") as c:
            # Positive control first, on the server's domain, so a failure below is not just slow discovery.
            with PlanClient(domain_id=ros_env.domain_id, name="test_same_domain") as same:
                assert same.wait_for_service(DISCOVERY_TIMEOUT), server.output()
            assert not c.wait_for_service(2.0)


def test_selftest_console_script(ros_env, venv_python):
    """`vistamp-selftest` (what `make demo` runs for now) passes end to end."""
    out = subprocess.run([venv_python, "-m", "vistamp_ros.ros.selftest", "--timeout", "15"], env=ros_env.env,
                         stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "vistamp-selftest: PASSED" in out.stdout
    assert out.stdout.count("[ok]") == 5
