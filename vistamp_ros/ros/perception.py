"""From object detections to a target sphere (pure functions, no node, no rclpy).

The input is any message object with the field names of ``zed_msgs/msg/ObjectsStamped`` (the ZED ROS 2 wrapper's
``~/obj_det/objects`` topic): ours (``vistamp_msgs/msg/ObjectsStamped``), the real ``zed_msgs`` one, or a rosbags
deserialised message. Only attribute names are used (duck typing)::

    msg.objects[i].label                      string
    msg.objects[i].label_id                   int16 (the ZED wrapper puts the track id here)
    msg.objects[i].confidence                 float32, 0..100 (ZED convention, 1..99 in practice)
    msg.objects[i].tracking_state             int8: 0 OFF, 1 OK, 2 SEARCHING, 3 TERMINATE
    msg.objects[i].bounding_box_3d.corners[k].kp   float32[3], k = 0..7
    msg.objects[i].position                   float32[3] centroid
    msg.objects[i].dimensions_3d              float32[3] (width, height, length)

Box corners come from ``bounding_box_3d`` when they are usable (eight finite, not all zero, not all the same point).
Otherwise the box falls back to ``position +- dimensions_3d / 2``, axis aligned in the header's frame, with ZED's
(width, height, length) read in a Z-up, X-forward frame (the ZED ROS convention) as the extents along (y, z, x).
A box's enclosing ball does not depend on that axis assignment; the union of several boxes does, slightly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable, NamedTuple, Sequence

import numpy as np

from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.geometry.primitives import Sphere

# ZED tracking states (zed_msgs/Object.tracking_state).
TRACKING_OFF = 0
TRACKING_OK = 1
TRACKING_SEARCHING = 2  # occluded: the position is extrapolated by the tracker
TRACKING_TERMINATE = 3  # last SEARCHING frame of a track: it is deleted on the next frame
TRACKING_STATE_NAMES = {0: "OFF", 1: "OK", 2: "SEARCHING", 3: "TERMINATE"}

DEFAULT_LABELS: tuple[str, ...] = ("mug", "pen_holder")
DEFAULT_MIN_CONFIDENCE = 50.0
DEFAULT_TRACKING_STATES: tuple[int, ...] = (TRACKING_OK,)

# Corners this close to the origin count as "not filled in" (the ZED wrapper leaves zeros when it has no box).
_ZERO_EPS = 1e-9


class NoUsableObject(ValueError):
    """A detection message from which no target can be made; the message says why."""


class Box(NamedTuple):
    """One kept object: its label and its eight corners (8, 3) float64 in the header's frame."""

    label: str
    corners: np.ndarray


@dataclass(frozen=True)
class KeptObject:
    index: int  # position in msg.objects
    label: str
    label_id: int
    tracking_state: int
    confidence: float
    corners: np.ndarray  # (8, 3)
    from_dimensions: bool  # True when the corners were rebuilt from position +- dimensions / 2


@dataclass(frozen=True)
class Rejection:
    index: int
    label: str
    reason: str  # "label", "confidence", "tracking", "invalid"
    detail: str


@dataclass
class Scan:
    """What `scan_objects` made of one message."""

    n_objects: int
    kept: list[KeptObject] = field(default_factory=list)
    rejected: list[Rejection] = field(default_factory=list)

    def boxes(self) -> list[Box]:
        return [Box(k.label, k.corners) for k in self.kept]

    def explain(self) -> str:
        """A one-line reason why nothing (or what) was kept."""
        if self.n_objects == 0:
            return "the message holds no objects"
        counts: dict[str, list[Rejection]] = {}
        for rej in self.rejected:
            counts.setdefault(rej.reason, []).append(rej)
        parts = []
        for reason in ("label", "confidence", "tracking", "invalid"):
            rejs = counts.get(reason, [])
            if not rejs:
                continue
            shown = "; ".join(f"#{r.index} {r.label!r}: {r.detail}" for r in rejs[:4])
            more = f"; ... {len(rejs) - 4} more" if len(rejs) > 4 else ""
            parts.append(f"{len(rejs)} rejected by {reason} ({shown}{more})")
        head = f"{len(self.kept)} of {self.n_objects} objects kept"
        return head + (": " + ", ".join(parts) if parts else "")


def normalize_label(label: str) -> str:
    return str(label).strip().lower()


def box_corners(center, half_extents, yaw: float = 0.0) -> np.ndarray:
    """(8, 3) corners of a box rotated by `yaw` about z, in the order of zed_msgs/BoundingBox3D
    (0-3 the top face, 4-7 the bottom face, 4 below 0)."""
    c = np.asarray(center, dtype=np.float64).reshape(3)
    hx, hy, hz = np.asarray(half_extents, dtype=np.float64).reshape(3)
    local = np.array(
        [
            [-hx, -hy, hz], [-hx, hy, hz], [hx, hy, hz], [hx, -hy, hz],
            [-hx, -hy, -hz], [-hx, hy, -hz], [hx, hy, -hz], [hx, -hy, -hz],
        ]
    )
    cy, sy = np.cos(yaw), np.sin(yaw)
    rot = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return local @ rot.T + c


def zed_dimensions_to_half_extents(dimensions) -> np.ndarray:
    """ZED (width, height, length) -> half extents along (x, y, z) of a Z-up, X-forward frame."""
    w, h, length = np.asarray(dimensions, dtype=np.float64).reshape(3)
    return 0.5 * np.array([length, w, h])


def _as_vec(value, n: int, what: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} is not numeric ({exc})") from None
    if arr.shape != (n,):
        raise ValueError(f"{what} has {arr.size} values, expected {n}")
    return arr


def _message_corners(obj) -> tuple[np.ndarray | None, str]:
    """Corners from bounding_box_3d, or (None, why not)."""
    try:
        corners = obj.bounding_box_3d.corners
        pts = np.stack([_as_vec(c.kp, 3, f"bounding_box_3d.corners[{k}].kp") for k, c in enumerate(corners)])
    except AttributeError as exc:
        return None, f"no bounding_box_3d corners ({exc})"
    except ValueError as exc:
        return None, str(exc)
    if pts.shape != (8, 3):
        return None, f"bounding_box_3d has {len(pts)} corners, expected 8"
    if not np.all(np.isfinite(pts)):
        return None, "bounding_box_3d corners are not finite"
    if np.all(np.abs(pts) < _ZERO_EPS):
        return None, "bounding_box_3d corners are all zero"
    if np.ptp(pts, axis=0).max() < _ZERO_EPS:
        return None, "bounding_box_3d corners are all the same point"
    return pts, ""


def _fallback_corners(obj) -> tuple[np.ndarray | None, str]:
    try:
        pos = _as_vec(obj.position, 3, "position")
        dims = _as_vec(obj.dimensions_3d, 3, "dimensions_3d")
    except AttributeError as exc:
        return None, f"no position/dimensions_3d ({exc})"
    except ValueError as exc:
        return None, str(exc)
    if not np.all(np.isfinite(pos)):
        return None, f"position is not finite ({pos.tolist()})"
    if not np.all(np.isfinite(dims)):
        return None, f"dimensions_3d are not finite ({dims.tolist()})"
    if np.any(dims < 0) or not np.any(dims > 0):
        return None, f"dimensions_3d are not positive ({dims.tolist()})"
    return box_corners(pos, zed_dimensions_to_half_extents(dims)), ""


def object_corners(obj) -> tuple[np.ndarray, bool]:
    """(8, 3) corners of one object and whether they were rebuilt from position/dimensions.

    Raises ValueError naming what is wrong when neither the box nor position/dimensions are usable.
    """
    pts, why_box = _message_corners(obj)
    if pts is not None:
        return pts, False
    pts, why_dims = _fallback_corners(obj)
    if pts is not None:
        return pts, True
    raise ValueError(f"{why_box}, and {why_dims}")


# A detection bigger or farther than these is not an object on a table cell (ZED 2 depth range: 20 m).
MAX_OBJECT_SIZE = 3.0
MAX_DISTANCE = 40.0


def scan_objects(
    msg: Any,
    labels: Iterable[str] | None = DEFAULT_LABELS,
    min_confidence: float = DEFAULT_MIN_CONFIDENCE,
    allowed_tracking_states: Iterable[int] | None = DEFAULT_TRACKING_STATES,
    max_object_size: float = MAX_OBJECT_SIZE,
    max_distance: float = MAX_DISTANCE,
) -> Scan:
    """Sort the objects of `msg` into kept (with corners) and rejected (with a reason).

    `labels`: labels to keep (case-insensitive); empty or None keeps any label.
    `min_confidence`: objects with confidence below it are dropped (ZED confidence is 0..100).
    `allowed_tracking_states`: tracking states to keep; empty or None keeps any.
    `max_object_size` (box diagonal, m) and `max_distance` (largest corner coordinate, m, in the message's frame):
    boxes beyond them are not objects a camera on a table cell sees (e.g. float32-max corners) and are rejected.
    """
    try:
        objects = list(msg.objects)
    except (AttributeError, TypeError) as exc:
        raise NoUsableObject(f"not an ObjectsStamped-like message: no 'objects' sequence ({exc})") from None
    wanted = {normalize_label(x) for x in (labels or ()) if str(x).strip()}
    states = {int(x) for x in (allowed_tracking_states or ())}
    scan = Scan(n_objects=len(objects))
    for i, obj in enumerate(objects):
        label = str(getattr(obj, "label", ""))
        if wanted and normalize_label(label) not in wanted:
            scan.rejected.append(Rejection(i, label, "label", f"label not in {sorted(wanted)}"))
            continue
        try:
            conf = float(obj.confidence)
        except (AttributeError, TypeError, ValueError) as exc:
            scan.rejected.append(Rejection(i, label, "invalid", f"no numeric confidence ({exc})"))
            continue
        if not np.isfinite(conf):
            scan.rejected.append(Rejection(i, label, "invalid", f"confidence is not finite ({conf})"))
            continue
        if conf < min_confidence:
            scan.rejected.append(Rejection(i, label, "confidence", f"confidence {conf:.1f} < {min_confidence:g}"))
            continue
        state = int(getattr(obj, "tracking_state", TRACKING_OK))
        if states and state not in states:
            name = TRACKING_STATE_NAMES.get(state, "unknown")
            allowed = ", ".join(f"{s} {TRACKING_STATE_NAMES.get(s, '?')}" for s in sorted(states))
            scan.rejected.append(Rejection(i, label, "tracking", f"tracking_state {state} {name} not in [{allowed}]"))
            continue
        try:
            corners, from_dims = object_corners(obj)
        except ValueError as exc:
            scan.rejected.append(Rejection(i, label, "invalid", str(exc)))
            continue
        size, reach = float(np.linalg.norm(np.ptp(corners, axis=0))), float(np.abs(corners).max())
        if not (size <= max_object_size and reach <= max_distance):
            scan.rejected.append(Rejection(i, label, "invalid", f"box diagonal {size:.3g} m (max_object_size "
                                           f"{max_object_size:g}) or a corner {reach:.3g} m out (max_distance "
                                           f"{max_distance:g}): not a plausible detection"))
            continue
        scan.kept.append(
            KeptObject(
                index=i,
                label=label,
                label_id=int(getattr(obj, "label_id", 0)),
                tracking_state=state,
                confidence=conf,
                corners=corners,
                from_dimensions=from_dims,
            )
        )
    return scan


def objects_to_boxes(
    msg: Any,
    labels: Iterable[str] | None = DEFAULT_LABELS,
    min_confidence: float = DEFAULT_MIN_CONFIDENCE,
    allowed_tracking_states: Iterable[int] | None = DEFAULT_TRACKING_STATES,
) -> list[Box]:
    """The kept objects of `msg` as (label, corners (8, 3)) pairs, in message order (possibly empty)."""
    return scan_objects(msg, labels, min_confidence, allowed_tracking_states).boxes()


def sphere_from_boxes(corners: Sequence[np.ndarray]) -> Sphere:
    """Minimum enclosing sphere of the corners of all boxes (each (8, 3))."""
    if len(corners) == 0:
        raise NoUsableObject("no boxes to enclose")
    pts = np.concatenate([np.asarray(c, dtype=np.float64).reshape(-1, 3) for c in corners])
    if not np.all(np.isfinite(pts)):
        raise NoUsableObject("box corners are not finite")
    return minimum_enclosing_sphere(pts)


def target_sphere_from_objects(
    msg: Any,
    labels: Iterable[str] | None = DEFAULT_LABELS,
    min_confidence: float = DEFAULT_MIN_CONFIDENCE,
    allowed_tracking_states: Iterable[int] | None = DEFAULT_TRACKING_STATES,
) -> Sphere:
    """Minimum enclosing sphere of the corners of every kept box of `msg`, in the header's frame.

    Raises NoUsableObject saying why when no object is kept (no objects; all filtered by label, confidence or
    tracking state; non-finite or missing geometry).
    """
    scan = scan_objects(msg, labels, min_confidence, allowed_tracking_states)
    if not scan.kept:
        raise NoUsableObject(f"no usable object: {scan.explain()}")
    return sphere_from_boxes([k.corners for k in scan.kept])
