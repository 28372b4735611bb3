"""The planner node's runtime obstacles: a topic and two services that change and list the collision objects, and
the scene markers.

- ``collision_object_topic`` [/collision_object, MoveIt's]: CollisionObject messages (ADD / REMOVE / APPEND /
  MOVE). They are queued and applied between queries: before the next plan, and by a timer every
  ``apply_period`` s; a malformed one, or one whose frame TF cannot resolve, is logged and dropped.
- ``/vistamp/apply_collision_objects`` (vistamp_msgs/srv/ApplyCollisionObjects): a list of changes, applied all
  or none; the answer says what the roadmap repair did.
- ``/vistamp/get_collision_objects`` (vistamp_msgs/srv/GetCollisionObjects): the runtime objects now.
- ``scene_marker_topic`` [/vistamp/scene_markers] (MarkerArray, transient local): the loaded scene and the objects.

Each applied change makes a new World (``PlanningSession.set_objects``) under the node's session lock, so no query
ever sees a half-changed scene. Objects live in memory only: a restarted node starts from the loaded scene (and
its cached roadmap is revalidated for it, as the roadmap file records the scene version of its node validity).
"""

from __future__ import annotations

import threading
import time

from vistamp_ros.planning.status import Status
from vistamp_ros.ros.collision_objects import ObjectError, change_from_msg, object_to_msg
from vistamp_ros.ros.conversions import frame_matches, time_to_sec
from vistamp_ros.scene.objects import OPERATION_NAMES, apply_change, same_object

APPLY_SERVICE = "/vistamp/apply_collision_objects"
GET_SERVICE = "/vistamp/get_collision_objects"


class ObjectServer:
    """Attached to a ``PlannerNode`` (its node, session lock, session, planning frame and frame lookup)."""

    def __init__(self, planner, topic: str, msg_cls, marker_topic: str, service_group, topic_group,
                 apply_period: float = 0.25) -> None:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from visualization_msgs.msg import MarkerArray
        from vistamp_msgs.msg import CollisionObject
        from vistamp_msgs.srv import ApplyCollisionObjects, GetCollisionObjects

        self.planner = planner
        node = planner.node
        self._msg_cls = msg_cls
        self._reply_cls = CollisionObject
        self._pending: list = []  # ObjectChange, in arrival order
        self._pending_lock = threading.Lock()
        self.n_applied = 0
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.marker_pub = node.create_publisher(MarkerArray, marker_topic, latched)
        self.sub = (node.create_subscription(msg_cls, topic, self._on_message, QoSProfile(depth=100),
                                             callback_group=topic_group) if topic else None)
        keep_all = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        self.apply_srv = node.create_service(ApplyCollisionObjects, APPLY_SERVICE, self._on_apply,
                                             qos_profile=keep_all, callback_group=service_group)
        self.get_srv = node.create_service(GetCollisionObjects, GET_SERVICE, self._on_get, qos_profile=keep_all,
                                           callback_group=service_group)
        self.timer = node.create_timer(apply_period, self._on_timer, callback_group=service_group)
        self.publish_markers()

    # ----- conversion -------------------------------------------------------------------------------------------
    def _change(self, msg):
        """ObjectChange in the planning frame; ObjectError / LookupError naming the problem."""
        frame = str(msg.header.frame_id)
        to_planning = None
        if frame and not frame_matches(frame, self.planner.planning_frame):
            to_planning = self.planner.lookup(self.planner.planning_frame, frame, time_to_sec(msg.header.stamp))
        return change_from_msg(msg, to_planning)

    def _on_message(self, msg) -> None:
        try:
            change = self._change(msg)
        except (ObjectError, LookupError, ValueError) as exc:
            self.planner.node.get_logger().warning(f"collision object ignored: {exc}", throttle_duration_sec=2.0)
            return
        with self._pending_lock:
            self._pending.append(change)

    # ----- applying ---------------------------------------------------------------------------------------------
    def apply_pending_locked(self) -> dict | None:
        """Apply the queued topic changes (caller holds the session lock). A change that cannot be applied
        (REMOVE of an unknown id, ...) is logged and skipped; the others are applied in order."""
        with self._pending_lock:
            changes, self._pending = self._pending, []
        if not changes:
            return None
        session, log = self.planner.session, self.planner.node.get_logger()
        objects = dict(session.objects)
        for change in changes:
            try:
                objects = apply_change(objects, change)
            except ValueError as exc:
                log.warning(f"collision object change skipped: {exc}")
        return self._set_locked(objects, f"{len(changes)} change(s) from the topic")

    def _set_locked(self, objects: dict, what: str) -> dict | None:
        session = self.planner.session
        if objects.keys() == session.objects.keys() and all(same_object(objects[k], session.objects[k])
                                                            for k in objects):
            return None  # e.g. perception sending its obstacles again
        report = session.set_objects(objects)
        self.n_applied += 1
        nodes = sum(r["nodes"] for r in report["roadmaps"].values())
        invalid = sum(r["invalid_nodes"] for r in report["roadmaps"].values())
        self.planner.node.get_logger().info(
            f"scene: {what}; {len(objects)} runtime object(s) ({', '.join(sorted(objects)) or 'none'}); new world "
            f"and roadmap repair in {report['time_total']:.2f} s ({invalid} of {nodes} roadmap nodes invalid)")
        self.publish_markers()
        return report

    def _on_timer(self) -> None:
        if not self._pending:
            return
        try:
            with self.planner.session_lock():
                self.apply_pending_locked()
        except Exception as exc:  # noqa: BLE001 - a bad change must not stop the node
            self.planner.node.get_logger().error(f"applying collision objects failed: {type(exc).__name__}: {exc}")

    def _on_apply(self, request, response):
        t0 = time.perf_counter()
        try:
            changes = []
            for k, msg in enumerate(request.objects):
                try:
                    changes.append(self._change(msg))
                except LookupError as exc:
                    return self._refuse(response, Status.FRAME_TRANSFORM_FAILURE, f"object {k} ({msg.id!r}): {exc}")
                except (ObjectError, ValueError) as exc:
                    return self._refuse(response, Status.INVALID_OBJECT, f"object {k}: {exc}")
            with self.planner.session_lock():
                self.apply_pending_locked()
                objects = dict(self.planner.session.objects)
                for k, change in enumerate(changes):
                    try:
                        objects = apply_change(objects, change)
                    except ValueError as exc:
                        return self._refuse(response, Status.INVALID_OBJECT, f"object {k}: {exc}; nothing applied")
                ops = ", ".join(f"{OPERATION_NAMES[c.operation]} {c.id or '(all)'}" for c in changes) or "nothing"
                report = self._set_locked(objects, f"service: {ops}")
                response.object_ids = sorted(self.planner.session.objects)
            response.result_code = int(Status.SUCCESS)
            if report is None:
                response.message = f"applied {ops}: the scene did not change"
            else:
                rm = report["roadmaps"].values()
                response.invalid_nodes = sum(r["invalid_nodes"] for r in rm)
                response.roadmap_nodes = sum(r["nodes"] for r in rm)
                response.message = (f"applied {ops}; {len(objects)} runtime object(s); {response.invalid_nodes} of "
                                    f"{response.roadmap_nodes} roadmap nodes invalid in the new scene")
            response.repair_time = time.perf_counter() - t0
            return response
        except Exception as exc:  # noqa: BLE001
            self.planner.node.get_logger().error(f"apply_collision_objects failed: {type(exc).__name__}: {exc}")
            return self._refuse(response, Status.INTERNAL_ERROR, f"internal error: {type(exc).__name__}: {exc}")

    def _refuse(self, response, status: Status, message: str):
        response.result_code = int(status)
        response.message = message
        response.object_ids = sorted(self.planner.session.objects)
        self.planner.node.get_logger().warning(f"apply_collision_objects refused: {status.name}: {message}")
        return response

    def _on_get(self, _request, response):
        now = self.planner.node.get_clock().now()
        objects = self.planner.session.objects
        response.objects = [object_to_msg(objects[k], self._reply_cls, self.planner.planning_frame, now)
                            for k in sorted(objects)]
        return response

    def publish_markers(self) -> None:
        from vistamp_ros.ros.markers import scene_markers

        session = self.planner.session
        self.marker_pub.publish(scene_markers(session.base_scene, session.objects, self.planner.planning_frame,
                                              self.planner.node.get_clock().now()))
