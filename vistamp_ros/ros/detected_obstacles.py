"""Detected objects as obstacles (pure: no node, no rclpy).

Every detection that passes the confidence and tracking filters (whatever its label: a bottle in the way is as
solid as the mug that is the target) becomes a padded box: ``padded_box`` fits an oriented box that contains the
eight corners and grows it by ``padding`` on every side. ``ObstacleTracker`` turns the stream of detections into
collision object changes: ADD when an object appears or moved / resized by more than ``update_distance`` since it
was last sent (ADD replaces, MoveIt's rule), REMOVE when its track ends (TERMINATE / OFF) or it was not seen for
``hold_time``. Ids are ``prefix + label + "_" + label_id`` (the ZED wrapper puts the track id in label_id).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.ros.perception import normalize_label
from vistamp_ros.scene.objects import ADD, REMOVE


def padded_box(corners: np.ndarray, padding: float) -> tuple[np.ndarray, np.ndarray]:
    """(size (3,), pose (4, 4)) of a box containing ``corners`` (8, 3), grown by ``padding`` per side.

    The axes are the box's own edges at corner 0, found by Gram-Schmidt: the shortest vector to another corner,
    then the shortest one left after removing the axes found so far (a face diagonal never wins, as its remainder is
    an edge). The extents are the corners' projections on them, so every corner is inside even when the detector's
    box is not quite rectangular. A flat box gets its third axis by the cross product; a point, the frame's axes."""
    c = np.asarray(corners, dtype=np.float64).reshape(-1, 3)
    rest = c[1:] - c[0]
    scale = max(float(np.linalg.norm(rest, axis=1).max()), 1e-12)
    axes: list[np.ndarray] = []
    for _ in range(3):
        lengths = np.linalg.norm(rest, axis=1)
        free = lengths > 1e-6 * scale
        if not free.any():
            break
        k = int(np.flatnonzero(free)[np.argmin(lengths[free])])
        axes.append(rest[k] / lengths[k])
        rest = rest - np.outer(rest @ axes[-1], axes[-1])
    if len(axes) == 2:
        axes.append(np.cross(axes[0], axes[1]))
    rot = np.stack(axes, axis=1) if len(axes) == 3 else np.eye(3)
    if np.linalg.det(rot) < 0:
        rot[:, 2] = -rot[:, 2]
    local = c @ rot
    lo, hi = local.min(axis=0), local.max(axis=0)
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = rot @ (0.5 * (lo + hi))
    return hi - lo + 2.0 * float(padding), pose


def obstacle_id(prefix: str, label: str, label_id: int) -> str:
    return f"{prefix}{normalize_label(label) or 'object'}_{int(label_id)}"


@dataclass(frozen=True)
class ObstacleChange:
    operation: int  # scene.objects.ADD or REMOVE
    id: str
    size: np.ndarray | None = None
    pose: np.ndarray | None = None


class ObstacleTracker:
    def __init__(self, padding: float = 0.03, hold_time: float = 1.0, update_distance: float = 0.02,
                 prefix: str = "detected/") -> None:
        self.padding, self.hold_time, self.update_distance, self.prefix = padding, hold_time, update_distance, prefix
        self.sent: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # id -> (size, pose) last sent
        self.seen: dict[str, int] = {}  # id -> stamp (ns) it was last detected
        self._last_stamp: int | None = None

    def _moved(self, oid: str, size: np.ndarray, pose: np.ndarray) -> bool:
        if oid not in self.sent:
            return True
        old_size, old_pose = self.sent[oid]
        # how far a corner can have moved: the centre's shift, the size change, and the rotation at the half-diagonal
        turn = np.linalg.norm(pose[:3, :3] - old_pose[:3, :3], ord=2) * 0.5 * float(np.linalg.norm(size))
        shift = np.linalg.norm(pose[:3, 3] - old_pose[:3, 3]) + np.max(np.abs(size - old_size)) + turn
        return bool(shift > self.update_distance)

    def update(self, boxes: dict[str, np.ndarray], stamp_ns: int,
               ended: set[str] = frozenset()) -> list[ObstacleChange]:
        """Changes for one detection message: ``boxes`` id -> corners (8, 3) in the planning frame, ``ended`` the
        ids whose track ended in it."""
        changes = []
        if self._last_stamp is not None and stamp_ns < self._last_stamp - 1_000_000_000:
            ended = set(ended) | set(self.sent)  # time jumped back (bag loop, restarted camera): start afresh
            self.seen.clear()
        self._last_stamp = stamp_ns
        for oid, corners in boxes.items():
            size, pose = padded_box(corners, self.padding)
            self.seen[oid] = stamp_ns
            if self._moved(oid, size, pose):
                self.sent[oid] = (size, pose)
                changes.append(ObstacleChange(ADD, oid, size, pose))
        horizon = stamp_ns - int(self.hold_time * 1e9)
        gone = {oid for oid, t in self.seen.items() if t < horizon and oid not in boxes} | (set(ended) - set(boxes))
        for oid in sorted(gone):
            self.seen.pop(oid, None)
            if self.sent.pop(oid, None) is not None:
                changes.append(ObstacleChange(REMOVE, oid))
        return changes

    def current(self) -> list[ObstacleChange]:
        """ADD changes of every obstacle now sent (to republish for a planner that started later)."""
        return [ObstacleChange(ADD, oid, size, pose) for oid, (size, pose) in sorted(self.sent.items())]
