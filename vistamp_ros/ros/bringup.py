"""vistamp-bringup: planner_node and perception_node in ONE process (one MultiThreadedExecutor).

    vistamp-bringup                                   # config/planner_double_room.yaml, perception defaults
    vistamp-bringup --planner-params ur5_cell -P driver_joint_prefix:=ur_ -Q labels:="[mug]"
    vistamp-bringup --planner-params my_planner.yaml --perception-params my_perception.yaml --no-perception

--planner-params: a file in `ros__parameters` format, or a bare name `X` for the package's config/planner_X.yaml
(default double_room). --perception-params: optional file for perception_node. -P / -Q NAME:=VALUE override one
planner / perception parameter (VALUE parsed as YAML: numbers, true/false, [lists]); overrides win over the files.
Anything after --ros-args is handed to rclpy as usual. The equivalent for a full ROS install is
`ros2 launch vistamp_ros vistamp.launch.py`. Exit code 2 when a node cannot start (bad file or parameter).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml


def resolve_params_file(name_or_path: str) -> Path:
    p = Path(name_or_path).expanduser()
    if p.suffix in (".yaml", ".yml") or "/" in name_or_path:
        if not p.is_file():
            raise FileNotFoundError(f"parameter file {p} not found")
        return p.resolve()
    from vistamp_ros.paths import config_dir

    candidate = config_dir() / f"planner_{name_or_path}.yaml"
    if not candidate.is_file():
        known = sorted(f.stem[len("planner_"):] for f in config_dir().glob("planner_*.yaml"))
        raise FileNotFoundError(f"no config/planner_{name_or_path}.yaml (known: {', '.join(known)})")
    return candidate


def parse_overrides(items) -> list:
    """["name:=value", ...] -> [rclpy Parameter]; the value is YAML (so 3 is an int, 3.0 a float, [a, b] a list)."""
    from rclpy.parameter import Parameter

    out = []
    for item in items or []:
        if ":=" not in item:
            raise ValueError(f"override {item!r} is not NAME:=VALUE")
        name, text = item.split(":=", 1)
        value = yaml.safe_load(text) if text.strip() else ""
        if value is None:
            value = ""
        out.append(Parameter(name.strip(), value=value))
    return out


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    own, ros_args = argv[:cut], argv[cut:]
    ap = argparse.ArgumentParser(prog="vistamp-bringup", description=__doc__.split("\n\n")[0])
    ap.add_argument("--planner-params", default="double_room", help="planner params file or config name")
    ap.add_argument("--perception-params", default=None, help="perception_node params file")
    ap.add_argument("-P", "--planner-param", action="append", default=[], metavar="NAME:=VALUE")
    ap.add_argument("-Q", "--perception-param", action="append", default=[], metavar="NAME:=VALUE")
    ap.add_argument("--no-perception", action="store_true", help="start only the planner")
    args = ap.parse_args(own)

    import rclpy
    from rclpy.logging import get_logger

    from vistamp_ros.ros.perception_node import PerceptionConfigError, PerceptionNode
    from vistamp_ros.ros.planner_node import (EXIT_CONFIG_ERROR, EXIT_NOT_SAVED, PlannerConfigError, PlannerNode,
                                              answer_in_flight, exit_watchdog, init_ros, run_nodes)

    log = get_logger("vistamp_bringup")
    try:
        files = [resolve_params_file(args.planner_params)]
        if args.perception_params:
            pf = Path(args.perception_params).expanduser()
            if not pf.is_file():
                raise FileNotFoundError(f"parameter file {pf} not found")
            files.append(pf.resolve())
        planner_over = parse_overrides(args.planner_param)
        perception_over = parse_overrides(args.perception_param)
    except (FileNotFoundError, ValueError, yaml.YAMLError) as exc:
        print(f"vistamp-bringup: {exc}", file=sys.stderr)
        return EXIT_CONFIG_ERROR
    if not ros_args:
        ros_args = ["--ros-args"]
    for f in files:
        ros_args += ["--params-file", str(f)]
    stop = init_ros(["vistamp-bringup", *ros_args])
    planner = perception = None
    try:
        try:
            planner = PlannerNode(parameter_overrides=planner_over)
            if not args.no_perception:
                perception = PerceptionNode(parameter_overrides=perception_over)
        except (PlannerConfigError, PerceptionConfigError) as exc:
            log.fatal(f"cannot start: {exc}")
            if planner is not None:
                planner.node.destroy_node()
            return EXIT_CONFIG_ERROR
        log.info(f"running planner_node{' and perception_node' if perception else ''} in one process "
                 f"(params: {', '.join(map(str, files))})")
        saved = True
        try:  # as planner_node's main: a signal abandons the request in flight, then saves
            run_nodes([planner.node] + ([perception.node] if perception else []), stop)
            answer_in_flight(planner, stop)
        finally:
            saved = planner.close(abort=stop.force)
            planner._shutdown_logger().info("vistamp-bringup stopped")
            exit_watchdog(15.0, 0 if saved else EXIT_NOT_SAVED)
            planner.executor.close()
            if perception is not None:
                perception.node.destroy_node()
            planner.node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0 if saved else EXIT_NOT_SAVED


if __name__ == "__main__":
    sys.exit(main())
