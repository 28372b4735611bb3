"""What the rclpy command-line tools of this package (vistamp-record, vistamp-replay) share: their own arguments
before `--ros-args`, and one node with SIGINT/SIGTERM turned into a stop flag."""

from __future__ import annotations

import argparse
import signal
import sys
from contextlib import contextmanager
from typing import Callable, Iterator

from vistamp_ros.ros.dds import stay_on_machine


def parse_with_ros_args(parser: argparse.ArgumentParser, argv=None) -> tuple[argparse.Namespace, list[str]]:
    """(the tool's arguments parsed by `parser`, the ROS arguments from `--ros-args` on) of argv (default
    sys.argv[1:])."""
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    return parser.parse_args(argv[:cut]), argv[cut:]


@contextmanager
def cli_node(node_name: str, ros_args: list[str]) -> Iterator[tuple[object, Callable[[], bool]]]:
    """rclpy initialised without its signal handlers and one node: yields (node, should_stop), should_stop() true
    once SIGINT or SIGTERM arrived. The node is destroyed and rclpy shut down on exit."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    stop = {"flag": False}

    def _on_signal(signum, _frame):
        stop["flag"] = True

    stay_on_machine()  # loopback-only sockets when discovery is LOCALHOST (ros/dds.py)
    rclpy.init(args=[sys.argv[0], *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    node = rclpy.create_node(node_name)
    try:
        yield node, lambda: stop["flag"]
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
