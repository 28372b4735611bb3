"""The robot as the cell describes it: the URDF that robot_state_publisher publishes on ``/robot_description``
(std_msgs/String, reliable, transient local: a late subscriber gets the last one), with the UR driver's factory
calibration applied by ur_description.

`wait_for_robot_description` takes it before the planner loads its robot; `store_description` writes it, named by
its sha256, where `load_robot(..., urdf=path)` reads it. Mesh URIs (``package://ur_description/...``) resolve as
for any URDF (`robot/urdf.py`: the ROS install, then the vendored ur_description).
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

DESCRIPTION_QOS_DEPTH = 1


class RobotDescriptionTimeout(RuntimeError):
    """No description arrived on the topic in time."""


def description_qos():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=DESCRIPTION_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def wait_for_robot_description(node, topic: str, timeout: float) -> str:
    """The first non-empty std_msgs/String on ``topic`` within ``timeout`` s (spinning ``node`` on a private
    executor); raises RobotDescriptionTimeout naming the topic."""
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    got: list[str] = []
    sub = node.create_subscription(String, topic, lambda msg: got.append(msg.data) if msg.data.strip() else None,
                                   description_qos())
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + timeout
        while not got and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.remove_node(node)
        executor.shutdown()
        node.destroy_subscription(sub)
    if not got:
        raise RobotDescriptionTimeout(f"no robot description on {topic!r} within {timeout:g} s (robot_state_publisher "
                                      "publishes it, transient local, as std_msgs/String)")
    return got[0]


def description_sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def store_description(text: str, directory: Path) -> Path:
    """Write ``text`` to ``directory/<sha256[:16]>.urdf`` (once per content) and return the path."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{description_sha(text)[:16]}.urdf"
    if not path.is_file() or path.read_text() != text:
        tmp = path.with_suffix(".tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return path
