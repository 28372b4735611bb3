"""Transforms between frames, from /tf_static and /tf (tf2_msgs/TFMessage), for nodes without tf2_ros.

On a full ROS 2 install tf2_ros's Buffer would do this; the PyPI route has no tf2_ros wheel, so ``FrameGraph`` keeps
the transforms it was given and answers lookups with pytransform3d's ``TransformManager`` (the graph search and the
chaining of transforms), and ``TfListener`` feeds it from the two topics the way tf2_ros's TransformListener
subscribes to them (/tf_static transient local and reliable, /tf reliable).

Time: a static transform holds at every stamp. A dynamic one (/tf) is taken at the sample nearest to the requested
stamp when one lies within ``tolerance`` seconds of it (no interpolation: the cell's camera and arm base are
static; a moving frame whose samples are further apart than the tolerance is not found). A stamp of 0 asks for the
latest sample. ``lookup`` raises ``FrameLookupError`` naming both frames and what is known.
"""

from __future__ import annotations

import threading
import time
from collections import deque

import numpy as np


class FrameLookupError(LookupError):
    pass


def _strip(frame: str) -> str:
    return frame[1:] if frame.startswith("/") else frame


class FrameGraph:
    """Static and time-stamped transforms parent <- child (4x4, child coordinates to parent coordinates)."""

    def __init__(self, history: int = 100, tolerance: float = 0.5) -> None:
        self.history, self.tolerance = int(history), float(tolerance)
        self._static: dict[tuple[str, str], np.ndarray] = {}
        self._dynamic: dict[tuple[str, str], deque] = {}
        self._lock = threading.Lock()

    def set_transform(self, parent: str, child: str, matrix: np.ndarray, stamp: float | None = None) -> None:
        """Add parent <- child; ``stamp`` None means static (it replaces any earlier static one of the pair)."""
        parent, child = _strip(parent), _strip(child)
        m = np.asarray(matrix, dtype=np.float64).reshape(4, 4)
        if not np.all(np.isfinite(m)) or not np.allclose(m[3], [0, 0, 0, 1]):
            raise ValueError(f"transform {parent} <- {child} is not a finite rigid transform")
        with self._lock:
            if stamp is None:
                self._static[(parent, child)] = m
            else:
                samples = self._dynamic.setdefault((parent, child), deque(maxlen=self.history))
                samples.append((float(stamp), m))

    def frames(self) -> set[str]:
        with self._lock:
            pairs = list(self._static) + list(self._dynamic)
        return {f for pair in pairs for f in pair}

    def lookup(self, target: str, source: str, stamp: float = 0.0) -> np.ndarray:
        """The 4x4 transform taking ``source`` coordinates to ``target`` coordinates at ``stamp`` (s)."""
        from pytransform3d.transform_manager import TransformManager

        target, source = _strip(target), _strip(source)
        if target == source:
            return np.eye(4)
        manager = TransformManager(strict_check=False, check=False)
        with self._lock:
            for (parent, child), m in self._static.items():
                manager.add_transform(child, parent, m)
            for (parent, child), samples in self._dynamic.items():
                if (parent, child) in self._static or not samples:
                    continue
                if stamp <= 0.0:
                    manager.add_transform(child, parent, samples[-1][1])
                    continue
                t, m = min(samples, key=lambda s: abs(s[0] - stamp))
                if abs(t - stamp) <= self.tolerance:
                    manager.add_transform(child, parent, m)
        known = sorted(self.frames())
        try:
            return np.asarray(manager.get_transform(source, target), dtype=np.float64)
        except (KeyError, ValueError) as exc:
            raise FrameLookupError(
                f"no transform from frame '{source}' to frame '{target}' at t = {stamp:.3f} s "
                f"(known frames: {', '.join(known) or 'none'}; {type(exc).__name__})") from None


class TfListener:
    """Subscribes ``node`` to /tf_static and /tf and keeps a ``FrameGraph``; ``lookup`` waits up to ``timeout``
    seconds for a transform that has not arrived yet."""

    def __init__(self, node, graph: FrameGraph | None = None, callback_group=None) -> None:
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from tf2_msgs.msg import TFMessage

        self.graph = graph if graph is not None else FrameGraph()
        static_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        dynamic_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self._subs = [node.create_subscription(TFMessage, "/tf_static", self._on_static, static_qos,
                                               callback_group=callback_group),
                      node.create_subscription(TFMessage, "/tf", self._on_dynamic, dynamic_qos,
                                               callback_group=callback_group)]

    def _add(self, msg, static: bool) -> None:
        from vistamp_ros.ros.conversions import time_to_sec, transform_to_matrix

        for t in msg.transforms:
            try:
                self.graph.set_transform(t.header.frame_id, t.child_frame_id, transform_to_matrix(t.transform),
                                         None if static else time_to_sec(t.header.stamp))
            except ValueError:
                continue  # a malformed transform is not kept

    def _on_static(self, msg) -> None:
        self._add(msg, static=True)

    def _on_dynamic(self, msg) -> None:
        self._add(msg, static=False)

    def lookup(self, target: str, source: str, stamp: float = 0.0, timeout: float = 0.0) -> np.ndarray:
        deadline = time.monotonic() + max(0.0, timeout)
        while True:
            try:
                return self.graph.lookup(target, source, stamp)
            except FrameLookupError:
                if time.monotonic() >= deadline:
                    raise
                time.sleep(0.02)
