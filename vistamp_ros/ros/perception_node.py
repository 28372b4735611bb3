"""perception_node: ZED object detections -> the target sphere (and, optionally, a plan request).

    ros2 run vistamp_ros perception_node --ros-args -p labels:="[mug, pen_holder]" -p auto_plan:=true

Subscribes to ``detections_topic`` (the ZED wrapper's ``zed_msgs/msg/ObjectsStamped``; msg_defs/zed_msgs builds it
from zed-ros2-interfaces 5.3.0 where no ROS install has it),
keeps the objects passing the label / confidence / tracking-state filters, and publishes the minimum enclosing
sphere of their 3D boxes as ``vistamp_msgs/TargetSphere`` on ``target_topic`` (reliable, transient local: a late
subscriber gets the latest target) and as a ``visualization_msgs/Marker`` (SPHERE) on ``marker_topic``.

Parameters (defaults in brackets):
  detections_topic [/zed/zed_node/obj_det/objects], message_type [zed_msgs/msg/ObjectsStamped] (any type with
  the zed_msgs fields; a type whose package is not installed is a fatal error with a clear log),
  detections_qos [reliable] (the ZED wrapper's default; a large message - hundreds of objects, ~1 MB - arrives
  whole, where best effort lost messages from ~600 KB) or best_effort (also matches a best-effort publisher),
  labels [["mug", "pen_holder"]] (case-insensitive; empty or ["*"] = any label),
  min_confidence [50.0] (ZED confidence is 0..100), max_object_size [3.0 m] (box diagonal) and max_distance [40 m]
  (largest corner coordinate): implausible boxes (e.g. float32-max corners) are rejected,
  allowed_tracking_states [[1]] (0 OFF, 1 OK, 2 SEARCHING = occluded and extrapolated, 3 TERMINATE; add 2 to keep
  briefly occluded objects),
  hold_time [1.0 s]: an object kept within this time (header stamps) stays in the target while it is briefly filtered
  out or missing (a track ending in TERMINATE/OFF is dropped at once); 0 = use each message alone,
  target_topic [/vistamp/target_sphere], marker_topic [/vistamp/target_marker],
  frame_id [""]: overrides the detections' header.frame_id; planning_frame [world]: detections in another frame
  (the ZED wrapper's camera frame) are transformed into it with /tf_static and /tf at their stamp; a message whose
  transform is not known yet is ignored with a warning naming both frames (never waited for: the callback would
  block the node's executor), "" publishes the sphere in the detections' own frame,
  auto_plan [false]: call ``service_name`` [/plan_to_illuminate] (vistamp_msgs/srv/PlanToIlluminate) asynchronously
  when the sphere moved by more than replan_distance [0.05 m] (centre shift or radius change) since the last
  request and at least debounce [1.0 s] passed since it; one request in flight at a time, forgotten after
  request_timeout [120 s]; planner [""] (node default), min_visible_fraction [0.0], time_limit [0.0], execute
  [false], seed [0] are passed on; the result code and message are logged. The sphere's object_ids name the
  detected obstacles it encloses (they collide but do not occlude their own target).
  obstacle_topic [/collision_object] ("" = off): every detection passing the confidence and tracking filters whose
  label is in obstacle_labels [["*"]] (any label) is published there as a vistamp_msgs/CollisionObject box,
  padded by obstacle_padding [0.03 m] per side, id obstacle_prefix [detected/] + label + "_" + label_id; ADD when
  it appears or moved by more than obstacle_update_distance [0.02 m], REMOVE when its track ends or it was not seen
  for hold_time; all current ones are sent again every obstacle_republish_period [2.0 s] (0 = never) for a planner
  that started later (the planner ignores an ADD that changes nothing). See vistamp_ros/ros/detected_obstacles.py.

Bad input never stops the node: each problem (no usable object, wrong frame, broken message) is logged as a warning
saying why, at most once per ``warn_period`` [5 s] per kind of problem.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from vistamp_ros.ros.perception import (
    DEFAULT_LABELS,
    DEFAULT_MIN_CONFIDENCE,
    DEFAULT_TRACKING_STATES,
    MAX_DISTANCE,
    MAX_OBJECT_SIZE,
    TRACKING_OFF,
    TRACKING_TERMINATE,
    NoUsableObject,
    scan_objects,
    sphere_from_boxes,
)
from vistamp_ros.ros.dds import stay_on_machine
from vistamp_ros.ros.detected_obstacles import ObstacleTracker, obstacle_id
from vistamp_ros.ros.params import declarer, float_param, setup_or_destroy
from vistamp_ros.ros.params import import_message_type as _import_type
from vistamp_ros.ros.tf_buffer import TfListener

NODE_NAME = "perception_node"


def object_keys(kept) -> list[tuple]:
    """A key per kept object: (label, label_id), the track's identity; objects of one message sharing it (no
    tracking: ZED reports the same id) get (label, label_id, n) for their n-th occurrence, so none hides another."""
    seen: dict[tuple, int] = {}
    keys = []
    for k in kept:
        base = (k.label, k.label_id)
        n = seen.get(base, 0)
        seen[base] = n + 1
        keys.append(base if n == 0 else (*base, n))
    return keys


class PerceptionConfigError(RuntimeError):
    pass


def import_message_type(name: str):
    """"pkg/msg/Name" -> the generated class; PerceptionConfigError with a clear reason otherwise."""
    return _import_type(name, ("header", "objects"), "a ZED ObjectsStamped-like message", PerceptionConfigError,
                        {"zed_msgs": " (install the ZED ROS 2 interfaces, zed_msgs, and source their setup)"})


def _string_list(value, name: str) -> list[str]:
    if value is None:
        return []
    if isinstance(value, str):
        items = [x.strip() for x in value.split(",")]
    else:
        items = [str(x).strip() for x in list(value)]
    items = [x for x in items if x]
    if items == ["*"]:
        return []
    if "*" in items:
        raise PerceptionConfigError(f"parameter {name}: '*' must be alone")
    return items


def _int_list(value, name: str) -> list[int]:
    if value is None:
        return []
    if isinstance(value, str):
        value = [x for x in value.split(",") if x.strip()]
    try:
        return [int(x) for x in list(value)]
    except (TypeError, ValueError):
        raise PerceptionConfigError(f"parameter {name} must be a list of integers, got {value!r}") from None


def _float(value, name: str) -> float:
    """Numeric parameters accept integers too (`-p min_confidence:=50`)."""
    return float_param(value, name, PerceptionConfigError)


def _strip_frame(frame: str) -> str:
    return frame[1:] if frame.startswith("/") else frame


def _stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class PerceptionNode:
    """Wraps an rclpy Node (composition keeps rclpy imports inside the ROS layer and out of module import)."""

    def __init__(self, node_name: str = NODE_NAME, **node_kwargs):
        from rclpy.exceptions import NameValidationException, ParameterException
        from rclpy.node import Node

        self.node = Node(node_name, **node_kwargs)
        setup_or_destroy(self.node, self._setup, PerceptionConfigError, (ParameterException, NameValidationException))

    def _setup(self) -> None:
        from rcl_interfaces.msg import ParameterDescriptor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from visualization_msgs.msg import Marker
        from vistamp_msgs.msg import TargetSphere
        from vistamp_msgs.srv import PlanToIlluminate

        node = self.node
        self._Marker = Marker
        self._PlanToIlluminate = PlanToIlluminate
        dyn = ParameterDescriptor(dynamic_typing=True)

        p = declarer(node)

        self.detections_topic = p("detections_topic", "/zed/zed_node/obj_det/objects")
        self.message_type = p("message_type", "zed_msgs/msg/ObjectsStamped")
        detections_qos = p("detections_qos", "reliable")
        self.labels = _string_list(p("labels", list(DEFAULT_LABELS), dyn), "labels")
        self.min_confidence = _float(p("min_confidence", float(DEFAULT_MIN_CONFIDENCE), dyn), "min_confidence")
        self.max_object_size = _float(p("max_object_size", MAX_OBJECT_SIZE, dyn), "max_object_size")
        self.max_distance = _float(p("max_distance", MAX_DISTANCE, dyn), "max_distance")
        self.tracking_states = _int_list(
            p("allowed_tracking_states", list(DEFAULT_TRACKING_STATES), dyn), "allowed_tracking_states"
        )
        self.hold_time = _float(p("hold_time", 1.0, dyn), "hold_time")
        self.target_topic = p("target_topic", "/vistamp/target_sphere")
        self.marker_topic = p("marker_topic", "/vistamp/target_marker")
        self.frame_override = p("frame_id", "")
        self.planning_frame = p("planning_frame", "world")
        self.auto_plan = bool(p("auto_plan", False))
        self.replan_distance = _float(p("replan_distance", 0.05, dyn), "replan_distance")
        self.debounce = _float(p("debounce", 1.0, dyn), "debounce")
        self.request_timeout = _float(p("request_timeout", 120.0, dyn), "request_timeout")
        self.planner = p("planner", "")
        self.service_name = p("service_name", "/plan_to_illuminate")
        self.min_visible_fraction = _float(p("min_visible_fraction", 0.0, dyn), "min_visible_fraction")
        self.time_limit = _float(p("time_limit", 0.0, dyn), "time_limit")
        self.execute = bool(p("execute", False))
        self.seed = int(p("seed", 0))
        self.warn_period = _float(p("warn_period", 5.0, dyn), "warn_period")
        self.obstacle_topic = p("obstacle_topic", "/collision_object")
        self.obstacle_labels = _string_list(p("obstacle_labels", ["*"], dyn), "obstacle_labels")
        padding = _float(p("obstacle_padding", 0.03, dyn), "obstacle_padding")
        update_distance = _float(p("obstacle_update_distance", 0.02, dyn), "obstacle_update_distance")
        obstacle_prefix = p("obstacle_prefix", "detected/")
        republish = _float(p("obstacle_republish_period", 2.0, dyn), "obstacle_republish_period")
        for name in ("max_object_size", "max_distance"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise PerceptionConfigError(f"{name} must be a positive number of metres, got {getattr(self, name)}")
        if not (np.isfinite(self.min_confidence)):
            raise PerceptionConfigError(f"min_confidence must be finite, got {self.min_confidence}")
        for name, value in (("replan_distance", self.replan_distance), ("debounce", self.debounce),
                            ("hold_time", self.hold_time), ("request_timeout", self.request_timeout),
                            ("obstacle_padding", padding), ("obstacle_update_distance", update_distance),
                            ("obstacle_republish_period", republish)):
            if not (np.isfinite(value) and value >= 0):
                raise PerceptionConfigError(f"parameter {name} must be finite and >= 0, got {value}")
        if detections_qos not in ("best_effort", "reliable"):
            raise PerceptionConfigError(f"detections_qos must be 'best_effort' or 'reliable', got {detections_qos!r}")

        msg_cls = import_message_type(self.message_type)
        if detections_qos == "best_effort":
            sub_qos = qos_profile_sensor_data
        else:
            sub_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.target_pub = node.create_publisher(TargetSphere, self.target_topic, latched)
        self.marker_pub = node.create_publisher(Marker, self.marker_topic, latched)
        self.tf = TfListener(node) if self.planning_frame else None
        self.sub = node.create_subscription(msg_cls, self.detections_topic, self._on_detections, sub_qos)
        self.client = node.create_client(PlanToIlluminate, self.service_name) if self.auto_plan else None
        self.obstacles = ObstacleTracker(padding, self.hold_time, update_distance, obstacle_prefix)
        self.obstacle_pub = None
        if self.obstacle_topic:
            from vistamp_msgs.msg import CollisionObject

            self._CollisionObject = CollisionObject
            self.obstacle_pub = node.create_publisher(CollisionObject, self.obstacle_topic,
                                                      QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
            if republish > 0:
                node.create_timer(republish, self._republish_obstacles)
        self._obstacle_frame = ""
        self.n_obstacle_changes = 0

        self._memory: dict[tuple[str, int], tuple[int, np.ndarray]] = {}
        self._last_stamp_ns: int | None = None
        self._last_warn: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}
        self._inflight = None
        self._inflight_since = 0.0
        self._last_request_sphere = None
        self._last_request_time = -np.inf
        self.n_received = 0
        self.n_published = 0
        self.n_requests = 0
        self.last_sphere = None
        self.last_result = None
        node.get_logger().info(
            f"listening to {self.detections_topic} ({self.message_type}); labels "
            f"{self.labels or 'any'}, confidence >= {self.min_confidence:g}, tracking states "
            f"{self.tracking_states or 'any'}, hold {self.hold_time:g} s; publishing {self.target_topic}"
            + (f"; auto_plan via {self.service_name}" if self.auto_plan else "")
            + (f"; obstacles (labels {self.obstacle_labels or 'any'}, padding {padding:g} m) on {self.obstacle_topic}"
               if self.obstacle_topic else "; no obstacles published")
        )

    # ---------------------------------------------------------------------------------------------------------
    def _warn(self, kind: str, text: str) -> None:
        now = time.monotonic()
        last = self._last_warn.get(kind)
        if last is not None and now - last < self.warn_period:
            self._suppressed[kind] = self._suppressed.get(kind, 0) + 1
            return
        n = self._suppressed.pop(kind, 0)
        extra = f" ({n} similar warnings suppressed)" if n else ""
        self._last_warn[kind] = now
        self.node.get_logger().warning(text + extra)

    def _on_detections(self, msg) -> None:
        self.n_received += 1
        try:
            self._process(msg)
        except Exception as exc:  # noqa: BLE001 - a broken message must never stop the node
            self._warn("bad_message", f"cannot use detection message: {type(exc).__name__}: {exc}")

    def _process(self, msg) -> None:
        frame = self.frame_override or str(msg.header.frame_id)
        to_planning = None
        if self.planning_frame and _strip_frame(frame) != _strip_frame(self.planning_frame):
            try:
                to_planning = self.tf.lookup(self.planning_frame, frame, _stamp_ns(msg.header.stamp) * 1e-9)
            except LookupError as exc:
                self._warn("frame", f"detections ignored: {exc} (publish the camera's extrinsic on /tf_static, "
                                    "e.g. with vistamp-static-tf)")
                return
        stamp_ns = _stamp_ns(msg.header.stamp) or self.node.get_clock().now().nanoseconds
        try:
            scan = scan_objects(msg, self.labels, self.min_confidence, self.tracking_states, self.max_object_size,
                                self.max_distance)
        except NoUsableObject as exc:
            self._warn("bad_message", f"unusable detection message: {exc}")
            return
        held = self._update_memory(msg, scan, stamp_ns)

        def placed(c):  # a box in the camera frame -> the planning frame
            return c if to_planning is None else c @ to_planning[:3, :3].T + to_planning[:3, 3]

        out_frame = self.planning_frame if to_planning is not None else frame
        if self.obstacle_pub is not None:
            self._update_obstacles(msg, placed, out_frame, stamp_ns)
        if not held:
            self._warn("no_object", f"no usable object in detections of {self.detections_topic}: {scan.explain()}")
            return
        corners = [placed(c) for c in held.values()]
        frame = out_frame
        # the obstacles the ball is made of: they must not hide it (TargetSphere.object_ids)
        target_ids = (tuple(dict.fromkeys(obstacle_id(self.obstacles.prefix, key[0], key[1]) for key in held))
                      if self.obstacle_pub is not None else ())
        try:
            sphere = sphere_from_boxes(corners)
        except (NoUsableObject, ValueError) as exc:
            self._warn("bad_message", f"cannot enclose the kept boxes: {exc}")
            return
        if self.obstacle_pub is not None:  # an obstacle still held from an older track of an enclosed object (a
            # re-tracked pen holder keeps its old id until hold_time) is centred in the ball: name it too
            centre = np.asarray(sphere.center, dtype=np.float64)
            inside = [oid for oid, (_size, pose) in sorted(self.obstacles.sent.items())
                      if np.linalg.norm(pose[:3, 3] - centre) <= sphere.radius]
            target_ids = tuple(dict.fromkeys((*target_ids, *inside)))
        self._publish(sphere, frame, msg.header.stamp, target_ids)
        self._maybe_plan(sphere, frame, target_ids)

    def _update_obstacles(self, msg, placed, frame: str, stamp_ns: int) -> None:
        scan = scan_objects(msg, self.obstacle_labels, self.min_confidence, self.tracking_states,
                            self.max_object_size, self.max_distance)
        prefix = self.obstacles.prefix
        boxes = {obstacle_id(prefix, k.label, k.label_id): placed(k.corners) for k in scan.kept}
        ended = {obstacle_id(prefix, r.label, int(getattr(msg.objects[r.index], "label_id", 0)))
                 for r in scan.rejected
                 if int(getattr(msg.objects[r.index], "tracking_state", -1)) in (TRACKING_OFF, TRACKING_TERMINATE)}
        self._obstacle_frame = frame
        for change in self.obstacles.update(boxes, stamp_ns, ended):
            self._send_obstacle(change, frame)

    def _send_obstacle(self, change, frame: str) -> None:
        from vistamp_ros.ros.collision_objects import object_to_msg
        from vistamp_ros.ros.conversions import to_time_msg
        from vistamp_ros.scene.objects import CollisionObject, Shape

        now = self.node.get_clock().now()
        if change.size is None:  # REMOVE: the id alone
            msg = self._CollisionObject(id=change.id, operation=bytes([change.operation]))
            msg.header.frame_id, msg.header.stamp = frame, to_time_msg(now)
        else:
            obj = CollisionObject(change.id, (Shape("box", tuple(float(v) for v in change.size)),), change.pose)
            msg = object_to_msg(obj, self._CollisionObject, frame, now, change.operation)
        self.obstacle_pub.publish(msg)
        self.n_obstacle_changes += 1

    def _republish_obstacles(self) -> None:
        for change in self.obstacles.current():
            self._send_obstacle(change, self._obstacle_frame)

    def _update_memory(self, msg, scan, stamp_ns: int) -> dict[tuple, np.ndarray]:
        """The target's objects: key (``object_keys``) -> corners, kept for hold_time."""
        keys = object_keys(scan.kept)
        if self.hold_time <= 0:
            return {key: k.corners for key, k in zip(keys, scan.kept)}
        if self._last_stamp_ns is not None and stamp_ns < self._last_stamp_ns - 1_000_000_000:
            self._memory.clear()  # time jumped back (bag loop, restarted camera)
        self._last_stamp_ns = stamp_ns
        for rej in scan.rejected:
            obj = msg.objects[rej.index]
            state = int(getattr(obj, "tracking_state", -1))
            if state in (TRACKING_OFF, TRACKING_TERMINATE):
                self._memory.pop((rej.label, int(getattr(obj, "label_id", 0))), None)
        for key, k in zip(keys, scan.kept):
            self._memory[key] = (stamp_ns, k.corners)
        horizon = stamp_ns - int(self.hold_time * 1e9)
        for key in [key for key, (t, _) in self._memory.items() if t < horizon]:
            del self._memory[key]
        return {key: c for key, (_t, c) in self._memory.items()}

    def _publish(self, sphere, frame: str, stamp, object_ids=()) -> None:
        from vistamp_ros.ros.conversions import sphere_to_msg

        msg = sphere_to_msg(sphere, frame_id=frame, stamp=stamp, object_ids=object_ids)
        self.target_pub.publish(msg)
        marker = self._Marker()
        marker.header = msg.header
        marker.ns = "vistamp_target"
        marker.id = 0
        marker.type = self._Marker.SPHERE
        marker.action = self._Marker.ADD
        marker.pose.position = msg.center
        marker.pose.orientation.w = 1.0
        d = 2.0 * float(sphere.radius)
        marker.scale.x = marker.scale.y = marker.scale.z = d
        marker.color.r, marker.color.g, marker.color.b, marker.color.a = 1.0, 0.85, 0.1, 0.4
        self.marker_pub.publish(marker)
        self.last_sphere = sphere
        self.n_published += 1

    # ---------------------------------------------------------------------------------------------------------
    def _maybe_plan(self, sphere, frame: str, target_ids: tuple[str, ...] = ()) -> None:
        if not self.auto_plan:
            return
        now = time.monotonic()
        if self._inflight is not None:
            if now - self._inflight_since <= self.request_timeout:
                return
            self._warn("service", f"no answer from {self.service_name} within {self.request_timeout:g} s: giving up")
            self.client.remove_pending_request(self._inflight)
            self._inflight = None
        if self._last_request_sphere is not None:
            last = self._last_request_sphere
            moved = max(
                float(np.linalg.norm(sphere.center - last.center)), abs(float(sphere.radius) - float(last.radius))
            )
            if moved <= self.replan_distance:
                return
        if now - self._last_request_time < self.debounce:
            return
        if not self.client.service_is_ready():
            self._warn("service", f"service {self.service_name} is not available yet; will retry")
            return
        from vistamp_ros.ros.conversions import sphere_to_msg

        req = self._PlanToIlluminate.Request()
        req.target = sphere_to_msg(sphere, frame_id=frame, stamp=self.node.get_clock().now(), object_ids=target_ids)
        req.planner = self.planner
        req.min_visible_fraction = self.min_visible_fraction
        req.time_limit = self.time_limit
        req.execute = self.execute
        req.seed = self.seed
        self._inflight = self.client.call_async(req)
        self._inflight_since = now
        self._last_request_time = now
        self._last_request_sphere = sphere
        self.n_requests += 1
        c = sphere.center
        self.node.get_logger().info(
            f"requesting a plan ({self.planner or 'default planner'}) for target centre "
            f"[{c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}] radius {sphere.radius:.3f} m in '{frame}'"
        )
        self._inflight.add_done_callback(self._on_plan_done)

    def _on_plan_done(self, future) -> None:
        if future is self._inflight:
            self._inflight = None
        if future.cancelled():
            return
        exc = future.exception()
        if exc is not None:
            self.node.get_logger().error(f"plan request failed: {exc}")
            return
        res = future.result()
        self.last_result = res
        try:
            from vistamp_ros.planning.status import Status

            name = Status(res.result_code).name
        except ValueError:
            name = "UNKNOWN_CODE"
        log = self.node.get_logger()
        text = f"plan result {res.result_code} ({name}): {res.message}"
        if res.result_code == 1:
            log.info(text + f" [{len(res.trajectory.points)} points, visible fraction {res.visible_fraction:.2f}]")
        else:
            log.warning(text)


def main(argv=None) -> int:
    from vistamp_ros.ros.params import print_help_if_asked

    if print_help_if_asked(argv if argv is not None else sys.argv, __doc__, "perception_node"):
        return 0
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.logging import get_logger

    stay_on_machine()  # loopback-only sockets when discovery is LOCALHOST (ros/dds.py)
    rclpy.init(args=argv if argv is not None else sys.argv)
    try:
        try:
            pn = PerceptionNode()
        except PerceptionConfigError as exc:
            get_logger(NODE_NAME).fatal(f"cannot start: {exc}")
            return 2
        try:
            rclpy.spin(pn.node)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            pn.node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
