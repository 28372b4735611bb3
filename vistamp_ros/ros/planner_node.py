"""planner_node: the `plan_to_illuminate` service (vistamp_msgs/srv/PlanToIlluminate) over one PlanningSession.

    ros2 run vistamp_ros planner_node --ros-args --params-file config/planner_double_room.yaml
    .venv/bin/planner_node --ros-args -p scene:=ur5_cell -p robot:=ur5_fixed -p driver_joint_prefix:=ur_

A thin layer: `requests.parse_request` validates and converts the request, `PlanningSession.plan` plans,
shortcuts and verifies (exact meshes + reference visibility) every result, `executable_trajectory` times the
verified path (blended and re-verified, or stopping at waypoints), and this node executes, publishes and persists.

Parameters (defaults in brackets):
  scene [double_room] (a built-in name or a yaml path), robot [""] (= the scene's default_robot; `ur5_mobile`,
  `ur5_fixed`, `ur10e_mobile`, `ur3e_fixed` or a yaml path), robot_description_topic [""] (e.g. /robot_description:
  the arm's URDF, calibrated, is taken from that std_msgs/String topic, transient local, waiting up to
  robot_description_timeout [30.0 s] at start, instead of the robot file's arm.urdf), planning_frame [world] (targets and clouds in another frame are transformed into it
  with /tf_static and /tf at the message's stamp; no transform within tf_timeout [0.5 s]:
  FRAME_TRANSFORM_FAILURE), fov_aperture_deg [0.0] / fov_range [0.0] (full beam aperture in degrees / range in
  metres; 0 = the robot's default beam), default_planner [fov_prm], default_alpha [0.75], default_time_limit [12.0 s],
  max_time_limit [600.0 s] (request limits below 0.01 s are refused; the verification of a plan found in time is
  not cut short), joint_states_topic [/joint_states], driver_topic
  [/scaled_joint_trajectory_controller/joint_trajectory] (the six arm joints, named as the UR driver names them:
  driver_joint_prefix [""] + shoulder_pan_joint ...), full_plan_topic [/vistamp/planned_trajectory] (every joint,
  base included, unprefixed model names), marker_topic [/vistamp/markers] (MarkerArray: target, goal cone, apex
  path), cache_dir [""] (VI-tree and roadmap files; "" = $ROS_HOME/vistamp/<scene>-<robot>, ROS_HOME defaulting to
  ~/.ros), autosave_period [300.0 s] (0 = only on shutdown), velocity_scale [0.5], acceleration_scale [0.5]
  (fractions of the robot's limits for the time parameterisation, in (0, 1]), prebuild [false] (load or build the
  VI-tree and VIR's clusters right after start; requests wait for them; both are cached in cache_dir),
  base_fallback [last_or_scene_start] (how a mobile robot's base pose is found when the start state lacks
  base_x/base_y/base_yaw; see vistamp_ros/ros/requests.py),
  roadmap_max_nodes [100000] / roadmap_max_mb [64.0] (the growth cap of each persistent roadmap: above either, it
  is pruned to 90 % after the request, smallest components and least-connected nodes first; planning/roadmap_cap.py),
  collision_object_topic [/collision_object], collision_object_type [vistamp_msgs/msg/CollisionObject] (or
  moveit_msgs/msg/CollisionObject), scene_marker_topic [/vistamp/scene_markers]: runtime obstacles, see
  vistamp_ros/ros/object_server.py (also the /vistamp/apply_collision_objects and /vistamp/get_collision_objects
  services).
  Execution (vistamp_ros/ros/execution.py): execution_enabled [false] (execute: true is refused with
  EXECUTION_DISABLED unless set), execution_interface [action] (or topic: driver_topic, no result),
  arm_controller_action [/scaled_joint_trajectory_controller/follow_joint_trajectory], base_controller [""] (a
  mobile base's action or topic; empty: plans that move the base are not executed), controller_timeout [2.0 s],
  start_tolerance [0.01 rad], joint_states_max_age [0.5 s], trajectory_max_deviation [0.05 rad] (corner blends of
  the executed trajectory, re-verified; 0 = stop at every waypoint). Also /vistamp/illuminate
  (vistamp_msgs/action/Illuminate: plan and execute with feedback and cancel) and /vistamp/cancel_execution.

Runtime changes (set_parameters): default_planner, default_alpha, default_time_limit, velocity_scale and
acceleration_scale take effect for the next request, checked as at start (set_parameters_atomically: all or none);
every other parameter is read-only (the call is refused with the reason), and use_sim_time is refused.

Concurrency: the service and the autosave/prebuild timers share one mutually exclusive callback group (one request
at a time, never a save while planning; waiting requests are kept, reliable and keep-all, never dropped); /joint_states has its own group; the node runs in a MultiThreadedExecutor.
Persistence: roadmaps (and the VI-tree) are loaded at start when their cache keys match (stale or corrupt files are
logged and rebuilt), saved atomically every autosave_period when they changed, and on SIGINT/SIGTERM.
A bad robot/scene file or parameter is a fatal log line and exit code 2.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
import traceback
from pathlib import Path

import numpy as np

from vistamp_ros.ros.dds import stay_on_machine
from vistamp_ros.ros.params import declarer, float_param, setup_or_destroy

NODE_NAME = "planner_node"
SERVICE_NAME = "plan_to_illuminate"
EXIT_CONFIG_ERROR = 2
EXIT_NOT_SAVED = 1  # stopped without saving the caches (a second signal, or the save failed)


class PlannerConfigError(RuntimeError):
    pass


def default_cache_dir(scene_name: str, robot_name: str) -> Path:
    home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return Path(home) / "vistamp" / f"{scene_name}-{robot_name}"


def _float_param(value, name: str) -> float:
    return float_param(value, name, PlannerConfigError)


class PlannerNode:
    """Wraps an rclpy Node (composition, as perception_node does); `close()` saves the caches."""

    def __init__(self, node_name: str = NODE_NAME, **node_kwargs):
        from rclpy.exceptions import ParameterException
        from rclpy.node import Node

        self.node = Node(node_name, **node_kwargs)
        self._closed = False
        setup_or_destroy(self.node, self._setup, PlannerConfigError, (ParameterException,))

    # ------------------------------------------------------------------------------------------------------------
    def _setup(self) -> None:
        from rcl_interfaces.msg import ParameterDescriptor
        from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_srvs.srv import Trigger
        from trajectory_msgs.msg import JointTrajectory
        from visualization_msgs.msg import MarkerArray
        from rclpy.action import ActionServer, CancelResponse
        from vistamp_msgs.action import Illuminate
        from vistamp_msgs.srv import PlanToIlluminate

        from vistamp_ros.geometry.primitives import FieldOfView
        from vistamp_ros.planning.problem import DEFAULT_ALPHA, MIN_TIME_LIMIT
        from vistamp_ros.planning.registry import DEFAULT_PLANNER, PLANNERS, roadmap_planners
        from vistamp_ros.planning.roadmap_cap import RoadmapCap
        from vistamp_ros.planning.session import PlanningSession, SessionOptions
        from vistamp_ros.robot.model import load_robot
        from vistamp_ros.robot.spec import RobotError
        from vistamp_ros.ros.execution import ControllerConfig, TrajectoryExecutor
        from vistamp_ros.ros.object_server import APPLY_SERVICE, ObjectServer
        from vistamp_ros.ros.params import import_message_type
        from vistamp_ros.ros.requests import BASE_FALLBACKS, JointStateCache, config_for
        from vistamp_ros.ros.tf_buffer import TfListener
        from vistamp_ros.scene.loader import SceneError, load_scene

        node = self.node
        log = node.get_logger()
        self._PlanToIlluminate = PlanToIlluminate
        # numbers are dynamically typed: `-p default_time_limit:=10` (an int) must work too

        p = declarer(node)

        def fixed(name, default, text, number=False):
            """A parameter read at start only: set_parameters on it is refused (read-only)."""
            return p(name, default, ParameterDescriptor(description=text, read_only=True, dynamic_typing=number))

        def live(name, default, text, number=False):
            """A parameter that takes effect when changed at runtime (validated by _on_set_parameters)."""
            return p(name, default, ParameterDescriptor(description=text, dynamic_typing=number))

        scene_name = str(fixed("scene", "double_room", "built-in scene name or scene yaml path"))
        robot_name = str(fixed("robot", "", "robot name or yaml path; empty: the scene's default robot"))
        description_topic = str(fixed("robot_description_topic", "", "take the arm's URDF from this topic "
                                      "(std_msgs/String, transient local, e.g. /robot_description) instead of the "
                                      "robot file's arm.urdf; empty: the file's"))
        description_timeout = _float_param(fixed("robot_description_timeout", 30.0, "s to wait at start for the "
                                                 "robot description", True), "robot_description_timeout")
        self.planning_frame = str(fixed("planning_frame", "world", "the frame requests must be given in"))
        aperture = _float_param(fixed("fov_aperture_deg", 0.0, "full beam aperture, deg in [0, 180); 0: the "
                                      "robot's", True), "fov_aperture_deg")
        fov_range = _float_param(fixed("fov_range", 0.0, "beam range, m >= 0; 0: the robot's", True), "fov_range")
        default_planner = str(live("default_planner", DEFAULT_PLANNER, f"planner of requests that name none: "
                                   f"{', '.join(PLANNERS)}"))
        default_alpha = _float_param(live("default_alpha", DEFAULT_ALPHA, "visible fraction of requests that give "
                                          "0, in (0, 1]", True), "default_alpha")
        default_time_limit = _float_param(live("default_time_limit", 12.0, "time limit (s) of requests that give 0, "
                                               "in [0.01, max_time_limit]", True), "default_time_limit")
        max_time_limit = _float_param(fixed("max_time_limit", 600.0, "longest time limit a request may ask, s >= 0.01",
                                            True), "max_time_limit")
        joint_states_topic = str(fixed("joint_states_topic", "/joint_states", "where start states come from"))
        driver_topic = str(fixed("driver_topic", "/scaled_joint_trajectory_controller/joint_trajectory",
                                 "the arm controller's trajectory topic (execution_interface: topic)"))
        interface = str(fixed("execution_interface", "action", "how execute: true reaches the controllers: action "
                              "(FollowJointTrajectory) or topic (JointTrajectory, no result)"))
        arm_action = str(fixed("arm_controller_action", "/scaled_joint_trajectory_controller/follow_joint_trajectory",
                               "the arm's FollowJointTrajectory action (the UR driver's)"))
        base_controller = str(fixed("base_controller", "", "a mobile base's FollowJointTrajectory action (or topic, "
                                    "with execution_interface: topic) for base_x, base_y, base_yaw; empty: plans "
                                    "that move the base are not executed"))
        self.execution_enabled = bool(fixed("execution_enabled", False, "allow execute: true (the robot moves); "
                                            "false: such requests are refused with EXECUTION_DISABLED"))
        controller_timeout = _float_param(fixed("controller_timeout", 2.0, "seconds to wait for a controller's "
                                                "server or answer, > 0", True), "controller_timeout")
        self.start_tolerance = _float_param(fixed("start_tolerance", 0.01, "largest distance (rad, m) of the plan's "
                                                  "start from /joint_states for execution, > 0", True),
                                            "start_tolerance")
        self.state_max_age = _float_param(fixed("joint_states_max_age", 0.5, "oldest /joint_states (s) execution "
                                                "trusts, > 0", True), "joint_states_max_age")
        self.max_deviation = _float_param(fixed("trajectory_max_deviation", 0.05, "corner blend size (rad) of "
                                                "executed trajectories (re-verified), >= 0; 0: stop at every "
                                                "waypoint", True), "trajectory_max_deviation")
        self.driver_prefix = str(fixed("driver_joint_prefix", "", "prefix of the driver's arm joint names"))
        full_plan_topic = str(fixed("full_plan_topic", "/vistamp/planned_trajectory", "every joint of each plan"))
        marker_topic = str(fixed("marker_topic", "/vistamp/markers", "target, goal cone and apex path markers"))
        scene_marker_topic = str(fixed("scene_marker_topic", "/vistamp/scene_markers", "the scene's obstacles and "
                                       "the runtime collision objects"))
        object_topic = str(fixed("collision_object_topic", "/collision_object", "collision object changes (ADD, "
                                 "REMOVE, APPEND, MOVE); empty: only the services"))
        object_type = str(fixed("collision_object_type", "vistamp_msgs/msg/CollisionObject", "its message type: "
                                "vistamp_msgs/msg/CollisionObject or moveit_msgs/msg/CollisionObject"))
        cache_dir = str(fixed("cache_dir", "", "VI-tree and roadmap files; empty: $ROS_HOME/vistamp/<scene>-<robot>"))
        self.autosave_period = _float_param(fixed("autosave_period", 300.0, "seconds between cache saves, >= 0; 0: "
                                                  "only on shutdown", True), "autosave_period")
        self.velocity_scale = _float_param(live("velocity_scale", 0.5, "share of the joint velocity limits, in "
                                                "(0, 1]", True), "velocity_scale")
        self.acceleration_scale = _float_param(live("acceleration_scale", 0.5, "share of the joint acceleration "
                                                    "limits, in (0, 1]", True), "acceleration_scale")
        prebuild = bool(fixed("prebuild", False, "build or load the VI-tree and VIR's clusters right after start"))
        self.tf_timeout = _float_param(fixed("tf_timeout", 0.5, "seconds a request waits for a transform of its "
                                             "frame that has not arrived yet, >= 0", True), "tf_timeout")
        base_fallback = str(fixed("base_fallback", "last_or_scene_start", "base pose of starts without base "
                                  f"joints: {', '.join(BASE_FALLBACKS)}"))
        cap_default = RoadmapCap()
        roadmap_max_nodes = fixed("roadmap_max_nodes", cap_default.max_nodes, "nodes a persistent roadmap may hold, "
                                  ">= 100; above, it is pruned to 90 % (smallest components first)")
        roadmap_max_mb = _float_param(fixed("roadmap_max_mb", cap_default.max_mb, "MB a persistent roadmap's arrays "
                                            "may take, > 0; above, it is pruned likewise", True), "roadmap_max_mb")

        problems = []
        if node.get_parameter("use_sim_time").value:
            problems.append("use_sim_time is not supported: the node's timers run on the system clock")
        if default_planner not in PLANNERS:
            problems.append(f"default_planner {default_planner!r} is not one of {', '.join(PLANNERS)}")
        if not (0.0 < default_alpha <= 1.0):
            problems.append(f"default_alpha must be in (0, 1], got {default_alpha}")
        if not (np.isfinite(max_time_limit) and max_time_limit >= MIN_TIME_LIMIT):
            problems.append(f"max_time_limit must be >= {MIN_TIME_LIMIT:g} s, got {max_time_limit}")
        if not (MIN_TIME_LIMIT <= default_time_limit <= max_time_limit):
            problems.append(f"default_time_limit must be in [{MIN_TIME_LIMIT:g}, max_time_limit = {max_time_limit}] s, "
                            f"got {default_time_limit}")
        for name, value in (("velocity_scale", self.velocity_scale), ("acceleration_scale", self.acceleration_scale)):
            if not (0.0 < value <= 1.0):
                problems.append(f"{name} must be in (0, 1], got {value}")
        if not (np.isfinite(self.tf_timeout) and self.tf_timeout >= 0):
            problems.append(f"tf_timeout must be >= 0 s, got {self.tf_timeout}")
        if not (np.isfinite(self.autosave_period) and self.autosave_period >= 0):
            problems.append(f"autosave_period must be >= 0 s, got {self.autosave_period}")
        if interface not in ("action", "topic"):
            problems.append(f"execution_interface must be action or topic, got {interface!r}")
        for name, value in (("controller_timeout", controller_timeout), ("start_tolerance", self.start_tolerance),
                            ("joint_states_max_age", self.state_max_age)):
            if not (np.isfinite(value) and value > 0):
                problems.append(f"{name} must be > 0, got {value}")
        if not (np.isfinite(self.max_deviation) and self.max_deviation >= 0):
            problems.append(f"trajectory_max_deviation must be >= 0 rad, got {self.max_deviation}")
        if isinstance(roadmap_max_nodes, bool) or not isinstance(roadmap_max_nodes, int) or roadmap_max_nodes < 100:
            problems.append(f"roadmap_max_nodes must be an integer >= 100, got {roadmap_max_nodes!r}")
        if not (np.isfinite(roadmap_max_mb) and roadmap_max_mb > 0):
            problems.append(f"roadmap_max_mb must be > 0, got {roadmap_max_mb}")
        if base_fallback not in BASE_FALLBACKS:
            problems.append(f"base_fallback must be one of {', '.join(BASE_FALLBACKS)}, got {base_fallback!r}")
        if not (np.isfinite(aperture) and 0.0 <= aperture < 180.0):
            problems.append(f"fov_aperture_deg must be in [0, 180) deg (0 = robot default), got {aperture}")
        if not (np.isfinite(fov_range) and fov_range >= 0.0):
            problems.append(f"fov_range must be >= 0 m (0 = robot default), got {fov_range}")
        if not description_timeout > 0:
            problems.append(f"robot_description_timeout must be > 0 s, got {description_timeout}")
        try:
            object_msg_cls = import_message_type(
                object_type, ("header", "id", "pose", "primitives", "primitive_poses", "meshes", "mesh_poses",
                              "operation"), "a CollisionObject-like message", PlannerConfigError)
        except PlannerConfigError as exc:
            problems.append(f"collision_object_type: {exc}")
        if problems:
            raise PlannerConfigError("; ".join(problems))

        try:
            self.scene = load_scene(scene_name)
        except (SceneError, OSError, ValueError) as exc:
            raise PlannerConfigError(f"cannot load scene {scene_name!r}: {exc}") from None
        except Exception as exc:  # noqa: BLE001 - anything else from a broken file is still a config error
            raise PlannerConfigError(f"cannot load scene {scene_name!r}: {type(exc).__name__}: {exc}") from None
        robot_name = robot_name or self.scene.default_robot
        if not robot_name:
            raise PlannerConfigError(f"parameter robot is empty and scene {scene_name!r} names no default_robot")
        urdf_override = None
        if description_topic:
            from vistamp_ros.ros.robot_description import (RobotDescriptionTimeout, description_sha, store_description,
                                                           wait_for_robot_description)

            try:
                text = wait_for_robot_description(node, description_topic, description_timeout)
            except RobotDescriptionTimeout as exc:
                raise PlannerConfigError(str(exc)) from None
            urdf_override = store_description(text, default_cache_dir("robot", "description").parent / "robot_description")
            log.info(f"robot description from {description_topic}: {len(text)} bytes, sha256 "
                     f"{description_sha(text)[:16]} ({urdf_override})")
        try:
            self.robot = load_robot(robot_name, urdf=urdf_override)
        except (RobotError, OSError, ValueError) as exc:
            raise PlannerConfigError(f"cannot load robot {robot_name!r}: {exc}") from None
        except Exception as exc:  # noqa: BLE001
            raise PlannerConfigError(f"cannot load robot {robot_name!r}: {type(exc).__name__}: {exc}") from None
        robot = self.robot
        log.info(f"robot {robot.name} ({robot.urdf_path}): {robot.ik_summary}")

        fov = None
        if aperture > 0 or fov_range > 0:
            try:
                fov = FieldOfView(half_angle=np.deg2rad(aperture) / 2 if aperture > 0 else robot.fov.half_angle,
                                  range=fov_range if fov_range > 0 else robot.fov.range)
            except ValueError as exc:
                raise PlannerConfigError(f"bad beam: {exc}") from None
        self.cache_dir = Path(cache_dir).expanduser() if cache_dir else default_cache_dir(self.scene.name, robot.name)
        from vistamp_ros.planning.cache_io import CacheDirBusy, CacheDirLock

        try:
            self.cache_lock = CacheDirLock(self.cache_dir)  # one node per cache_dir: last writer would win
        except CacheDirBusy as exc:
            raise PlannerConfigError(str(exc)) from None
        except OSError as exc:
            raise PlannerConfigError(f"cannot create or lock cache_dir {self.cache_dir}: {exc}") from None
        if self.cache_lock.removed:
            log.warning(f"removed {len(self.cache_lock.removed)} unfinished cache file(s) a killed save left in "
                        f"{self.cache_dir}: {', '.join(self.cache_lock.removed)}")
        options = SessionOptions(max_time_limit=max_time_limit,
                                 roadmap_cap=RoadmapCap(max_nodes=roadmap_max_nodes, max_mb=roadmap_max_mb))
        try:
            self.session = PlanningSession(robot, self.scene, fov=fov, cache_dir=self.cache_dir, options=options)
        except Exception as exc:  # noqa: BLE001 - e.g. a scene mesh the collision library rejects
            raise PlannerConfigError(f"cannot set up planning for robot {robot.name!r} in scene "
                                     f"{self.scene.name!r}: {type(exc).__name__}: {exc}") from None
        self.fov = self.session.fov
        self.req_config = config_for(robot, self.scene, self.planning_frame, default_planner, tuple(PLANNERS),
                                     arm_prefix=self.driver_prefix, base_fallback=base_fallback,
                                     max_time_limit=max_time_limit, default_alpha=default_alpha,
                                     default_time_limit=default_time_limit)
        self.joint_cache = JointStateCache()
        self._lock = threading.Lock()  # the session: plans, saves and the prebuild never overlap
        self.stopping = threading.Event()  # set on SIGINT/SIGTERM: the request in flight is abandoned (PREEMPTED)
        self._events_logged = 0
        self._saved_signature = None
        self.n_requests = 0
        self._in_flight = threading.Condition()  # guards _n_in_flight: requests in the service callback
        self._n_in_flight = 0

        log.info(f"scene '{self.scene.name}' ({self.scene.source}), robot '{robot.name}' ({robot.dof} joints: "
                 f"{', '.join(robot.joint_names)}), beam aperture {np.rad2deg(2 * self.fov.half_angle):.1f} deg, "
                 f"range {self.fov.range:g} m, planning frame '{self.planning_frame}'")
        log.info(f"cache dir {self.cache_dir}")
        for planner in roadmap_planners():  # cheap: load the roadmaps whose files exist (stale/corrupt -> events)
            if (self.cache_dir / f"roadmap_{planner}.npz").exists():
                self.session.roadmap(planner)
        if not any((self.cache_dir / f"roadmap_{p}.npz").exists() for p in roadmap_planners()):
            log.info("no roadmap cache yet: roadmaps grow from empty")
        self._log_events()
        self._saved_signature = self._signature()

        self.service_group = MutuallyExclusiveCallbackGroup()
        self.state_group = ReentrantCallbackGroup()
        # best effort matches reliable and best-effort publishers alike; only the newest state matters
        state_qos = QoSProfile(depth=50, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.state_sub = node.create_subscription(JointState, joint_states_topic, self._on_joint_state, state_qos,
                                                  callback_group=self.state_group)
        # /tf_static and /tf in the reentrant group: a request waiting for a transform does not block them
        self.tf = TfListener(node, callback_group=self.state_group)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)

        arm = tuple(robot.arm_joint_names)
        base = tuple(robot.joint_names[:robot.n_base])
        controllers = [ControllerConfig(interface, arm_action if interface == "action" else driver_topic, arm,
                                        tuple(self.driver_prefix + j for j in arm))]
        if base:
            controllers.append(ControllerConfig(interface, base_controller, base, base))
        self.executor = TrajectoryExecutor(node, controllers, controller_timeout)
        self.cancel_service = node.create_service(Trigger, "/vistamp/cancel_execution", self._on_cancel,
                                                  callback_group=self.state_group)
        # the action in the reentrant group: its cancel requests are served while a goal plans or executes
        self._illuminate_lock = threading.Lock()
        self.illuminate_server = ActionServer(node, Illuminate, "/vistamp/illuminate",
                                              execute_callback=self._on_illuminate,
                                              cancel_callback=lambda _goal: CancelResponse.ACCEPT,
                                              callback_group=self.state_group)
        self.full_plan_pub = node.create_publisher(JointTrajectory, full_plan_topic, latched)
        self.marker_pub = node.create_publisher(MarkerArray, marker_topic, latched)
        # Requests are served one at a time; the others wait in the service's reader. The default depth (10) drops
        # the oldest waiting request of a burst without an answer: keep them all (reliable, keep all).
        requests_qos = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        self.service = node.create_service(PlanToIlluminate, SERVICE_NAME, self._on_plan, qos_profile=requests_qos,
                                           callback_group=self.service_group)
        self.objects = ObjectServer(self, object_topic, object_msg_cls, scene_marker_topic, self.service_group,
                                    self.state_group)
        self.autosave_timer = None
        if self.autosave_period > 0:
            self.autosave_timer = node.create_timer(self.autosave_period, self._on_autosave,
                                                    callback_group=self.service_group)
        self.prebuild_timer = None
        if prebuild:
            self.prebuild_timer = node.create_timer(0.01, self._on_prebuild, callback_group=self.service_group)
        node.add_on_set_parameters_callback(self._on_set_parameters)  # after every declaration
        log.info(f"serving /{SERVICE_NAME} (default planner {default_planner}, alpha {default_alpha:g}, time limit "
                 f"{default_time_limit:g} s); start states from {joint_states_topic}; execution through "
                 f"{', '.join(c.name for c in self.executor.controllers)} ({interface}; arm joint prefix "
                 f"'{self.driver_prefix}'), full plans to {full_plan_topic}, markers to "
                 f"{marker_topic} and {scene_marker_topic}; collision objects from "
                 f"{object_topic or '(no topic)'} ({object_type}) and the {APPLY_SERVICE} service; autosave every "
                 f"{self.autosave_period:g} s"
                 + ("; building the VI-tree and VIR clusters first" if prebuild else ""))

    # ------------------------------------------------------------------------------------------------------------
    def session_lock(self) -> threading.Lock:
        """Held around everything that reads or changes the session (plans, scene changes, saves)."""
        return self._lock

    def lookup(self, target: str, source: str, stamp: float) -> np.ndarray:
        """The request parser's frame lookup: /tf_static and /tf, waiting up to tf_timeout for a late transform."""
        return self.tf.lookup(target, source, stamp, timeout=self.tf_timeout)

    def _on_set_parameters(self, params):
        """Runtime parameter changes: the live ones are checked as at start and take effect for the next request
        (set_parameters_atomically: all or none); read-only ones never get here (rclpy refuses them); use_sim_time
        is refused (the node's timers run on the system clock and would stop without a /clock)."""
        from dataclasses import replace

        from rcl_interfaces.msg import SetParametersResult

        from vistamp_ros.planning.problem import alpha_problem, time_limit_problem
        from vistamp_ros.planning.registry import PLANNERS

        def refuse(reason: str):
            self.node.get_logger().warning(f"parameter change refused: {reason}")
            return SetParametersResult(successful=False, reason=reason)

        cfg = {"default_planner": self.req_config.default_planner, "default_alpha": self.req_config.default_alpha,
               "default_time_limit": self.req_config.default_time_limit, "velocity_scale": self.velocity_scale,
               "acceleration_scale": self.acceleration_scale}
        for prm in params:
            name, value = prm.name, prm.value
            if name == "use_sim_time":
                if value:
                    return refuse("use_sim_time: this node runs on the system clock (its autosave timer would stop "
                                  "without a /clock publisher)")
                continue
            if name not in cfg:
                continue
            if name == "default_planner":
                if str(value) not in PLANNERS:
                    return refuse(f"default_planner {value!r} is not one of {', '.join(PLANNERS)}")
                cfg[name] = str(value)
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return refuse(f"{name} must be a number, got {value!r}")
            cfg[name] = float(value)
        problem = (alpha_problem(cfg["default_alpha"])
                   or time_limit_problem(cfg["default_time_limit"], self.req_config.max_time_limit))
        if problem:
            return refuse(f"default_alpha / default_time_limit: {problem}")
        for name in ("velocity_scale", "acceleration_scale"):
            if not (np.isfinite(cfg[name]) and 0.0 < cfg[name] <= 1.0):
                return refuse(f"{name} must be in (0, 1], got {cfg[name]}")
        self.req_config = replace(self.req_config, default_planner=cfg["default_planner"],
                                  default_alpha=cfg["default_alpha"], default_time_limit=cfg["default_time_limit"])
        self.velocity_scale, self.acceleration_scale = cfg["velocity_scale"], cfg["acceleration_scale"]
        return SetParametersResult(successful=True)

    def _log_events(self, log=None) -> None:
        events = self.session.events
        log = log or self.node.get_logger()
        for text in events[self._events_logged:]:
            if text.startswith("discarded"):
                log.warning(f"cache: {text} (rebuilding)")
            else:
                log.info(f"cache: {text}")
        self._events_logged = len(events)

    def _signature(self):
        s = self.session
        built = sum(1 for e in s.events if e.startswith(("built VI-tree", "built VIR clusters")))
        return built, tuple(sorted((k, v["nodes"], v["edges"]) for k, v in s.stats().items()))

    def save(self, reason: str, force: bool = False) -> list[Path]:
        """Save the caches when they changed since the last save (or `force`). Caller holds no lock."""
        with self._lock:
            return self._save_locked(reason, force)

    def _shutdown_logger(self):
        """After SIGINT/SIGTERM the context is down: log under a name without a rosout publisher."""
        if self.node.context.ok():
            return self.node.get_logger()
        from rclpy.logging import get_logger

        return get_logger(f"{self.node.get_name()}_shutdown")

    def _save_locked(self, reason: str, force: bool = False) -> list[Path]:
        log = self._shutdown_logger()
        sig = self._signature()
        if not force and sig == self._saved_signature:
            return []
        t0 = time.perf_counter()
        try:
            written = self.session.save()
        except Exception as exc:  # noqa: BLE001 - a full disk must not kill the node
            log.error(f"saving the caches to {self.cache_dir} failed ({reason}): {type(exc).__name__}: {exc}")
            return []
        self._log_events(log)  # e.g. a directory in a cache file's place, moved aside
        self._saved_signature = sig
        stats = ", ".join(f"{k} {v['nodes']} nodes/{v['edges']} edges" for k, v in self.session.stats().items())
        log.info(f"saved {len(written)} cache file(s) to {self.cache_dir} ({reason}; {stats or 'no roadmap'}) "
                 f"in {time.perf_counter() - t0:.2f} s")
        return written

    def _on_autosave(self) -> None:
        try:
            self.save("autosave")
        except Exception as exc:  # noqa: BLE001
            self.node.get_logger().error(f"autosave failed: {type(exc).__name__}: {exc}")

    def _on_prebuild(self) -> None:
        self.prebuild_timer.cancel()
        log = self.node.get_logger()
        try:
            with self._lock:  # requests wait for it (one callback group)
                for name, build in (("VI-tree", self.session.vi_tree), ("VIR clusters", self.session.vir_clusters)):
                    t0 = time.perf_counter()
                    log.info(f"prebuild: loading or building the {name}")
                    build()
                    self._log_events()
                    log.info(f"prebuild: {name} ready after {time.perf_counter() - t0:.1f} s")
                    self._save_locked(f"after prebuilding the {name}")
        except Exception as exc:  # noqa: BLE001
            log.error(f"prebuild failed (built on demand instead): {type(exc).__name__}: {exc}")

    def _on_joint_state(self, msg) -> None:
        error = self.joint_cache.update(msg, received=self.node.get_clock().now().nanoseconds * 1e-9)
        if error is not None:
            self.node.get_logger().warning(f"ignoring malformed {error}", throttle_duration_sec=5.0)

    # ------------------------------------------------------------------------------------------------------------
    def _on_plan(self, request, response, progress=None, canceled=None):
        """The service (and the Illuminate action, with ``progress(phase, fraction, error)`` and ``canceled()``)."""
        from vistamp_ros.planning.status import Status, error_source

        self.n_requests += 1
        t0 = time.perf_counter()
        with self._in_flight:
            self._n_in_flight += 1
        try:
            response = self._serve(request, response, t0, progress, canceled)
            response.error_source = error_source(response.result_code, response.planner)
            return response
        except Exception as exc:  # noqa: BLE001 - nothing may escape the callback

            self.node.get_logger().error(f"request {self.n_requests} failed with an internal error:\n"
                                         f"{traceback.format_exc()}")
            fresh = self._PlanToIlluminate.Response()
            fresh.result_code = int(Status.INTERNAL_ERROR)
            fresh.message = f"internal error: {type(exc).__name__}: {exc}"
            fresh.planner = str(getattr(request, "planner", "")) or self.req_config.default_planner
            fresh.planning_time = time.perf_counter() - t0
            fresh.error_source = error_source(Status.INTERNAL_ERROR)
            return fresh
        finally:
            with self._in_flight:
                self._n_in_flight -= 1
                self._in_flight.notify_all()

    def begin_shutdown(self) -> None:
        """SIGINT/SIGTERM: the request in flight stops planning (or executing) with PREEMPTED, and so does any
        request after it."""
        self.stopping.set()
        self.executor.cancel()

    def wait_for_requests(self, abort: threading.Event, timeout: float) -> bool:
        """Wait until no request is being served (True), ``abort`` is set or ``timeout`` s pass (False). The
        executor's worker thread sends the answer right after the callback returns, without the spin loop, so
        after this (and a moment for that send) the client has its answer."""
        deadline = time.monotonic() + timeout
        with self._in_flight:
            while self._n_in_flight:
                if abort.is_set() or time.monotonic() > deadline:
                    return False
                self._in_flight.wait(0.1)
        return True


    def _serve(self, request, response, t0: float, progress=None, canceled=None):
        from vistamp_ros.planning.status import Status
        from vistamp_ros.planning.executable import executable_trajectory
        from vistamp_ros.planning.smooth_trajectory import BlendOptions
        from vistamp_ros.robot.kinematics import flashlight_ray, flashlight_rays
        from vistamp_ros.ros import conversions as conv
        from vistamp_ros.ros.markers import plan_markers
        from vistamp_ros.ros.requests import RequestError, parse_request

        log = self.node.get_logger()
        robot = self.robot
        parsed = parse_request(request, self.req_config, self.joint_cache, frames=self)
        if self.stopping.is_set():
            parsed = RequestError(Status.PREEMPTED, "the planner node is shutting down: request not served")
        elif not isinstance(parsed, RequestError) and parsed.execute and not self.execution_enabled:
            parsed = RequestError(Status.EXECUTION_DISABLED, "execute: true, but this node may not move the robot "
                                  "(parameter execution_enabled is false; set it at start to allow execution)")
        if isinstance(parsed, RequestError):
            response.result_code = int(parsed.status)
            response.message = parsed.message
            response.planner = str(request.planner).strip() or self.req_config.default_planner
            response.planning_time = time.perf_counter() - t0
            self._fill_roadmap_stats(response, response.planner)
            log.warning(f"request {self.n_requests} rejected: {parsed.status.name}: {parsed.message}")
            return response

        now = self.node.get_clock().now()
        response.planner = parsed.planner
        response.planned_target = conv.sphere_to_msg(parsed.target, frame_id=self.planning_frame, stamp=now)
        c = parsed.target.center
        log.info(f"request {self.n_requests}: {parsed.planner} for target [{c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}] r "
                 f"{parsed.target.radius:.3f} m ({parsed.target_source}), start from {parsed.start_source}, alpha "
                 f"{parsed.alpha:g}, time limit {parsed.time_limit:g} s, seed {parsed.seed}"
                 + (", execute" if parsed.execute else ""))
        with self._lock:
            self.objects.apply_pending_locked()  # the scene as of this request: changes queued before it
            result = self.session.plan(parsed.start_q, parsed.target, planner=parsed.planner, alpha=parsed.alpha,
                                       time_limit=parsed.time_limit, seed=parsed.seed,
                                       target_objects=parsed.target_objects, abandon=self.stopping)
            self._log_events()
            self._fill_roadmap_stats(response, parsed.planner)
        response.planning_time = float(result.planning_time)
        if not result.success:
            response.result_code = int(result.status)
            response.message = f"{parsed.planner}: {result.message}"
            log.warning(f"request {self.n_requests}: {Status(result.status).name}: {result.message} "
                        f"({result.planning_time:.2f} s)")
            self.marker_pub.publish(plan_markers(parsed.target, self.planning_frame, now, ok=False))
            return response

        with self._lock:  # the world the trajectory is re-verified in must not change meanwhile
            traj = executable_trajectory(robot, self.session.world.exact, result.path, self.velocity_scale,
                                         self.acceleration_scale, self.session.options.verify_resolution,
                                         BlendOptions(max_deviation=self.max_deviation))
        times, positions = traj.times, traj.positions
        names = tuple(robot.joint_names)
        response.trajectory = conv.trajectory_to_msg(times, positions, names, velocities=traj.velocities,
                                                     accelerations=traj.accelerations)
        response.trajectory_method = traj.method
        response.goal_state = conv.config_to_joint_state(result.goal, names, stamp=now)
        response.visible_fraction = float(result.visible_fraction)
        response.path_length = float(result.stats.get("path_length", 0.0))
        response.result_code = int(Status.SUCCESS)
        timing = (f"{traj.method}" + (f", within {traj.deviation:.3f} rad of the verified path, re-verified"
                                      if traj.method == "blended" else "") + "".join(f"; {n}" for n in traj.notes))
        summary = (f"{result.message}; {len(result.path)} waypoints, {len(times)} trajectory points over "
                   f"{times[-1]:.2f} s ({timing}); target from {parsed.target_source}; start from "
                   f"{parsed.start_source}")
        if parsed.execute:
            if len(times) < 2:
                summary += "; execute: the start already sees the target, nothing sent"
            else:
                self.full_plan_pub.publish(response.trajectory)
                outcome = self._execute(traj, result.goal, progress, canceled)
                response.execution_time = float(outcome.duration)
                if outcome.status != Status.SUCCESS:
                    response.result_code = int(outcome.status)
                    response.message = f"planned, but not executed to the end: {outcome.message} ({summary})"
                    log.error(f"request {self.n_requests}: {outcome.status.name}: {outcome.message}")
                    return response
                summary += f"; executed: {outcome.message}"
        response.message = summary
        apexes, _axes = flashlight_rays(robot, positions)
        self.marker_pub.publish(plan_markers(parsed.target, self.planning_frame, now,
                                             goal_ray=flashlight_ray(robot, result.goal), fov=self.fov,
                                             apex_path=apexes))
        log.info(f"request {self.n_requests}: SUCCESS in {result.planning_time:.2f} s, visible fraction "
                 f"{result.visible_fraction:.3f}, path length {response.path_length:.3f}, {len(times)} points, "
                 f"roadmap {response.roadmap_nodes} nodes")
        return response

    def _execute(self, traj, goal, progress=None, canceled=None):
        """Check the start against /joint_states, then run ``traj`` on the controllers (ros/execution.py)."""
        from vistamp_ros.planning.status import Status
        from vistamp_ros.ros.execution import ExecutionOutcome, check_start

        robot = self.robot
        names = tuple(robot.joint_names)
        moving = np.ptp(traj.positions, axis=0) > 1e-9
        unserved = [j for j, m in zip(names, moving) if m and self.executor.controller_for(j) is None]
        if unserved:
            return ExecutionOutcome(Status.BASE_NOT_CONFIGURED, f"the plan moves {', '.join(unserved)} and no "
                                    "controller is configured for them (parameter base_controller): nothing was "
                                    "sent, the arm does not move alone")
        served = list(self.executor.controllers)
        joints = tuple(j for c in served for j in c.joints)
        ros_joints = tuple(r for c in served for r in c.ros_joints)
        cols = [names.index(j) for j in joints]
        # The state subscription may lag behind while this thread timed and re-verified the trajectory: give a
        # queued /joint_states up to joint_states_max_age to arrive before calling the state stale.
        deadline = time.monotonic() + self.state_max_age
        while time.monotonic() < deadline:
            stamps, now = self.joint_cache.stamps(), self.node.get_clock().now().nanoseconds * 1e-9
            if any(r not in stamps for r in ros_joints) or all(now - stamps[r] <= self.state_max_age
                                                                for r in ros_joints):
                break
            time.sleep(0.01)
        values, error, _n = self.joint_cache.snapshot()
        if error is not None:
            return ExecutionOutcome(Status.ROBOT_STATE_STALE, f"the newest /joint_states is malformed ({error}): "
                                    "nothing was sent")
        now = self.node.get_clock().now().nanoseconds * 1e-9
        refused = check_start(traj.positions[0, cols], joints, ros_joints, values, self.joint_cache.stamps(), now,
                              self.start_tolerance, self.state_max_age)
        if refused is not None:
            return refused
        if canceled is not None and canceled():
            return ExecutionOutcome(Status.PREEMPTED, "canceled before the execution started: nothing was sent")
        def on_feedback(t, error):
            if progress is not None:
                progress("executing", min(1.0, t / max(traj.duration, 1e-9)), error)

        on_feedback(0.0, 0.0)
        outcome = self.executor.execute(traj.times, traj.positions, traj.velocities, traj.accelerations, names,
                                        on_feedback=on_feedback, should_cancel=canceled)
        if outcome.status == Status.SUCCESS and all(c.interface == "action" for c in served):
            done = self.node.get_clock().now().nanoseconds * 1e-9
            deadline = time.monotonic() + 0.5  # the controller's first /joint_states after its result
            while time.monotonic() < deadline and min(self.joint_cache.stamps().get(r, 0.0) for r in ros_joints) < done:
                time.sleep(0.005)
            values, _e, _n = self.joint_cache.snapshot()
            if all(r in values for r in ros_joints):
                off = np.abs(np.array([values[r] for r in ros_joints]) - np.asarray(goal)[cols]).max()
                outcome = ExecutionOutcome(outcome.status, f"goal reached in {outcome.duration:.2f} s; /joint_states "
                                           f"within {off:.4f} rad of the planned goal", outcome.duration)
        return outcome

    def _on_illuminate(self, goal_handle):
        """The Illuminate action: plan_to_illuminate with execute, feedback of the phase and progress, cancel."""
        from vistamp_msgs.action import Illuminate

        from vistamp_ros.planning.status import Status

        g = goal_handle.request
        request = self._PlanToIlluminate.Request(target=g.target, target_cloud=g.target_cloud,
                                                 start_state=g.start_state, planner=g.planner,
                                                 min_visible_fraction=g.min_visible_fraction, time_limit=g.time_limit,
                                                 execute=True, seed=g.seed)

        def progress(phase, fraction, error):
            goal_handle.publish_feedback(Illuminate.Feedback(phase=phase, progress=float(fraction),
                                                             tracking_error=float(error)))

        progress("planning", 0.0, 0.0)
        with self._illuminate_lock:  # one action goal at a time; the service waits on the session lock as before
            resp = self._on_plan(request, self._PlanToIlluminate.Response(), progress,
                                 lambda: goal_handle.is_cancel_requested)
        result = Illuminate.Result(result_code=resp.result_code, message=resp.message,
                                   error_source=resp.error_source, trajectory=resp.trajectory,
                                   goal_state=resp.goal_state, visible_fraction=resp.visible_fraction,
                                   planning_time=resp.planning_time, execution_time=resp.execution_time,
                                   planner=resp.planner, planned_target=resp.planned_target)
        if goal_handle.is_cancel_requested:
            if resp.result_code == Status.SUCCESS:  # the cancel came after the controller's result
                goal_handle.succeed()
            else:
                goal_handle.canceled()
        elif resp.result_code == Status.SUCCESS:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    def _on_cancel(self, _request, response):
        response.success = self.executor.cancel()
        response.message = "canceling the running execution" if response.success else "nothing is being executed"
        self.node.get_logger().warning(f"cancel_execution: {response.message}")
        return response

    def _fill_roadmap_stats(self, response, planner: str) -> None:
        st = self.session.stats().get(planner)
        if st:
            response.roadmap_nodes = int(st["nodes"])
            response.roadmap_edges = int(st["edges"])
            response.roadmap_components = int(st["components"])

    # ------------------------------------------------------------------------------------------------------------
    def close(self, timeout: float | None = None, abort: threading.Event | None = None) -> bool:
        """Final save; False when the caches could not be saved. Waits for a request in flight (at most `timeout`
        s, default max_time_limit + 30 s, or until `abort` is set - a second SIGINT/SIGTERM)."""
        if self._closed:
            return True
        self._closed = True
        for timer in (self.autosave_timer, self.prebuild_timer):
            if timer is not None:
                timer.cancel()
        wait = timeout if timeout is not None else self.session.options.max_time_limit + 30.0
        log = self._shutdown_logger()
        deadline = time.monotonic() + wait
        told = False
        while not self._lock.acquire(timeout=0.2):
            if not told:
                log.info("shutdown: waiting for the request in flight before saving (signal again to skip)")
                told = True
            if time.monotonic() > deadline or (abort is not None and abort.is_set()):
                log.error("shutdown: a request is still planning; caches NOT saved")
                return False
        try:
            sig = self._signature()
            self._save_locked("shutdown", force=False)
            return self._saved_signature == sig
        finally:
            self._lock.release()
            self.cache_lock.release()


class StopSignal:
    """SIGINT / SIGTERM -> an event (our own handlers instead of rclpy's, see `main`). A second signal sets
    `force`: stop waiting for a request in flight before the final save."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.force = threading.Event()
        self.signum: int | None = None

    def install(self) -> "StopSignal":
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, _frame) -> None:
        if self.event.is_set() and not self.force.is_set():
            self.force.set()
            # whatever is still running (an uninterruptible build): leave within 10 s, caches not saved
            exit_watchdog(10.0, EXIT_NOT_SAVED)
        self.signum = signum
        self.event.set()


def run_nodes(nodes, stop: StopSignal, num_threads: int = 4) -> None:
    """Spin the nodes in one MultiThreadedExecutor until `stop` fires or the context is shut down.

    The loop wakes every 0.25 s to look at `stop` (Python signal handlers only run between the executor's waits).
    """
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

    context = nodes[0].context
    executor = MultiThreadedExecutor(num_threads=num_threads, context=context)
    for n in nodes:
        executor.add_node(n)
    try:
        while not stop.event.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.25)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown(timeout_sec=2.0)


def answer_in_flight(pn: PlannerNode, stop: StopSignal) -> None:
    """After a signal: the request in flight (if any) is abandoned and answered PREEMPTED before the caches are
    saved; a second signal stops waiting for it."""
    if stop.signum is None:
        return
    log = pn._shutdown_logger()
    log.info(f"signal {signal.Signals(stop.signum).name}: abandoning the request in flight (if any), answering it, "
             "then saving and stopping")
    pn.begin_shutdown()  # the request in flight stops searching: the save need not wait for its limit
    if pn.wait_for_requests(stop.force, pn.session.options.max_time_limit + 30.0):
        time.sleep(0.2)  # the worker thread's send_response, right after the callback returned
    else:
        log.warning("shutdown: the request in flight was not answered (a second signal)")


def exit_watchdog(seconds: float, code: int = 0) -> None:
    """After the caches are saved nothing important is left: if tearing down the middleware hangs for `seconds`,
    dump every thread's stack to stderr (for the bug report) and leave with `code`."""
    import faulthandler

    def _watch():
        time.sleep(seconds)
        sys.stderr.write(f"{os.path.basename(sys.argv[0])}: shutdown still not finished after {seconds:g} s; stacks:\n")
        faulthandler.dump_traceback(all_threads=True)
        sys.stderr.flush()
        os._exit(code)

    threading.Thread(target=_watch, name="exit_watchdog", daemon=True).start()


def init_ros(args) -> StopSignal:
    """rclpy.init without rclpy's signal handlers, and ours installed (SIGINT and SIGTERM both save and stop)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    stay_on_machine()  # loopback-only sockets when discovery is LOCALHOST (ros/dds.py)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    return StopSignal().install()


def main(argv=None) -> int:
    from vistamp_ros.ros.params import print_help_if_asked

    if print_help_if_asked(argv if argv is not None else sys.argv, __doc__, "planner_node"):
        return 0
    import rclpy
    from rclpy.logging import get_logger

    stop = init_ros(argv if argv is not None else sys.argv)
    try:
        try:
            pn = PlannerNode()
        except PlannerConfigError as exc:
            get_logger(NODE_NAME).fatal(f"cannot start: {exc}")
            return EXIT_CONFIG_ERROR
        saved = True
        try:
            run_nodes([pn.node], stop)
            answer_in_flight(pn, stop)
        finally:
            saved = pn.close(abort=stop.force)
            pn._shutdown_logger().info("planner_node stopped" + ("" if saved else " (caches NOT saved: exit 1)"))
            exit_watchdog(15.0, 0 if saved else EXIT_NOT_SAVED)
            pn.executor.close()
            pn.node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0 if saved else EXIT_NOT_SAVED


if __name__ == "__main__":
    sys.exit(main())
