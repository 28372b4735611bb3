"""planner_node in a subprocess over DDS on loopback, double_room (UR5 on a mobile base): verified plans, the UR
driver's topic, markers, and every kind of bad input against ONE running node.

The harness (`Peer`, `PlannerProcess`, `check_trajectory`, ...) is in helpers.py, shared with the other test/ros
modules.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from ros.helpers import (
    DISCOVERY,
    DRIVER_TOPIC,
    FULL_PLAN_TOPIC,
    MARKER_TOPIC,
    MOBILE,
    SIDE_TARGET,
    START,
    UR,
    check_trajectory,
    joint_states_published,
    make_request,
    start_and_connect,
    wait_until,
)

pytestmark = pytest.mark.ros
BASE_TOPIC = "/base_controller/joint_trajectory"


# --------------------------------------------------------------------------------------------------- fixtures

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
              "prebuild": False, "driver_joint_prefix": "ur_", "default_time_limit": 30.0,
              "execution_interface": "topic", "base_controller": BASE_TOPIC, "execution_enabled": True}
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


def test_the_ompl_peers_are_planners_of_the_node(planner, models):
    """An operator may pick OMPL's RRTConnect (without the paper, or fed by FOV-RRT-Connect's goal samplers): the
    same service, a verified trajectory to a view of the target."""
    proc, peer = planner
    robot, scene = models
    for name in ("ompl_rrtconnect", "ompl_shell"):
        resp = peer.call(make_request(start=START, planner=name, seed=1, time_limit=30.0))
        check_trajectory(resp, robot, scene, START, SIDE_TARGET, 0.1)
        assert resp.planner == name
    assert proc.alive()


def test_every_bad_input_gets_its_code_and_the_node_keeps_serving(planner, models):
    """All the bad inputs against the same node, then good requests; nothing published to /joint_states before."""
    from sensor_msgs.msg import JointState

    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv

    proc, peer = planner
    robot, scene = models

    from vistamp_ros.planning.status import error_source

    def code(req, expect: Status, fragment: str = ""):
        resp = peer.call(req)
        assert resp.result_code == expect, (Status(resp.result_code).name, resp.message)
        assert fragment in resp.message, resp.message
        assert resp.error_source == error_source(expect, resp.planner), resp.error_source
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
         Status.FRAME_TRANSFORM_FAILURE, "zed_camera_link")
    code(make_request(frame="base_link", start=START, **rrt), Status.FRAME_TRANSFORM_FAILURE, "'base_link'")
    code(make_request(center=(10.0, 0.0, 1.0), start=START, **rrt), Status.TARGET_OUTSIDE_WORKSPACE, "workspace")
    code(make_request(center=(0.0, 0.0, 1.0), start=START, **rrt), Status.TARGET_IN_COLLISION, "obstacle")
    lo, hi = (np.asarray(v, dtype=float) for v in scene.boxes[scene.box_names.index("wall_mid")])
    half_hidden = (hi[0] + 0.04, 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]))  # a third of the ball in the wall
    code(make_request(center=half_hidden, radius=0.16, start=START, **rrt), Status.TARGET_NOT_VISIBLE,
         "of the target lies outside obstacles")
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
    code(make_request(start=START, planner="fov_rrt", time_limit=5e-324), Status.INVALID_TIME_LIMIT, "[0.01,")
    code(make_request(radius=5e-324, start=START, **rrt), Status.INVALID_TARGET, ">= 0.001 m")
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


def test_execute_sends_the_arm_and_the_base_to_their_topics_with_one_start_stamp(planner, models):
    """The topic interface (controllers without an action server): the six prefixed arm joints to the arm's topic,
    the base joints to base_controller, one header stamp (they start together), after the start check against
    /joint_states (published here, fresh)."""
    from trajectory_msgs.msg import JointTrajectory
    from visualization_msgs.msg import Marker, MarkerArray

    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv

    proc, peer = planner
    robot, scene = models
    driver = peer.collector(JointTrajectory, DRIVER_TOPIC)
    base = peer.collector(JointTrajectory, BASE_TOPIC)
    full = peer.collector(JointTrajectory, FULL_PLAN_TOPIC, latched=True)
    markers = peer.collector(MarkerArray, MARKER_TOPIC, latched=True)
    assert wait_until(lambda: driver.sub.get_publisher_count() >= 1 and full.sub.get_publisher_count() >= 1
                      and base.sub.get_publisher_count() >= 1, DISCOVERY), "trajectory publishers not discovered"
    ros_names = [*("base_x", "base_y", "base_yaw"), *("ur_" + n for n in UR)]
    with joint_states_published(peer, ros_names, START):
        # a shuffled start state with an extra joint: read by name
        order = [4, 0, 8, 2, 6, 1, 3, 7, 5]
        req = make_request(start=[START[i] for i in order] + [0.3], names=[MOBILE[i] for i in order] + ["gripper"],
                           planner="fov_rrt", seed=2, time_limit=30.0, execute=True)
        resp = peer.call(req)
    times, pos, goal = check_trajectory(resp, robot, scene, START, SIDE_TARGET, 0.1)
    assert "executed: sent to" in resp.message, resp.message
    assert wait_until(lambda: driver.count() >= 1 and full.count() >= 1 and base.count() >= 1, 10.0)
    msg, base_msg = driver.snapshot()[-1], base.snapshot()[-1]
    assert list(msg.joint_names) == ["ur_" + n for n in UR]
    assert list(base_msg.joint_names) == ["base_x", "base_y", "base_yaw"]
    assert msg.header.stamp == base_msg.header.stamp and msg.header.stamp.sec > 0
    d_times, d_pos, _ = conv.trajectory_from_msg(msg, joint_names=UR, prefix="ur_")
    b_times, b_pos, _ = conv.trajectory_from_msg(base_msg, joint_names=("base_x", "base_y", "base_yaw"))
    assert np.all(np.diff(d_times) > 0) and d_times[0] == 0.0
    np.testing.assert_allclose(d_times, times, atol=1e-9)
    np.testing.assert_allclose(b_times, times, atol=1e-9)
    np.testing.assert_allclose(d_pos, pos[:, 3:], atol=1e-12)
    np.testing.assert_allclose(b_pos, pos[:, :3], atol=1e-12)
    np.testing.assert_allclose(d_pos[-1], goal[3:], atol=1e-12)
    f_times, f_pos, _ = conv.trajectory_from_msg(full.snapshot()[-1], joint_names=MOBILE)
    np.testing.assert_allclose(f_pos, pos, atol=1e-12)
    assert wait_until(lambda: markers.count() >= 1, 10.0)
    kinds = {m.type for m in markers.snapshot()[-1].markers if m.action == Marker.ADD}
    assert {Marker.SPHERE, Marker.TRIANGLE_LIST, Marker.LINE_STRIP} <= kinds
    # without execute nothing more goes to the controllers; with execute but no fresh /joint_states: refused
    n = driver.count()
    assert peer.call(make_request(start=START, planner="fov_rrt", seed=3, time_limit=30.0)).result_code == 1
    time.sleep(0.6)
    stale = peer.call(make_request(start=START, planner="fov_rrt", seed=3, time_limit=30.0, execute=True))
    assert stale.result_code == Status.ROBOT_STATE_STALE, stale.message
    assert driver.count() == n and base.count() == 1


def test_a_plan_moving_the_base_is_not_executed_without_a_base_controller(tmp_path, models):
    """A second node, without base_controller, on a domain of its own (the module's node serves the same service
    name): the arm must not move alone (nothing on the arm's topic)."""
    from trajectory_msgs.msg import JointTrajectory

    from ros.helpers import ModuleRos
    from vistamp_ros.planning.status import Status

    robot, scene = models
    params = {"scene": "double_room", "robot": "ur5_mobile", "cache_dir": str(tmp_path / "cache"),
              "autosave_period": 0.0, "execution_interface": "topic", "default_time_limit": 30.0,
              "execution_enabled": True}
    ros = ModuleRos()
    proc, peer = start_and_connect(ros, tmp_path / "planner.log", params, "test_no_base_controller")
    try:
        driver = peer.collector(JointTrajectory, DRIVER_TOPIC)
        with joint_states_published(peer, MOBILE, START):
            resp = peer.call(make_request(start=START, planner="fov_rrt", seed=2, time_limit=30.0, execute=True))
        times, pos, _goal = check_trajectory_or_refusal(resp)
        assert resp.result_code == Status.BASE_NOT_CONFIGURED, resp.message
        assert np.ptp(pos[:, :3], axis=0).max() > 1e-6, "this plan was expected to move the base"
        assert "base_controller" in resp.message and "nothing was sent" in resp.message
        time.sleep(0.5)
        assert driver.count() == 0
    finally:
        peer.close()
        code = proc.terminate()
        ros.close()
        assert code == 0, proc.output()


def check_trajectory_or_refusal(resp):
    """The planned trajectory a refused execution still carries."""
    from vistamp_ros.ros import conversions as conv

    times, pos, _ = conv.trajectory_from_msg(resp.trajectory, joint_names=MOBILE)
    assert len(times) >= 2
    return times, pos, pos[-1]
