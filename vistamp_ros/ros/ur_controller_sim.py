"""vistamp-ur-sim: a simulated UR controller, for tests and the demo (the UR driver with use_mock_hardware:=true).

    .venv/bin/vistamp-ur-sim --ros-args -p joint_prefix:=ur_ -p initial_positions:="[0.0, -1.57, 1.57, -1.57, -1.57, 0.0]"
    ros2 run vistamp_ros vistamp-ur-sim --ros-args -p fault:=protective_stop

What it does, as ur_robot_driver + ros2_control mock hardware do: a `FollowJointTrajectory` action server at
`/<controller_name>/follow_joint_trajectory` and a JointTrajectory subscriber at `/<controller_name>/joint_trajectory`
(the scaled_joint_trajectory_controller's interfaces), sampling the trajectory as joint_trajectory_controller does
(jtc_interpolation.py), the commanded state becoming the measured one (mock hardware's perfect tracking), `/joint_states`
(names `joint_prefix` + joint) and `/speed_scaling_state_broadcaster/speed_scaling` at `update_rate`, action feedback
(desired, actual, error) at 20 Hz, path tolerances checked every update and goal tolerances at the end, as the
controller's `constraints` parameters do (ur_robot_driver's ur_controllers.yaml: trajectory 0.2 rad, goal 0.1 rad;
goal_time: how long after the trajectory's end the goal may still be reached).

Goals are validated as joint_trajectory_controller does and rejected (its goal callback's REJECT, with the reason in
this node's log): joint names not exactly the controller's (any order), no points, a point whose field sizes differ from
the joint count, times not increasing, or a trajectory that ended before it arrived. A new goal or topic trajectory
preempts the running goal (aborted, as the controller does). A cancel stops the arm where it is.

Faults (parameter `fault`, settable at runtime): `none`; `reject` (every goal rejected: the external_control program is
not running); `protective_stop` (at `fault_after` of the trajectory's duration the arm halts and the speed scaling drops
to 0: the scaled controller's time stops, so the goal neither succeeds nor aborts, as on a real UR: the client must time
out and cancel); `lag` (the arm follows the command as a first-order lag with time constant `lag_time_constant`: the
path tolerance is violated on a fast motion and the goal aborts with PATH_TOLERANCE_VIOLATED).

Not modelled: dynamics, torques and payload; the robot's own joint limit and self-collision protection; the teach
pendant's speed slider and the robot program states; controller switching; the real driver's 500 Hz timing and its
communication jitter; E-stop (behaves like `protective_stop` here).
"""

from __future__ import annotations

import sys
import threading
import time

import numpy as np

from vistamp_ros.ros.jtc_interpolation import TrajectoryPoints, sample

NODE_NAME = "ur_controller_sim"
UR_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
             "wrist_3_joint")
FAULTS = ("none", "reject", "protective_stop", "lag")
FEEDBACK_PERIOD = 0.05  # s: joint_trajectory_controller's action_monitor_rate default is 20 Hz


class SimConfigError(RuntimeError):
    pass


def parse_goal(msg_trajectory, joints: tuple[str, ...], start_time: float, now: float) -> TrajectoryPoints | str:
    """The trajectory in the controller's joint order, or why joint_trajectory_controller would reject it."""
    names = list(msg_trajectory.joint_names)
    if sorted(names) != sorted(joints) or len(set(names)) != len(names):
        return f"joint names {names} are not the controller's joints {list(joints)}"
    points = msg_trajectory.points
    if not points:
        return "the trajectory has no points"
    order = [names.index(j) for j in joints]
    n = len(joints)
    times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in points])
    if np.any(np.diff(times) <= 0) or times[0] < 0:
        return f"time_from_start must increase strictly, got {times.tolist()[:8]}"

    def field(name):
        rows = [list(getattr(p, name)) for p in points]
        sizes = {len(r) for r in rows}
        if sizes == {0}:
            return None
        if sizes != {n}:
            return f"point fields {name!r} must have {n} values (or none) in every point, got sizes {sorted(sizes)}"
        return np.asarray(rows, dtype=np.float64)[:, order]

    P, V, A = field("positions"), field("velocities"), field("accelerations")
    for name, arr in (("positions", P), ("velocities", V), ("accelerations", A)):
        if isinstance(arr, str):
            return arr
    if P is None:
        return "the points carry no positions"
    if A is not None and V is None:
        return "accelerations without velocities"
    if not all(np.all(np.isfinite(a)) for a in (P, V, A) if a is not None):
        return "non-finite values in the trajectory"
    if start_time + times[-1] < now:
        return f"the trajectory ended {now - start_time - times[-1]:.3f} s before it arrived"
    return TrajectoryPoints(times, P, V, A)


class _Run:
    """One trajectory in execution."""

    def __init__(self, points: TrajectoryPoints, start_time: float, start_state, goal_handle=None):
        self.points = points
        self.start_time = start_time
        self.start_state = start_state
        self.goal_handle = goal_handle
        self.elapsed = 0.0  # trajectory time (stops advancing while the speed scaling is 0)
        self.done = threading.Event()
        self.result_code = 0
        self.error_string = ""
        self.canceled = False
        self.last_feedback = 0.0
        self.desired = None


class URControllerSim:
    def __init__(self, node_name: str = NODE_NAME, **node_kwargs):
        from rclpy.node import Node

        self.node = Node(node_name, **node_kwargs)
        try:
            self._setup()
        except BaseException:
            self.node.destroy_node()
            raise

    def _setup(self) -> None:
        from control_msgs.action import FollowJointTrajectory
        from rcl_interfaces.msg import ParameterDescriptor
        from rclpy.action import ActionServer, CancelResponse, GoalResponse
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64
        from trajectory_msgs.msg import JointTrajectory

        from vistamp_ros.ros.params import declarer, float_param

        node = self.node
        p = declarer(node)
        num = ParameterDescriptor(dynamic_typing=True)
        self.FollowJointTrajectory = FollowJointTrajectory
        self._GoalResponse, self._CancelResponse = GoalResponse, CancelResponse
        self._JointState = JointState
        joints = tuple(p("joints", list(UR_JOINTS)))
        prefix = str(p("joint_prefix", ""))
        self.joints = tuple(prefix + j for j in joints)
        controller = str(p("controller_name", "scaled_joint_trajectory_controller")).strip("/")
        self.rate = float_param(p("update_rate", 100.0, num), "update_rate", SimConfigError)
        initial = p("initial_positions", [0.0] * len(joints), num)
        self.path_tolerance = float_param(p("path_tolerance", 0.2, num), "path_tolerance", SimConfigError)
        self.goal_tolerance = float_param(p("goal_tolerance", 0.1, num), "goal_tolerance", SimConfigError)
        self.goal_time = float_param(p("goal_time", 0.5, num), "goal_time", SimConfigError)
        self.fault = str(p("fault", "none"))
        self.fault_after = float_param(p("fault_after", 0.5, num), "fault_after", SimConfigError)
        self.lag_time_constant = float_param(p("lag_time_constant", 0.3, num), "lag_time_constant", SimConfigError)
        states_topic = str(p("joint_states_topic", "/joint_states"))
        problems = []
        if len(initial) != len(joints) or not np.all(np.isfinite(np.asarray(initial, dtype=float))):
            problems.append(f"initial_positions must be {len(joints)} finite numbers, got {list(initial)}")
        if not (np.isfinite(self.rate) and 1.0 <= self.rate <= 1000.0):
            problems.append(f"update_rate must be in [1, 1000] Hz, got {self.rate}")
        if self.fault not in FAULTS:
            problems.append(f"fault must be one of {', '.join(FAULTS)}, got {self.fault!r}")
        if problems:
            raise SimConfigError("; ".join(problems))
        self.position = np.asarray(initial, dtype=np.float64).copy()
        self.velocity = np.zeros(len(joints))
        self.speed_scaling = 1.0
        self._lock = threading.Lock()
        self._run: _Run | None = None

        group = ReentrantCallbackGroup()
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
        self.state_pub = node.create_publisher(JointState, states_topic, qos)
        self.scaling_pub = node.create_publisher(Float64, "/speed_scaling_state_broadcaster/speed_scaling", qos)
        self.action_name = f"/{controller}/follow_joint_trajectory"
        self.topic_name = f"/{controller}/joint_trajectory"
        self.server = ActionServer(node, FollowJointTrajectory, self.action_name, execute_callback=self._execute,
                                   goal_callback=self._on_goal, cancel_callback=lambda _g: CancelResponse.ACCEPT,
                                   callback_group=group)
        self.sub = node.create_subscription(JointTrajectory, self.topic_name, self._on_topic, qos,
                                            callback_group=group)
        self.timer = node.create_timer(1.0 / self.rate, self._update, callback_group=group)
        self._last_update = time.monotonic()
        node.add_on_set_parameters_callback(self._on_set_parameters)
        node.get_logger().info(
            f"simulated UR controller: {self.action_name} and {self.topic_name} for {', '.join(self.joints)}; "
            f"{states_topic} at {self.rate:g} Hz; tolerances path {self.path_tolerance:g} rad, goal "
            f"{self.goal_tolerance:g} rad, goal_time {self.goal_time:g} s; fault {self.fault}")

    # --------------------------------------------------------------------------------------------------------------
    def _on_set_parameters(self, params):
        from rcl_interfaces.msg import SetParametersResult

        for prm in params:
            if prm.name == "fault" and str(prm.value) not in FAULTS:
                return SetParametersResult(successful=False, reason=f"fault must be one of {', '.join(FAULTS)}")
        for prm in params:
            if prm.name == "fault":
                self.fault = str(prm.value)
                if self.fault != "protective_stop":
                    self.speed_scaling = 1.0  # the operator resumed the program
            elif prm.name in ("fault_after", "lag_time_constant", "path_tolerance", "goal_tolerance", "goal_time"):
                setattr(self, prm.name, float(prm.value))
        return SetParametersResult(successful=True)

    def _now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _start_time(self, trajectory) -> float:
        stamp = trajectory.header.stamp
        t = stamp.sec + 1e-9 * stamp.nanosec
        return t if t > 0 else self._now()

    def _on_goal(self, goal_request):
        log = self.node.get_logger()
        if self.fault == "reject":
            log.error("goal rejected: the robot is not ready to receive commands (simulated fault 'reject': "
                      "external_control not running)")
            return self._GoalResponse.REJECT
        parsed = parse_goal(goal_request.trajectory, self.joints, self._start_time(goal_request.trajectory),
                            self._now())
        if isinstance(parsed, str):
            log.error(f"goal rejected: {parsed}")
            return self._GoalResponse.REJECT
        return self._GoalResponse.ACCEPT

    def _begin(self, trajectory, goal_handle=None) -> _Run | str:
        parsed = parse_goal(trajectory, self.joints, self._start_time(trajectory), self._now())
        if isinstance(parsed, str):
            return parsed
        with self._lock:
            old = self._run
            run = _Run(parsed, self._start_time(trajectory), (self.position.copy(), self.velocity.copy()),
                       goal_handle)
            self._run = run
        if old is not None and not old.done.is_set():  # joint_trajectory_controller cancels a preempted goal
            old.canceled = True
            self._finish(old, self.FollowJointTrajectory.Result.SUCCESSFUL, "preempted by a newer trajectory")
        return run

    def _on_topic(self, msg) -> None:
        run = self._begin(msg)
        if isinstance(run, str):
            self.node.get_logger().error(f"topic trajectory ignored: {run}")

    def _execute(self, goal_handle):
        Result = self.FollowJointTrajectory.Result
        run = self._begin(goal_handle.request.trajectory, goal_handle)
        if isinstance(run, str):  # changed between the goal callback and now (e.g. it ended meanwhile)
            goal_handle.abort()
            return Result(error_code=Result.INVALID_GOAL, error_string=run)
        while not run.done.wait(0.02):
            if goal_handle.is_cancel_requested:
                with self._lock:
                    if self._run is run:
                        self._run = None
                    self.velocity[:] = 0.0
                run.canceled = True
                run.error_string = "canceled: the arm stopped where it was"
                run.done.set()
        result = Result(error_code=run.result_code, error_string=run.error_string)
        if run.canceled:
            goal_handle.canceled()
        elif run.result_code == Result.SUCCESSFUL:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    def _finish(self, run: _Run, code: int, text: str) -> None:
        run.result_code, run.error_string = int(code), text
        with self._lock:
            if self._run is run:
                self._run = None
        run.done.set()
        if code == 0:  # (rclpy refuses two severities from one call site)
            self.node.get_logger().info(f"trajectory finished: {text}")
        else:
            self.node.get_logger().error(f"trajectory aborted: {text}")

    # --------------------------------------------------------------------------------------------------------------
    def _update(self) -> None:
        from std_msgs.msg import Float64

        now_mono = time.monotonic()
        dt = min(max(now_mono - self._last_update, 0.0), 0.1)
        self._last_update = now_mono
        finish = None
        with self._lock:
            run = self._run
            if run is not None:
                finish = self._track(run, dt)
            else:
                self.velocity[:] = 0.0
            position, velocity = self.position.copy(), self.velocity.copy()
        msg = self._JointState()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.name = list(self.joints)
        msg.position = position.tolist()
        msg.velocity = velocity.tolist()
        msg.effort = [0.0] * len(self.joints)
        self.state_pub.publish(msg)  # the state first, then the result it leads to
        self.scaling_pub.publish(Float64(data=float(self.speed_scaling)))
        if finish is not None:
            self._finish(run, *finish)
        elif run is not None and run.goal_handle is not None and run.elapsed - run.last_feedback >= FEEDBACK_PERIOD:
            run.last_feedback = run.elapsed
            self._publish_feedback(run, position, velocity)

    def _track(self, run: _Run, dt: float):
        """Advance `run` by dt (caller holds the lock); returns (code, text) when it ends."""
        Result = self.FollowJointTrajectory.Result
        now = self._now()
        if now < run.start_time:  # a trajectory stamped in the future waits
            return None
        if self.fault == "protective_stop" and run.elapsed >= self.fault_after * run.points.duration:
            if self.speed_scaling != 0.0:
                self.node.get_logger().error(f"protective stop (simulated) at t = {run.elapsed:.2f} s of "
                                             f"{run.points.duration:.2f} s: speed scaling 0, the arm holds")
            self.speed_scaling = 0.0
            self.velocity[:] = 0.0
            return None
        run.elapsed += dt * self.speed_scaling
        desired, desired_v, _a = sample(run.points, run.start_state, run.elapsed)
        run.desired = desired
        previous = self.position.copy()
        if self.fault == "lag":
            self.position += (desired - self.position) * (1.0 - np.exp(-dt / max(self.lag_time_constant, 1e-6)))
        else:
            self.position = desired.copy()
        self.velocity = (self.position - previous) / dt if dt > 0 else desired_v
        error = np.abs(desired - self.position)
        if run.elapsed < run.points.duration:
            if self.path_tolerance > 0 and np.any(error > self.path_tolerance):
                j = int(np.argmax(error))
                return (Result.PATH_TOLERANCE_VIOLATED, f"path tolerance violated: joint {self.joints[j]} is "
                        f"{error[j]:.4f} rad from the command (tolerance {self.path_tolerance:g}) at t = "
                        f"{run.elapsed:.2f} s")
            return None
        goal_error = np.abs(run.points.positions[-1] - self.position)
        if self.goal_tolerance <= 0 or np.all(goal_error <= self.goal_tolerance):
            return Result.SUCCESSFUL, f"goal reached after {run.elapsed:.2f} s"
        if run.elapsed > run.points.duration + self.goal_time:
            j = int(np.argmax(goal_error))
            return (Result.GOAL_TOLERANCE_VIOLATED, f"goal tolerance violated: joint {self.joints[j]} is "
                    f"{goal_error[j]:.4f} rad from the goal (tolerance {self.goal_tolerance:g}) "
                    f"{self.goal_time:g} s after the trajectory's end")
        return None

    def _publish_feedback(self, run: _Run, position, velocity) -> None:
        from trajectory_msgs.msg import JointTrajectoryPoint

        from vistamp_ros.ros.conversions import duration_from_sec

        fb = self.FollowJointTrajectory.Feedback()
        fb.header.stamp = self.node.get_clock().now().to_msg()
        fb.joint_names = list(self.joints)
        t = duration_from_sec(run.elapsed)
        desired = run.desired if run.desired is not None else position
        fb.desired = JointTrajectoryPoint(positions=desired.tolist(), time_from_start=t)
        fb.actual = JointTrajectoryPoint(positions=position.tolist(), velocities=velocity.tolist(), time_from_start=t)
        fb.error = JointTrajectoryPoint(positions=(desired - position).tolist(), time_from_start=t)
        try:
            run.goal_handle.publish_feedback(fb)
        except Exception:  # noqa: BLE001 - the goal may have ended meanwhile
            pass


def main(argv=None) -> int:
    from vistamp_ros.ros.params import print_help_if_asked

    if print_help_if_asked(argv if argv is not None else sys.argv, __doc__, "vistamp-ur-sim"):
        return 0
    import rclpy
    from rclpy.logging import get_logger

    from vistamp_ros.ros.planner_node import exit_watchdog, init_ros, run_nodes

    stop = init_ros(argv if argv is not None else sys.argv)
    try:
        try:
            sim = URControllerSim()
        except SimConfigError as exc:
            get_logger(NODE_NAME).fatal(f"cannot start: {exc}")
            return 2
        try:
            run_nodes([sim.node], stop)
        finally:
            exit_watchdog(5.0)
            sim.node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
