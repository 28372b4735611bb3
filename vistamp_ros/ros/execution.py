"""Executing a verified trajectory on the robot's controllers, and saying how it went.

Before anything is sent (``check_start``): the plan's start must be within ``start_tolerance`` (MoveIt's
``allowed_start_tolerance``, 0.01 rad) of the newest ``/joint_states``, which must be younger than
``joint_states_max_age`` (0.5 s): otherwise START_STATE_MISMATCH / ROBOT_STATE_STALE. A plan that moves a mobile
base is executed only with a base controller configured (BASE_NOT_CONFIGURED otherwise: the arm never moves alone).

Interfaces: ``action`` (default): control_msgs/action/FollowJointTrajectory, the UR driver's
``/scaled_joint_trajectory_controller/follow_joint_trajectory``: no server within ``controller_timeout`` ->
CONTROLLER_UNAVAILABLE, a rejected goal -> GOAL_REJECTED, the result's PATH/GOAL_TOLERANCE_VIOLATED -> the codes of
the same names, any other failure -> CONTROL_FAILED, each with the controller's error string. No result within
duration * 1.2 + 0.5 s (MoveIt's allowed_execution_duration_scaling and allowed_goal_duration_margin): the goal is
canceled, EXECUTION_TIMED_OUT (a protective stop looks like this: the scaled controller's time stands still).
``topic``: a JointTrajectory on the controller's topic, for controllers that only listen there: no result exists,
so success means "sent to a subscriber" (none within controller_timeout -> CONTROLLER_UNAVAILABLE).
Arm and base goals share one header stamp (start time), so the two controllers start together.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np

from vistamp_ros.planning.status import Status

INTERFACES = ("action", "topic")
DURATION_SCALING = 1.2  # MoveIt trajectory_execution.allowed_execution_duration_scaling
GOAL_MARGIN = 0.5  # s, MoveIt trajectory_execution.allowed_goal_duration_margin
START_DELAY = 0.1  # s between sending and the trajectory's start stamp: both controllers get it in time


@dataclass(frozen=True)
class ControllerConfig:
    interface: str  # "action" or "topic"
    name: str  # action name or topic name; "" = not configured
    joints: tuple[str, ...]  # the model's joint names this controller moves
    ros_joints: tuple[str, ...]  # their names on the controller (prefixed)


@dataclass(frozen=True)
class ExecutionOutcome:
    status: Status
    message: str
    duration: float = 0.0  # s from sending to the result


def check_start(start_q: np.ndarray, names: tuple[str, ...], ros_names: tuple[str, ...], values: dict[str, float],
                stamps: dict[str, float], now: float, tolerance: float, max_age: float) -> ExecutionOutcome | None:
    """None when every joint of ``names`` (reported as ``ros_names``) has a fresh /joint_states value within
    ``tolerance`` of ``start_q``; else why not (ROBOT_STATE_STALE or START_STATE_MISMATCH)."""
    missing = [r for r in ros_names if r not in values]
    if missing:
        return ExecutionOutcome(Status.ROBOT_STATE_STALE, f"/joint_states has never reported {', '.join(missing)}: "
                                "the robot's state is unknown, nothing was sent")
    ages = {r: now - stamps.get(r, -np.inf) for r in ros_names}
    oldest = max(ages, key=ages.get)
    if ages[oldest] > max_age:
        return ExecutionOutcome(Status.ROBOT_STATE_STALE, f"the newest /joint_states for {oldest} is "
                                f"{ages[oldest]:.2f} s old (joint_states_max_age {max_age:g} s): nothing was sent")
    measured = np.array([values[r] for r in ros_names])
    error = np.abs(measured - np.asarray(start_q, dtype=np.float64))
    worst = int(np.argmax(error))
    if error[worst] > tolerance:
        return ExecutionOutcome(Status.START_STATE_MISMATCH, f"the plan starts {error[worst]:.4f} rad from where "
                                f"{names[worst]} is ({measured[worst]:.4f} rad measured, {start_q[worst]:.4f} "
                                f"planned; start_tolerance {tolerance:g} rad): nothing was sent")
    return None


_RESULT_CODES = {-4: Status.PATH_TOLERANCE_VIOLATED, -5: Status.GOAL_TOLERANCE_VIOLATED}
_RESULT_NAMES = {0: "SUCCESSFUL", -1: "INVALID_GOAL", -2: "INVALID_JOINTS", -3: "OLD_HEADER_TIMESTAMP",
                 -4: "PATH_TOLERANCE_VIOLATED", -5: "GOAL_TOLERANCE_VIOLATED"}


class TrajectoryExecutor:
    """Sends trajectories to one or two controllers (arm, base) and waits for their results. Thread-safe; one
    execution at a time (a second one gets EXECUTION_BUSY); ``cancel()`` from any thread."""

    def __init__(self, node, controllers: list[ControllerConfig], timeout: float,
                 feedback_topic: str = "/vistamp/execution_feedback"):
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from trajectory_msgs.msg import JointTrajectory

        self.node = node
        # rclpy's ActionClient registers a request only after sending it: an executor thread that takes the answer
        # in between drops it ("Ignoring unexpected goal response") and the goal runs unknown to us. So the action
        # clients live on their own node, spun by one thread, and every request is made from that thread.
        self._client_node = Node(f"{node.get_name()}_execution", namespace=node.get_namespace(),
                                 context=node.context)
        self._spinner = SingleThreadedExecutor(context=node.context)
        self._spinner.add_node(self._client_node)
        self._spin_thread = threading.Thread(target=self._spin, name="execution_clients", daemon=True)
        self._spin_thread.start()
        self.timeout = timeout
        self.controllers = [c for c in controllers if c.name]
        self._busy = threading.Lock()
        self._goals: list = []
        self._cancel = threading.Event()
        self._listener, self._should_cancel = None, (lambda: False)
        self._clients, self._publishers = {}, {}
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._feedback_pub = None
        for c in self.controllers:
            if c.interface == "action":
                from control_msgs.action import FollowJointTrajectory

                self._FJT = FollowJointTrajectory
                self._clients[c.name] = ActionClient(self._client_node, FollowJointTrajectory, c.name)
                if self._feedback_pub is None:
                    self._feedback_pub = node.create_publisher(FollowJointTrajectory.Feedback, feedback_topic,
                                                               reliable)
            else:
                self._publishers[c.name] = node.create_publisher(JointTrajectory, c.name, reliable)

    def _spin(self) -> None:
        try:
            self._spinner.spin()
        except Exception:  # noqa: BLE001 - shutdown races
            pass

    def _request(self, make_future, timeout: float):
        """Call ``make_future()`` (an rclpy client request) on the clients' thread; its result within ``timeout``."""
        future = _wait(self._spinner.create_task(make_future), timeout)  # the task's result: the request's future
        return None if future is None else _wait(future, timeout)

    def close(self) -> None:
        """Stop the clients' thread and wait for it: a daemon thread still inside rclpy's wait when the interpreter
        exits is ended by Python while it holds C++ frames, and the process aborts (std::terminate, exit -6)."""
        self._spinner.shutdown(timeout_sec=1.0)  # wakes the spin's wait set; the loop then ends
        self._spin_thread.join(timeout=5.0)
        self._client_node.destroy_node()

    def controller_for(self, joint: str) -> ControllerConfig | None:
        return next((c for c in self.controllers if joint in c.joints), None)

    def cancel(self) -> bool:
        """Cancel the running execution; False when none runs."""
        if not self._busy.locked():
            return False
        self._cancel.set()
        return True

    # --------------------------------------------------------------------------------------------------------------
    def execute(self, times, positions, velocities, accelerations, names: tuple[str, ...], on_feedback=None,
                should_cancel=None) -> ExecutionOutcome:
        """Run the trajectory (columns in ``names`` order) on the configured controllers; every joint that moves
        must belong to one of them (the caller checks BASE_NOT_CONFIGURED first). ``on_feedback(t, error)``: each
        controller feedback (seconds into the trajectory, largest tracking error); ``should_cancel()``: polled, True
        cancels as ``cancel()`` does."""
        if not self._busy.acquire(blocking=False):
            return ExecutionOutcome(Status.EXECUTION_BUSY, "another trajectory is being executed; wait for its "
                                    "result or cancel it (/vistamp/cancel_execution)")
        try:
            self._cancel.clear()
            self._listener, self._should_cancel = on_feedback, should_cancel or (lambda: False)
            return self._execute_locked(times, positions, velocities, accelerations, names)
        finally:
            self._goals = []
            self._listener = None
            self._busy.release()

    def _messages(self, times, positions, velocities, accelerations, names, stamp):
        from vistamp_ros.ros import conversions as conv

        out = []
        for c in self.controllers:
            cols = [names.index(j) for j in c.joints]
            msg = conv.trajectory_to_msg(times, positions[:, cols], c.ros_joints, velocities=velocities[:, cols],
                                         accelerations=accelerations[:, cols], stamp=stamp)
            out.append((c, msg))
        return out

    def _execute_locked(self, times, positions, velocities, accelerations, names) -> ExecutionOutcome:
        t0 = time.monotonic()
        log = self.node.get_logger()
        for c in self.controllers:
            ok = (self._clients[c.name].wait_for_server(timeout_sec=self.timeout) if c.interface == "action"
                  else self._wait_for_subscriber(self._publishers[c.name]))
            if not ok:
                what = "FollowJointTrajectory action server" if c.interface == "action" else "subscriber of topic"
                return ExecutionOutcome(Status.CONTROLLER_UNAVAILABLE, f"no {what} {c.name} within "
                                        f"{self.timeout:g} s (is the driver running and the controller active?): "
                                        "nothing was sent")
        stamp = self.node.get_clock().now() + _duration(START_DELAY)
        messages = self._messages(times, positions, velocities, accelerations, names, stamp)
        if all(c.interface == "topic" for c, _m in messages):
            for c, msg in messages:
                self._publishers[c.name].publish(msg)
            return ExecutionOutcome(Status.SUCCESS, f"sent to {', '.join(c.name for c, _m in messages)} (topic "
                                    "interface: the controller reports no result)", time.monotonic() - t0)
        sent = []
        for c, msg in messages:
            if c.interface == "topic":
                self._publishers[c.name].publish(msg)
                continue
            goal = self._FJT.Goal(trajectory=msg)
            client = self._clients[c.name]
            handle = self._request(lambda: client.send_goal_async(goal, feedback_callback=self._on_feedback),
                                   self.timeout)
            if handle is None or not handle.accepted:
                self.cancel_sent(sent)
                if handle is None:
                    return ExecutionOutcome(Status.CONTROLLER_UNAVAILABLE, f"{c.name} did not answer the goal within "
                                            f"{self.timeout:g} s", time.monotonic() - t0)
                return ExecutionOutcome(Status.GOAL_REJECTED, f"{c.name} rejected the trajectory (the controller's "
                                        "log says why: joint names, timing, robot not ready)", time.monotonic() - t0)
            self._goals.append(handle)
            result_future = _wait(self._spinner.create_task(handle.get_result_async), self.timeout)
            if result_future is None:
                self._request(handle.cancel_goal_async, 2.0)
                self.cancel_sent(sent)
                return ExecutionOutcome(Status.CONTROL_FAILED, f"could not ask {c.name} for its result: canceled",
                                        time.monotonic() - t0)
            sent.append((c, handle, result_future))
        allowed = DURATION_SCALING * float(times[-1]) + GOAL_MARGIN + START_DELAY
        deadline = time.monotonic() + allowed
        log.info(f"executing {float(times[-1]):.2f} s on {', '.join(c.name for c, _h, _f in sent)}")
        for c, handle, future in sent:
            while not future.done():
                if self._cancel.is_set() or self._should_cancel():
                    self._request(handle.cancel_goal_async, 2.0)
                    _wait(future, 2.0)
                    self.cancel_sent(sent)
                    return ExecutionOutcome(Status.PREEMPTED, "execution canceled on request; the arm stopped where "
                                            "it was", time.monotonic() - t0)
                if time.monotonic() > deadline:
                    self.cancel_sent(sent)
                    return ExecutionOutcome(Status.EXECUTION_TIMED_OUT, f"{c.name} gave no result within "
                                            f"{allowed:.2f} s ({DURATION_SCALING:g} x the trajectory's "
                                            f"{float(times[-1]):.2f} s + {GOAL_MARGIN:g} s; a protective stop or "
                                            "paused program?): the goal was canceled", time.monotonic() - t0)
                time.sleep(0.01)
            wrapped = future.result()
            result = wrapped.result
            if wrapped.status != 4 or result.error_code != 0:  # GoalStatus.STATUS_SUCCEEDED == 4
                self.cancel_sent(sent)
                code = _RESULT_CODES.get(int(result.error_code), Status.CONTROL_FAILED)
                status_name = {5: "canceled", 6: "aborted"}.get(int(wrapped.status), f"status {wrapped.status}")
                return ExecutionOutcome(code, f"{c.name} {status_name} the goal: "
                                        f"{_RESULT_NAMES.get(int(result.error_code), result.error_code)}: "
                                        f"{result.error_string or '(no error string)'}", time.monotonic() - t0)
        return ExecutionOutcome(Status.SUCCESS, "goal reached", time.monotonic() - t0)

    def cancel_sent(self, sent) -> None:
        for _c, handle, future in sent:
            if not future.done():
                self._request(handle.cancel_goal_async, 2.0)

    def _on_feedback(self, feedback_msg) -> None:
        fb = feedback_msg.feedback
        if self._feedback_pub is not None:
            self._feedback_pub.publish(fb)
        err = np.abs(np.asarray(fb.error.positions)) if len(fb.error.positions) else np.zeros(1)
        t = fb.desired.time_from_start.sec + 1e-9 * fb.desired.time_from_start.nanosec
        self.node.get_logger().info(f"execution feedback: t = {t:.2f} s, largest tracking error {err.max():.4f} rad",
                                    throttle_duration_sec=1.0)
        listener = self._listener
        if listener is not None:
            listener(t, float(err.max()))

    def _wait_for_subscriber(self, publisher) -> bool:
        deadline = time.monotonic() + self.timeout
        while publisher.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.02)
        return True


def _duration(seconds: float):
    from rclpy.duration import Duration

    return Duration(nanoseconds=int(seconds * 1e9))


def _wait(future, timeout: float):
    """The future's result once done (another thread spins), None after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while not future.done():
        if time.monotonic() > deadline:
            return None
        time.sleep(0.005)
    return future.result()
