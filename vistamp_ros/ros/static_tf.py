"""vistamp-static-tf: publish fixed transforms (a camera's extrinsic) on /tf_static, as tf2_ros's
static_transform_publisher does.

    vistamp-static-tf --config config/cell_camera.yaml
    vistamp-static-tf --parent world --child zed_left_camera_frame --xyz 1.2 0.0 1.6 --rpy 0.0 0.6 3.14159

The YAML holds ``transforms``: a list of ``{parent, child, xyz: [x, y, z], rpy: [roll, pitch, yaw]}`` (radians,
fixed-axis x-y-z as ROS's rpy) or ``quaternion: [x, y, z, w]`` instead of ``rpy``. The message is published once on a
transient-local topic (late subscribers get it) and the node stays up until Ctrl-C / SIGTERM. Exit codes: 0 after a
stop, 2 for a bad file or arguments.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

NODE_NAME = "vistamp_static_tf"


class StaticTfError(ValueError):
    pass


def transform_matrix(entry: dict, where: str) -> tuple[str, str, np.ndarray]:
    """(parent, child, 4x4) of one YAML entry; StaticTfError naming ``where`` and the problem."""
    from scipy.spatial.transform import Rotation

    try:
        parent, child = str(entry["parent"]), str(entry["child"])
        xyz = np.asarray(entry.get("xyz", [0.0, 0.0, 0.0]), dtype=np.float64).reshape(3)
        if "quaternion" in entry and "rpy" in entry:
            raise StaticTfError(f"{where}: give rpy or quaternion, not both")
        if "quaternion" in entry:
            q = np.asarray(entry["quaternion"], dtype=np.float64).reshape(4)
            if not np.all(np.isfinite(q)) or np.linalg.norm(q) < 1e-9:
                raise StaticTfError(f"{where}: quaternion must be finite and non-zero, got {q.tolist()}")
            rot = Rotation.from_quat(q / np.linalg.norm(q)).as_matrix()
        else:
            rpy = np.asarray(entry.get("rpy", [0.0, 0.0, 0.0]), dtype=np.float64).reshape(3)
            rot = Rotation.from_euler("xyz", rpy).as_matrix()  # fixed axes x, y, z = ROS roll, pitch, yaw
    except KeyError as exc:
        raise StaticTfError(f"{where}: missing {exc}") from None
    except (TypeError, ValueError) as exc:
        if isinstance(exc, StaticTfError):
            raise
        raise StaticTfError(f"{where}: {exc}") from None
    if not parent or not child or parent == child:
        raise StaticTfError(f"{where}: parent and child must be two non-empty frame names, got {parent!r}, {child!r}")
    if not np.all(np.isfinite(xyz)) or not np.all(np.isfinite(rot)):
        raise StaticTfError(f"{where}: xyz and the rotation must be finite")
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, xyz
    return parent, child, m


def read_config(path: str | Path) -> list[tuple[str, str, np.ndarray]]:
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise StaticTfError(f"{path}: {exc}") from None
    entries = (data or {}).get("transforms") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not entries:
        raise StaticTfError(f"{path}: needs a non-empty list 'transforms'")
    return [transform_matrix(e if isinstance(e, dict) else {}, f"{path}: transforms[{i}]")
            for i, e in enumerate(entries)]


def tf_message(transforms, stamp) -> object:
    """tf2_msgs/TFMessage of (parent, child, 4x4) triples at ``stamp`` (builtin_interfaces/Time)."""
    from geometry_msgs.msg import TransformStamped
    from std_msgs.msg import Header
    from tf2_msgs.msg import TFMessage

    from vistamp_ros.ros.conversions import matrix_to_transform

    return TFMessage(transforms=[TransformStamped(header=Header(frame_id=p, stamp=stamp), child_frame_id=c,
                                                  transform=matrix_to_transform(m)) for p, c, m in transforms])


def parse_args(argv):
    p = argparse.ArgumentParser(prog="vistamp-static-tf", description=__doc__.splitlines()[0])
    p.add_argument("--config", help="YAML with a list 'transforms'")
    p.add_argument("--parent")
    p.add_argument("--child")
    p.add_argument("--xyz", type=float, nargs=3, default=[0.0, 0.0, 0.0])
    p.add_argument("--rpy", type=float, nargs=3, default=None)
    p.add_argument("--quaternion", type=float, nargs=4, default=None, metavar=("X", "Y", "Z", "W"))
    return p.parse_known_args(argv)


def main(argv=None) -> int:
    import rclpy
    from rclpy.logging import get_logger
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage

    argv = sys.argv[1:] if argv is None else argv
    args, ros_args = parse_args(argv)
    log = get_logger(NODE_NAME)
    try:
        if args.config:
            transforms = read_config(args.config)
        elif args.parent and args.child:
            entry = {"parent": args.parent, "child": args.child, "xyz": args.xyz}
            if args.rpy is not None:
                entry["rpy"] = args.rpy
            if args.quaternion is not None:
                entry["quaternion"] = args.quaternion
            transforms = [transform_matrix(entry, "command line")]
        else:
            raise StaticTfError("give --config FILE, or --parent and --child (with --xyz and --rpy or --quaternion)")
    except StaticTfError as exc:
        log.fatal(f"cannot start: {exc}")
        return 2
    from vistamp_ros.ros.planner_node import exit_watchdog, init_ros, run_nodes

    # our SIGINT/SIGTERM handling (as planner_node's): rclpy.spin with rclpy's handlers could miss a SIGTERM
    stop = init_ros(["vistamp-static-tf", *ros_args])
    try:
        node = rclpy.create_node(NODE_NAME)
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        pub = node.create_publisher(TFMessage, "/tf_static", qos)
        pub.publish(tf_message(transforms, node.get_clock().now().to_msg()))
        node.get_logger().info("publishing on /tf_static: " + "; ".join(
            f"{p} <- {c} xyz {np.round(m[:3, 3], 4).tolist()}" for p, c, m in transforms))
        try:
            run_nodes([node], stop, num_threads=1)
        finally:
            exit_watchdog(5.0)  # nothing to save: a middleware teardown that hangs must not keep us alive
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
