"""vistamp-call: call the planner's `plan_to_illuminate` service from the shell.

    vistamp-call --center 1 0.5 0.6 --radius 0.1 --planner fov_prm
    vistamp-call --cloud-file pts.npy --planner fov_rrt --time-limit 20 --execute
    vistamp-call --center 3.6 1.5 0.8 --radius 0.1 \
        --start-json '{"base_x": 3.6, "base_y": 0, "base_yaw": 3.1416, "shoulder_pan_joint": 0, ...}'

Prints the result code name, the message, planning time, path length, visible fraction and the number of
trajectory points (`--json`: one JSON object instead). Exit code 0 on SUCCESS, 1 on any other result code,
3 when the service is not found or does not answer within --timeout seconds, 2 for bad arguments.

`--start-json`: a JSON object {joint name: position} or {"name": [...], "position": [...]}; without it the node uses
its latest /joint_states. `--cloud-file`: a .npy (N, 3) array, or a text file of N lines "x y z"; sent as a
float32 (or `--cloud-float64`) PointCloud2 in `--frame`.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from vistamp_ros.ros.dds import stay_on_machine

SERVICE = "/plan_to_illuminate"


def _load_points(path: str) -> np.ndarray:
    pts = np.load(path) if path.endswith(".npy") else np.loadtxt(path, ndmin=2)
    pts = np.asarray(pts, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"{path}: expected an (N, 3) array of points, got shape {pts.shape}")
    return pts


def _joint_state(text: str):
    from sensor_msgs.msg import JointState

    data = json.loads(text)
    if isinstance(data, dict) and "name" in data:
        names, pos = list(data["name"]), [float(v) for v in data.get("position", [])]
    elif isinstance(data, dict):
        names, pos = list(data), [float(v) for v in data.values()]
    else:
        raise ValueError("--start-json must be a JSON object")
    return JointState(name=[str(n) for n in names], position=pos)


def build_request(args):
    from vistamp_msgs.srv import PlanToIlluminate

    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.ros import conversions as conv

    req = PlanToIlluminate.Request()
    center = args.center if args.center is not None else [0.0, 0.0, 0.0]
    req.target = conv.sphere_to_msg(Sphere(center, args.radius), frame_id=args.frame)
    if args.cloud_file:
        req.target_cloud = conv.cloud_from_points(_load_points(args.cloud_file), frame_id=args.frame,
                                                  dtype=np.float64 if args.cloud_float64 else np.float32)
    if args.start_json:
        req.start_state = _joint_state(args.start_json)
    req.planner = args.planner
    req.min_visible_fraction = float(args.alpha)
    req.time_limit = float(args.time_limit)
    req.execute = bool(args.execute)
    req.seed = int(args.seed)
    return req


def summarize(resp) -> dict:
    from vistamp_ros.planning.status import Status

    try:
        name = Status(resp.result_code).name
    except ValueError:
        name = f"UNKNOWN({resp.result_code})"
    return {
        "result_code": int(resp.result_code),
        "result": name,
        "message": resp.message,
        "planner": resp.planner,
        "planning_time": float(resp.planning_time),
        "path_length": float(resp.path_length),
        "visible_fraction": float(resp.visible_fraction),
        "trajectory_points": len(resp.trajectory.points),
        "roadmap_nodes": int(resp.roadmap_nodes),
        "goal": dict(zip(resp.goal_state.name, [float(v) for v in resp.goal_state.position])),
    }


def call_once(prog: str, srv_type, service: str, request, wait_timeout: float, answer_timeout: float):
    """One call of ``service`` from a node of its own: the response, or an exit code (3: no service or no answer
    in time, with the reason on stderr; 130: interrupted)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    stay_on_machine()  # loopback-only sockets when discovery is LOCALHOST (ros/dds.py)
    rclpy.init(context=context)
    try:
        node = rclpy.create_node(prog.replace("-", "_"), context=context)
        client = node.create_client(srv_type, service)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        if not client.wait_for_service(timeout_sec=wait_timeout):
            print(f"{prog}: service {service} not available within {wait_timeout:g} s "
                  f"(ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE?)", file=sys.stderr)
            return 3
        future = client.call_async(request)
        executor.spin_until_future_complete(future, timeout_sec=answer_timeout)
        if not future.done():
            client.remove_pending_request(future)
            print(f"{prog}: no answer from {service} within {answer_timeout:g} s", file=sys.stderr)
            return 3
        return future.result()
    except KeyboardInterrupt:
        return 130
    finally:
        context.try_shutdown()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="vistamp-call", description="Call plan_to_illuminate and print the answer.")
    ap.add_argument("--center", type=float, nargs=3, metavar=("X", "Y", "Z"), help="target centre [m]")
    ap.add_argument("--radius", type=float, default=0.1, help="target radius [m] (default 0.1)")
    ap.add_argument("--cloud-file", help=".npy (N,3) or text file of points; plans for their enclosing sphere")
    ap.add_argument("--cloud-float64", action="store_true", help="send the cloud as FLOAT64 fields")
    ap.add_argument("--frame", default="world", help="frame id of the target / cloud (default world)")
    ap.add_argument("--planner", default="", help="fov_prm, fov_rrt, prm, rrt, vir ('' = node default)")
    ap.add_argument("--alpha", type=float, default=0.0, help="min visible fraction in (0, 1] (0 = node default)")
    ap.add_argument("--time-limit", type=float, default=0.0, help="planning budget [s] (0 = node default)")
    ap.add_argument("--start-json", help="start state as JSON (default: the node's latest /joint_states)")
    ap.add_argument("--execute", action="store_true", help="also execute the trajectory on the controller (the "
                    "answer comes when it has finished)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--service", default=SERVICE, help=f"service name (default {SERVICE})")
    ap.add_argument("--timeout", type=float, default=30.0,
                    help="seconds to wait for the service to appear and, again, for the answer (at least "
                         "time limit + 15 s; default 30)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    if args.center is None and not args.cloud_file:
        ap.error("give --center X Y Z (and --radius) or --cloud-file")

    from vistamp_msgs.srv import PlanToIlluminate

    try:
        request = build_request(args)
    except (ValueError, OSError) as exc:
        print(f"vistamp-call: {exc}", file=sys.stderr)
        return 2
    # never give up before the planner's budget
    resp = call_once("vistamp-call", PlanToIlluminate, args.service, request, args.timeout,
                     max(args.timeout, args.time_limit + 15.0))
    if isinstance(resp, int):
        return resp
    s = summarize(resp)
    if args.json:
        print(json.dumps(s))
    else:
        print(f"result: {s['result']} ({s['result_code']})")
        print(f"message: {s['message']}")
        print(f"planner: {s['planner']}")
        print(f"planning time: {s['planning_time']:.3f} s")
        print(f"path length: {s['path_length']:.4f}")
        print(f"visible fraction: {s['visible_fraction']:.4f}")
        print(f"trajectory points: {s['trajectory_points']}")
        print(f"roadmap nodes: {s['roadmap_nodes']}")
    return 0 if resp.result_code == 1 else 1


if __name__ == "__main__":
    sys.exit(main())
