"""Validation and conversion of a `vistamp_msgs/srv/PlanToIlluminate` request into planning-core values.

No node here: `parse_request(request, config, joint_states)` returns either a `ParsedRequest` (start_q, target
Sphere, planner, alpha, time_limit, execute, seed; every default resolved here, at the ROS edge: the planning core
takes plain values) or a `RequestError(status, message)`. It never raises: any
unexpected exception while reading the request becomes INVALID_* or INTERNAL_ERROR with the exception's text.
The checks, in this order (the first failure is the answer):

* planner: "" = node default; anything not in `config.planners` -> UNKNOWN_PLANNER;
* min_visible_fraction (alpha): 0 = node default (`config.default_alpha`); then NaN or outside (0, 1] ->
  INVALID_ALPHA (the core's check, `problem.alpha_problem`);
* time_limit: 0 = node default (`config.default_time_limit`); then NaN, inf, below `problem.MIN_TIME_LIMIT`
  (10 ms) or above `config.max_time_limit` -> INVALID_TIME_LIMIT (the core's check, `problem.time_limit_problem`).
  The verification of a plan found in time is not cut short (an answer may come a little after a short limit);
* target: a "given" `target_cloud` wins over `target`. A cloud is given when it has points (width * height > 0)
  *or* declares fields / carries data: a cloud with fields but no points is an error (INVALID_POINT_CLOUD), never
  silently replaced by the (usually zero) `target` sphere. Missing/non-float x/y/z fields, inconsistent sizes, no
  finite point -> INVALID_POINT_CLOUD; the target is the minimum enclosing sphere of its finite points, its radius
  raised to at least `config.min_cloud_radius` (a one-point cloud is a legitimate "look here"). Without a cloud:
  a NaN/inf centre, radius < `problem.MIN_TARGET_RADIUS` (1 mm) or > `config.max_radius` (absurdly large) ->
  INVALID_TARGET (the same upper bound applies to a cloud's enclosing sphere). Frames: a target or cloud in another frame than the planning frame ("" = the
  planning frame) is transformed into it by `frames.lookup(planning_frame, frame, stamp)` (the node's TF listener,
  at the message's stamp); no `frames`, or no transform -> FRAME_TRANSFORM_FAILURE naming both frames;
* start: `start_state` with names -> joints read BY NAME (any order, extra joints ignored); an empty start_state
  (no names and no positions) -> the node's `/joint_states` (`JointStateCache`); none received yet ->
  NO_START_STATE; names/positions (or non-empty velocity/effort) of different lengths, duplicated names, missing
  arm joints, non-finite values -> INVALID_JOINT_STATE. Arm joints may carry the driver's joint prefix
  (`ur_shoulder_pan_joint`) or not.

Mobile base (robots with `n_base == 3`): the base joints are named `base_x`, `base_y`, `base_yaw` (metres, metres,
radians in the planning frame; never prefixed). When the state given (request or `/joint_states`) holds all three,
they are used. A state holding only some of them is INVALID_JOINT_STATE (ambiguous). When it holds none (a UR
driver publishes only the arm), `config.base_fallback` decides:
  "last_or_scene_start" (default): the last base pose seen on `/joint_states`, else the scene's start state's base
                         (the scene yaml's `start_states` entry for this robot) - the answer's message says which;
  "last":                the last base pose seen on `/joint_states`, else INVALID_JOINT_STATE;
  "none":                INVALID_JOINT_STATE.

Bounds and collisions of the start, workspace and obstacle checks of the target are the session's job
(`PlanningSession.plan`), as is clamping a start a hair outside the limits.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.problem import (DEFAULT_ALPHA, MAX_TARGET_RADIUS, MIN_TARGET_RADIUS, alpha_problem,
                                          time_limit_problem)
from vistamp_ros.planning.registry import DEFAULT_PLANNER, planner_names
from vistamp_ros.planning.status import Status
from vistamp_ros.ros import conversions as conv

BASE_JOINTS = ("base_x", "base_y", "base_yaw")
BASE_FALLBACKS = ("last_or_scene_start", "last", "none")
MIN_CLOUD_RADIUS = 0.005  # m: a cloud whose points (nearly) coincide is planned for a 5 mm ball


@dataclass(frozen=True)
class RequestConfig:
    """What the validation needs to know about the node (all plain values)."""

    joint_names: tuple[str, ...]  # the robot's joints in planning order (base joints first when mobile)
    n_base: int = 0
    planning_frame: str = "world"
    planners: tuple[str, ...] = field(default_factory=planner_names)
    default_planner: str = DEFAULT_PLANNER
    default_alpha: float = DEFAULT_ALPHA
    default_time_limit: float = 12.0  # s; the paper capped trials at 120 s, we aim at a tenth
    arm_prefix: str = ""  # accepted in front of arm joint names (the UR driver's tf_prefix)
    base_fallback: str = "last_or_scene_start"
    scene_start_base: tuple[float, ...] | None = None  # (3,) base pose of the scene's start state
    max_radius: float = MAX_TARGET_RADIUS
    max_time_limit: float = 600.0
    min_cloud_radius: float = MIN_CLOUD_RADIUS

    def __post_init__(self) -> None:
        if self.base_fallback not in BASE_FALLBACKS:
            raise ValueError(f"base_fallback must be one of {', '.join(BASE_FALLBACKS)}, got {self.base_fallback!r}")
        if self.n_base not in (0, 3):
            raise ValueError(f"n_base must be 0 or 3, got {self.n_base}")
        if self.n_base and tuple(self.joint_names[:3]) != BASE_JOINTS:
            raise ValueError(f"a mobile robot's first joints must be {BASE_JOINTS}, got {self.joint_names[:3]}")
        if self.default_planner not in self.planners:
            raise ValueError(f"default planner {self.default_planner!r} is not one of {', '.join(self.planners)}")

    @property
    def arm_joint_names(self) -> tuple[str, ...]:
        return tuple(self.joint_names[self.n_base:])


@dataclass
class ParsedRequest:
    start_q: np.ndarray  # (dof,) in config.joint_names order, not yet clamped
    target: Sphere
    planner: str
    alpha: float  # resolved: 0 in the request = config.default_alpha
    time_limit: float  # s, resolved: 0 in the request = config.default_time_limit
    execute: bool
    seed: int
    target_source: str = "target"  # "target" or "cloud of N points"
    start_source: str = "request"  # "request" or "/joint_states", plus how the base was found
    notes: list[str] = field(default_factory=list)
    target_objects: tuple[str, ...] = ()  # ids of runtime objects the target is part of


@dataclass(frozen=True)
class RequestError:
    status: Status
    message: str


class _Invalid(Exception):
    def __init__(self, status: Status, message: str):
        super().__init__(message)
        self.status = Status(status)
        self.message = message


# ---------------------------------------------------------------------------------------------------------------
# Joint states


def _read_joint_state(msg, what: str) -> dict[str, float]:
    """name -> position of a JointState (``conversions.joint_state_to_dict``); _Invalid for malformed arrays."""
    try:
        return conv.joint_state_to_dict(msg, what)
    except conv.JointStateError as exc:
        raise _Invalid(Status.INVALID_JOINT_STATE, str(exc)) from None


def _lookup(values: dict[str, float], joint: str, prefix: str) -> float | None:
    for name in ((prefix + joint, joint) if prefix else (joint,)):
        if name in values:
            return values[name]
    return None


class JointStateCache:
    """The node's view of `/joint_states`, merged by name (thread-safe).

    Each joint keeps the newest position any message gave it, so separate publishers for the arm and the base
    combine. A malformed newest message (mismatched array lengths, duplicated names) is remembered as the current
    error: until a well-formed message arrives, `/joint_states` is not used (planning from older data while the
    robot's latest report is broken is unsafe).
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._values: dict[str, float] = {}
        self._stamps: dict[str, float] = {}
        self._error: str | None = None
        self.n_messages = 0

    def update(self, msg, received: float | None = None) -> str | None:
        """Merge one message; returns the error text of a malformed message (None when it was merged).
        ``received``: the receiver's clock (s), the stamp of a message whose header stamp is zero."""
        try:
            values = _read_joint_state(msg, "/joint_states message")
        except _Invalid as exc:
            with self._lock:
                self.n_messages += 1
                self._error = exc.message
            return exc.message
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if stamp <= 0 and received is not None:
            stamp = received
        with self._lock:
            self.n_messages += 1
            self._values.update(values)
            self._stamps.update(dict.fromkeys(values, stamp))
            self._error = None
        return None

    def stamps(self) -> dict[str, float]:
        """name -> stamp (s) of the message that last gave the joint its position."""
        with self._lock:
            return dict(self._stamps)

    def snapshot(self) -> tuple[dict[str, float], str | None, int]:
        with self._lock:
            return dict(self._values), self._error, self.n_messages

    def base_pose(self) -> np.ndarray | None:
        """The last base pose seen (all three base joints finite), or None."""
        values, _err, _n = self.snapshot()
        got = [values.get(j) for j in BASE_JOINTS]
        if any(v is None or not math.isfinite(v) for v in got):
            return None
        return np.array(got, dtype=np.float64)


def resolve_start(values: dict[str, float], config: RequestConfig, what: str,
                  cache: JointStateCache | None) -> tuple[np.ndarray, str]:
    """(start_q in config.joint_names order, description of where the base came from); _Invalid otherwise."""
    arm = config.arm_joint_names
    missing = [j for j in arm if _lookup(values, j, config.arm_prefix) is None]
    if missing:
        have = ", ".join(values) or "none"
        raise _Invalid(Status.INVALID_JOINT_STATE,
                       f"{what} lacks joint{'s' if len(missing) > 1 else ''} {', '.join(missing)} (it has: {have})")
    q_arm = np.array([_lookup(values, j, config.arm_prefix) for j in arm], dtype=np.float64)
    base_note = ""
    if config.n_base:
        present = [j for j in BASE_JOINTS if j in values]
        if len(present) == 3:
            q_base = np.array([values[j] for j in BASE_JOINTS], dtype=np.float64)
        elif present:
            absent = [j for j in BASE_JOINTS if j not in values]
            raise _Invalid(Status.INVALID_JOINT_STATE,
                           f"{what} has base joint{'s' if len(present) > 1 else ''} {', '.join(present)} but not "
                           f"{', '.join(absent)}: give all of {', '.join(BASE_JOINTS)} or none")
        else:
            q_base, base_note = _fallback_base(config, what, cache)
        q = np.concatenate([q_base, q_arm])
    else:
        q = q_arm
    bad = [f"{n}={v}" for n, v in zip(config.joint_names, q) if not math.isfinite(v)]
    if bad:
        raise _Invalid(Status.INVALID_JOINT_STATE, f"{what} has non-finite positions: {', '.join(bad)}")
    return q, base_note


def _fallback_base(config: RequestConfig, what: str, cache: JointStateCache | None) -> tuple[np.ndarray, str]:
    if config.base_fallback != "none" and cache is not None:
        base = cache.base_pose()
        if base is not None:
            return base, "base pose: last one on /joint_states"
    if config.base_fallback == "last_or_scene_start" and config.scene_start_base is not None:
        return np.asarray(config.scene_start_base, dtype=np.float64), "base pose: the scene's start state (none known)"
    raise _Invalid(Status.INVALID_JOINT_STATE,
                   f"{what} has no base joints ({', '.join(BASE_JOINTS)}) and no base pose is known "
                   f"(base_fallback = {config.base_fallback})")


# ---------------------------------------------------------------------------------------------------------------
# Target


def _to_planning_frame(header, config: RequestConfig, frames, what: str) -> np.ndarray | None:
    """The 4x4 transform from ``header``'s frame to the planning frame (None when they are the same frame)."""
    if conv.frame_matches(header.frame_id, config.planning_frame):
        return None
    if frames is None:
        raise _Invalid(Status.FRAME_TRANSFORM_FAILURE,
                       f"{what} is in frame '{header.frame_id}', the planner works in frame '{config.planning_frame}' "
                       f"and has no transforms (TF) to convert it")
    try:
        return np.asarray(frames.lookup(config.planning_frame, header.frame_id, conv.time_to_sec(header.stamp)),
                          dtype=np.float64)
    except LookupError as exc:
        raise _Invalid(Status.FRAME_TRANSFORM_FAILURE, f"{what}: {exc}") from None


def _target_from_cloud(cloud, config: RequestConfig, frames=None) -> tuple[Sphere, str]:
    to_planning = _to_planning_frame(cloud.header, config, frames, "target_cloud")
    if int(cloud.width) * int(cloud.height) == 0:
        raise _Invalid(Status.INVALID_POINT_CLOUD,
                       f"target_cloud is empty (width {cloud.width} x height {cloud.height} = 0 points)")
    try:
        points = conv.points_from_cloud(cloud)
    except conv.CloudError as exc:
        raise _Invalid(Status.INVALID_POINT_CLOUD, f"target_cloud: {exc}") from None
    n_total = int(cloud.width) * int(cloud.height)
    if points.shape[0] == 0:
        raise _Invalid(Status.INVALID_POINT_CLOUD, f"target_cloud has no finite point (all {n_total} are NaN/inf)")
    if to_planning is not None:
        points = points @ to_planning[:3, :3].T + to_planning[:3, 3]
    ball = minimum_enclosing_sphere(points)
    radius = float(ball.radius)
    source = f"cloud of {points.shape[0]} points" + (f" in frame '{cloud.header.frame_id}'" if to_planning is not None
                                                     else "")
    if radius < config.min_cloud_radius:
        radius = config.min_cloud_radius
        source += f" (radius raised to {radius:g} m)"
    if not (np.all(np.isfinite(ball.center)) and radius <= config.max_radius):
        raise _Invalid(Status.INVALID_TARGET,
                       f"target_cloud's enclosing sphere (radius {ball.radius:.4g} m) exceeds the maximum target "
                       f"radius {config.max_radius:g} m")
    return Sphere(ball.center, radius), source


def _target_from_sphere(msg, config: RequestConfig, frames=None) -> Sphere:
    to_planning = _to_planning_frame(msg.header, config, frames, "target")
    sphere = conv.sphere_from_msg(msg)
    c, r = sphere.center, float(sphere.radius)
    if not np.all(np.isfinite(c)):
        raise _Invalid(Status.INVALID_TARGET, f"target centre is not finite: {c.tolist()}")
    if not math.isfinite(r) or r < MIN_TARGET_RADIUS:
        raise _Invalid(Status.INVALID_TARGET, f"target radius must be finite and >= {MIN_TARGET_RADIUS:g} m "
                                              f"(a point-like target: a ball of a few mm), got {r:g}")
    if r > config.max_radius:
        raise _Invalid(Status.INVALID_TARGET,
                       f"target radius {r:g} m is absurdly large (maximum {config.max_radius:g} m)")
    if to_planning is not None:  # a rigid transform moves the centre and keeps the radius
        c = to_planning[:3, :3] @ c + to_planning[:3, 3]
    return Sphere(c, r)


# ---------------------------------------------------------------------------------------------------------------
# The request


def _number(value, what: str, status: Status) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise _Invalid(status, f"{what} is not a number: {value!r}") from None


def parse_request(request, config: RequestConfig, joint_states: JointStateCache | None = None,
                  frames=None) -> ParsedRequest | RequestError:
    """A PlanToIlluminate.Request -> ParsedRequest, or RequestError(status, message). Never raises. ``frames``:
    anything with ``lookup(target_frame, source_frame, stamp_s) -> (4, 4)`` raising LookupError (the node's
    ``tf_buffer.TfListener``); None: only the planning frame is accepted."""
    try:
        return _parse(request, config, joint_states, frames)
    except _Invalid as exc:
        return RequestError(exc.status, exc.message)
    except Exception as exc:  # noqa: BLE001 - a bug must come back as an answer, not an exception
        return RequestError(Status.INTERNAL_ERROR, f"cannot read the request: {type(exc).__name__}: {exc}")


def _parse(request, config: RequestConfig, joint_states: JointStateCache | None, frames) -> ParsedRequest:
    planner = str(request.planner).strip() or config.default_planner
    if planner not in config.planners:
        raise _Invalid(Status.UNKNOWN_PLANNER,
                       f"unknown planner '{request.planner}'; choose one of {', '.join(config.planners)}")

    alpha = _number(request.min_visible_fraction, "min_visible_fraction", Status.INVALID_ALPHA)
    alpha = config.default_alpha if alpha == 0 else alpha
    if (text := alpha_problem(alpha)) is not None:
        raise _Invalid(Status.INVALID_ALPHA, f"min_visible_fraction: {text} (0 = node default)")

    time_limit = _number(request.time_limit, "time_limit", Status.INVALID_TIME_LIMIT)
    time_limit = config.default_time_limit if time_limit == 0 else time_limit
    if (text := time_limit_problem(time_limit, config.max_time_limit)) is not None:
        raise _Invalid(Status.INVALID_TIME_LIMIT, f"time_limit: {text} (0 = node default)")

    if conv.cloud_given(request.target_cloud):
        target, source = _target_from_cloud(request.target_cloud, config, frames)
    else:
        target = _target_from_sphere(request.target, config, frames)
        frame = request.target.header.frame_id
        source = "target" if conv.frame_matches(frame, config.planning_frame) else f"target in frame '{frame}'"

    state = request.start_state
    if len(state.name) == 0 and len(state.position) == 0:
        if joint_states is None:
            raise _Invalid(Status.NO_START_STATE, "start_state is empty and the node does not read /joint_states")
        values, error, n = joint_states.snapshot()
        if n == 0:
            raise _Invalid(Status.NO_START_STATE,
                           "start_state is empty and no /joint_states message has been received yet")
        if error is not None:
            raise _Invalid(Status.INVALID_JOINT_STATE, f"the latest {error}")
        start_q, base_note = resolve_start(values, config, "/joint_states", joint_states)
        start_source = "/joint_states"
    else:
        values = _read_joint_state(state, "start_state")
        start_q, base_note = resolve_start(values, config, "start_state", joint_states)
        start_source = "request"
    if base_note:
        start_source += f" ({base_note})"

    try:
        seed = int(request.seed)
    except (TypeError, ValueError, OverflowError):
        seed = 0
    # the runtime objects the ball was made of (a cloud names none: objects containing its centre count anyway)
    target_objects = () if conv.cloud_given(request.target_cloud) else tuple(
        str(i) for i in getattr(request.target, "object_ids", ()) if str(i))
    return ParsedRequest(start_q=start_q, target=target, planner=planner, alpha=alpha, time_limit=time_limit,
                         execute=bool(request.execute), seed=seed, target_source=source, start_source=start_source,
                         target_objects=target_objects)


def scene_start_base(scene, robot_name: str, n_base: int) -> tuple[float, ...] | None:
    """The base part of the scene's first start state for `robot_name` (any start state as a fallback)."""
    if not n_base:
        return None
    starts = list(getattr(scene, "start_states", {}).values())
    chosen = [s for s in starts if getattr(s, "robot", "") == robot_name] or starts
    for s in chosen:
        q = np.asarray(s.q, dtype=np.float64).reshape(-1)
        if q.shape[0] >= n_base + 6:
            return tuple(float(v) for v in q[:n_base])
    return None


def config_for(robot, scene, planning_frame: str, default_planner: str, planners: Sequence[str],
               arm_prefix: str = "", base_fallback: str = "last_or_scene_start", max_time_limit: float = 600.0,
               default_alpha: float = DEFAULT_ALPHA, default_time_limit: float = 12.0) -> RequestConfig:
    """RequestConfig of a loaded robot and scene."""
    return RequestConfig(joint_names=tuple(robot.joint_names), n_base=int(robot.n_base), planning_frame=planning_frame,
                         planners=tuple(planners), default_planner=default_planner, arm_prefix=arm_prefix,
                         base_fallback=base_fallback,
                         scene_start_base=scene_start_base(scene, robot.name, int(robot.n_base)),
                         max_time_limit=max_time_limit, default_alpha=default_alpha,
                         default_time_limit=default_time_limit)
