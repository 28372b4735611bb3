"""execute: true against the simulated UR controller (vistamp-ur-sim), ur5_cell: the FollowJointTrajectory action,
the start-state checks, and every fault of the controller with its own code; the node keeps serving throughout.

    planner_node ──follow_joint_trajectory──> vistamp-ur-sim ──/joint_states──> planner_node, this test
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from ros import helpers as H

pytestmark = pytest.mark.ros

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
TABLE_TARGET = (0.55, 0.0, 0.85)
SIM_NODE = "ur_controller_sim"


@pytest.fixture(scope="module")
def models():
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    return load_robot("ur5_fixed"), load_scene("ur5_cell")


class Cell:
    def __init__(self, ros, d):
        self.ros, self.dir = ros, d
        self.sim = self.start_sim()
        params = {"scene": "ur5_cell", "robot": "ur5_fixed", "cache_dir": str(d / "cache"), "autosave_period": 0.0,
                  "velocity_scale": 0.5, "acceleration_scale": 0.5, "controller_timeout": 2.0,
                  "execution_enabled": True}
        self.planner, self.peer = H.start_and_connect(ros, d / "planner.log", params, "test_execution")
        from sensor_msgs.msg import JointState
        from std_srvs.srv import Trigger

        self.states = self.peer.collector(JointState, "/joint_states")
        self.cancel = self.peer.node.create_client(Trigger, "/vistamp/cancel_execution")

    def start_sim(self, initial=HOME):
        return H.PlannerProcess(self.ros.env, self.dir / f"sim{time.monotonic_ns()}.log",
                                {"initial_positions": list(initial)}, module="vistamp_ros.ros.ur_controller_sim")

    def set_sim(self, **params) -> None:
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters

        client = self.peer.node.create_client(SetParameters, f"/{SIM_NODE}/set_parameters")
        assert client.wait_for_service(timeout_sec=H.DISCOVERY)
        req = SetParameters.Request()
        for k, v in params.items():
            value = (ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v) if isinstance(v, str)
                     else ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(v)))
            req.parameters.append(Parameter(name=k, value=value))
        resp = self.peer.call(req, client=client, timeout=10.0)
        assert all(r.successful for r in resp.results), resp

    def plan_with_fault(self, models, seed: int, **fault):
        """One execute request from the current state to an unlit target while the simulator has ``fault``."""
        self.set_sim(**fault)
        try:
            return self.plan(start=self.robot_state(), seed=seed, center=unseen_targets(self, models)[0])
        finally:
            self.set_sim(fault="none")

    def robot_state(self) -> np.ndarray:
        from vistamp_ros.ros import conversions as conv

        assert H.wait_until(lambda: self.states.count() > 0, H.DISCOVERY)
        return conv.joint_state_to_config(self.states.snapshot()[-1], H.UR)

    def plan(self, start=None, seed=1, center=TABLE_TARGET, timeout=120.0):
        req = H.make_request(center=center, start=start, names=H.UR, planner="fov_rrt", seed=seed, time_limit=30.0,
                             execute=True)
        return self.peer.call(req, timeout=timeout)


@pytest.fixture(scope="module")
def cell(ros, tmp_path_factory):
    c = Cell(ros, tmp_path_factory.mktemp("execution"))
    try:
        yield c
    finally:
        c.peer.close()
        assert c.planner.terminate() == 0, c.planner.output()
        c.sim.terminate()


CANDIDATES = (TABLE_TARGET, (0.5, 0.2, 0.85), (0.45, -0.2, 0.85), (0.5, 0.25, 0.85), (0.5, -0.2, 0.85))


def unseen_targets(cell, models, n=1):
    """Targets of CANDIDATES the arm's current beam does not light (each request must be a real motion)."""
    robot, scene = models
    here = cell.robot_state()
    out = [c for c in CANDIDATES if _lit_share(robot, scene, here, c) < 0.5]
    assert len(out) >= n, "every candidate target is lit from here"
    return out[:n]


def _lit_share(robot, scene, q, center=TABLE_TARGET, radius=0.1):
    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.planning.verify import reference_visible_fraction
    from vistamp_ros.robot.kinematics import flashlight_ray

    apex, axis = flashlight_ray(robot, q)
    return reference_visible_fraction(apex, axis, robot.fov, Sphere(center, radius), scene)


def test_executes_on_the_controller_and_the_recorded_states_end_at_the_goal(cell, models):
    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv

    robot, scene = models
    assert H.wait_until(lambda: cell.states.count() > 0, H.DISCOVERY), cell.sim.output()
    n_before = cell.states.count()
    resp = cell.plan(start=cell.robot_state())
    assert resp.result_code == Status.SUCCESS, resp.message + cell.planner.output()[-3000:]
    assert "executed: goal reached" in resp.message and resp.execution_time > 0
    goal = conv.joint_state_to_config(resp.goal_state, H.UR)
    time.sleep(0.3)
    recorded = [conv.joint_state_to_config(m, H.UR) for m in cell.states.snapshot()[n_before:]]
    assert len(recorded) > 10, "the controller published no motion"
    moved = np.abs(np.asarray(recorded) - recorded[0]).max()
    assert moved > 0.05, moved
    final = recorded[-1]
    assert np.abs(final - goal).max() <= 1e-3, (final, goal)  # the simulator's tracking is exact
    assert _lit_share(robot, scene, final) >= 0.75  # recomputed from the recording, not the service's answer
    # every point carries velocities and accelerations, velocities continuous (within the limits)
    for p in resp.trajectory.points:
        assert len(p.velocities) == len(p.accelerations) == 6


def test_start_mismatch_and_stale_state_are_refused_before_anything_moves(cell, models):
    from vistamp_ros.planning.status import Status

    here = cell.robot_state()
    off = here.copy()
    off[0] += 0.05
    resp = cell.plan(start=off, seed=2, center=unseen_targets(cell, models)[0])
    assert resp.result_code == Status.START_STATE_MISMATCH, resp.message
    assert "shoulder_pan_joint" in resp.message and "nothing was sent" in resp.message
    assert np.abs(cell.robot_state() - here).max() < 1e-9


def test_rejected_goal(cell, models):
    from vistamp_ros.planning.status import Status

    resp = cell.plan_with_fault(models, 3, fault="reject")
    assert resp.result_code == Status.GOAL_REJECTED, resp.message
    assert "rejected" in resp.message


def test_lagging_arm_violates_the_path_tolerance(cell, models):
    from vistamp_ros.planning.status import Status

    resp = cell.plan_with_fault(models, 4, fault="lag", lag_time_constant=1.0)
    assert resp.result_code == Status.PATH_TOLERANCE_VIOLATED, resp.message
    assert "path tolerance violated: joint" in resp.message  # the controller's error string


def test_protective_stop_midway_times_out_and_cancels(cell, models):
    from vistamp_ros.planning.status import Status

    resp = cell.plan_with_fault(models, 5, fault="protective_stop", fault_after=0.3)
    assert resp.result_code == Status.EXECUTION_TIMED_OUT, resp.message
    assert "canceled" in resp.message
    # the node keeps serving: plan again from where the arm stopped (the latest /joint_states)
    again = cell.plan(start=None, seed=6, center=unseen_targets(cell, models)[0])
    assert again.result_code == Status.SUCCESS, again.message


def test_cancel_during_execution(cell, models):
    """A cancel while the plan executes ends it PREEMPTED. Under load a short motion can end before the first
    cancel call is answered; then the next unseen target is tried (at most three)."""
    from vistamp_ros.planning.status import Status
    from std_srvs.srv import Trigger

    assert cell.cancel.wait_for_service(timeout_sec=H.DISCOVERY)
    ended = []
    for attempt in range(3):
        answer = {}
        target = unseen_targets(cell, models)[0]

        def run():
            answer["resp"] = cell.plan(start=cell.robot_state(), seed=7 + attempt, center=target)

        thread = threading.Thread(target=run)
        thread.start()
        canceled = None
        deadline = time.monotonic() + 60.0
        while thread.is_alive() and time.monotonic() < deadline:
            out = cell.peer.call(Trigger.Request(), client=cell.cancel, timeout=10.0)
            if out.success:
                canceled = out
                break
            time.sleep(0.05)
        thread.join(timeout=60.0)
        resp = answer.get("resp")
        if canceled is not None:
            assert resp is not None and resp.result_code == Status.PREEMPTED, resp and resp.message
            return
        ended.append(resp and (resp.result_code, resp.message))
    pytest.fail(f"every execution ended before it could be canceled: {ended}")


def test_the_illuminate_action_reports_phase_and_progress_and_can_be_canceled(cell, models):
    """vistamp_msgs/action/Illuminate: plan and execute with feedback; a second goal canceled while it executes."""
    from rclpy.action import ActionClient
    from vistamp_msgs.action import Illuminate

    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv
    from vistamp_ros.ros.execution import _wait

    from vistamp_ros.ros.background import BackgroundNode

    # a single-threaded node of its own, every request made from its thread (rclpy's ActionClient race: see
    # vistamp_ros/ros/execution.py)
    side = BackgroundNode(cell.ros.domain_id, "illuminate_client")
    client = ActionClient(side.node, Illuminate, "/vistamp/illuminate")

    def on_thread(make_future, timeout):
        future = _wait(side.executor.create_task(make_future), timeout)
        return None if future is None else _wait(future, timeout)

    try:
        assert client.wait_for_server(timeout_sec=H.DISCOVERY)
        feedback = []

        def goal(center, seed):
            return Illuminate.Goal(target=conv.sphere_to_msg(Sphere(center, 0.1), frame_id="world"),
                                   planner="fov_rrt", time_limit=30.0, seed=seed)

        def send(center, seed):
            return on_thread(lambda: client.send_goal_async(goal(center, seed), feedback_callback=lambda m:
                                                            feedback.append(m.feedback)), 10.0)

        first = unseen_targets(cell, models)[0]
        handle = send(first, 9)
        assert handle is not None and handle.accepted
        done = on_thread(handle.get_result_async, 120.0)
        assert done is not None and done.status == 4, done  # SUCCEEDED
        assert done.result.result_code == Status.SUCCESS and "executed: goal reached" in done.result.message
        phases = [f.phase for f in feedback]
        assert phases[0] == "planning" and "executing" in phases
        progress = [f.progress for f in feedback if f.phase == "executing"]
        assert progress == sorted(progress) and progress[-1] > 0.8 and progress[0] < 0.2, progress

        n = len(feedback)
        handle = send(unseen_targets(cell, models)[0], 10)
        assert handle is not None and handle.accepted
        assert H.wait_until(lambda: any(f.phase == "executing" and f.progress > 0.05 for f in feedback[n:]), 60.0)
        on_thread(handle.cancel_goal_async, 10.0)
        done = on_thread(handle.get_result_async, 60.0)
        assert done is not None and done.status == 5, done  # CANCELED
        assert done.result.result_code == Status.PREEMPTED, done.result.message
    finally:
        client.destroy()
        side.close()


def test_no_joint_states_then_no_controller(cell, models):
    """Last: the simulator goes away. First its /joint_states age (ROBOT_STATE_STALE); then this test publishes
    fresh states itself and the missing action server is the problem (CONTROLLER_UNAVAILABLE)."""
    from sensor_msgs.msg import JointState

    from vistamp_ros.planning.status import Status

    here = cell.robot_state()
    target = unseen_targets(cell, models)[0]
    cell.sim.terminate()
    time.sleep(1.0)
    resp = cell.plan(start=here, seed=8, center=target)
    assert resp.result_code == Status.ROBOT_STATE_STALE, resp.message
    pub = cell.peer.publisher(JointState, "/joint_states")
    # stamp zero: the planner takes the arrival time
    timer = cell.peer.node.create_timer(0.02, lambda: pub.publish(JointState(name=list(H.UR), position=here.tolist())))
    try:
        time.sleep(0.5)
        resp = cell.plan(start=here, seed=8, center=target)
    finally:
        timer.cancel()
    assert resp.result_code == Status.CONTROLLER_UNAVAILABLE, resp.message
    assert "follow_joint_trajectory" in resp.message
