"""vistamp-demo: the whole pipeline on a bundled bag, over real DDS, in well under two minutes (`make demo`).

    vistamp-demo                                  # bag table_s1, fov_prm, seed 2
    vistamp-demo --bag shelf2_s2 --planner fov_rrt --seed 3
    vistamp-demo --bag /data/cell_run_07 -Q labels:="[mug]" -Q detections_topic:=/zed2i/zed_node/obj_det/objects

What it does (every node its own process with this venv's python, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, a
ROS_DOMAIN_ID leased for the run, ROS_HOME=<checkout>/out/ros_home):

1. starts planner_node (config/planner_ur5_cell.yaml: fixed UR5 in the paper's cell; prebuild: true, so the VI-tree
   is loaded from $ROS_HOME/vistamp/ur5_cell-ur5_fixed, or built on the first run and cached there, with the
   fov_prm roadmap, which grows from run to run) and perception_node (detections -> the minimum enclosing sphere
   of the boxes on /vistamp/target_sphere);
   and vistamp-ur-sim, the simulated UR controller (FollowJointTrajectory, /joint_states), standing where the bag's
   robot stood (its last /joint_states);
2. starts vistamp-record on /vistamp/planned_trajectory and /joint_states (-> <out>/trajectory_bag);
3. replays the bag (vistamp-replay): its ZED detections reach perception_node;
4. takes the last target sphere perception_node published and calls plan_to_illuminate with it (start: the latest
   /joint_states, `--planner`, fixed `--seed`, execute=true: the simulated controller runs it); a sampling
   failure (TIMED_OUT, INVALID_MOTION_PLAN, PLANNING_FAILED) is retried with seed + 1 (`--attempts`, default 3),
   then once with `--fallback` (default fov_rrt); the summary says which planner and seed produced the plan;
5. reads the recorded bag back (rosbags), recomputes what the robot's last recorded state's beam sees ("executed:
   goal reached in X s, final beam lights Y of the target"), prints a summary,
   writes <out>/plan.png (scene, robot at start and goal, the cone on the target) and <out>/summary.json;
6. stops every process (SIGINT; the planner saves its caches), also on Ctrl-C, SIGTERM and errors.

The beam: the cell's robot model carries a 10 deg beam, which cannot light 75 % of the bag targets (the enclosing
ball of a mug and a pen holder, r ~0.15 m, partly inside the table) from anywhere the arm reaches; the demo runs the
planner with a 30 deg flashlight (`--aperture`, `-P fov_aperture_deg:=...`).

Exit code 0 on success; 1 when planning or execution fails or the last recorded state does not see the target; 2 for bad arguments;
3 when a process does not start, a topic or service does not appear, or something times out; 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from vistamp_ros.ros.background import BackgroundNode
from vistamp_ros.ros.processes import LoggedProcess

FULL_PLAN_TOPIC_DEFAULT = "/vistamp/planned_trajectory"
TARGET_TOPIC = "/vistamp/target_sphere"
JOINT_STATES_TOPIC = "/joint_states"
SERVICE = "/plan_to_illuminate"
DEFAULT_APERTURE_DEG = 30.0
DISCOVERY = 15.0
EXIT_PLAN_FAILED, EXIT_USAGE, EXIT_INFRA, EXIT_INTERRUPTED = 1, 2, 3, 130
# Sampling failures: another seed may succeed (INVALID_MOTION_PLAN: the planner's goal test accepted a state that
# the independent verification finds just below alpha). Bad input (frame, target, start state...) is never retried.
RETRY_CODES = (-1, -2, -6)  # PLANNING_FAILED, INVALID_MOTION_PLAN, TIMED_OUT


class DemoError(RuntimeError):
    def __init__(self, message: str, code: int = EXIT_INFRA):
        super().__init__(message)
        self.code = code


class Interrupted(BaseException):
    pass


def checkout_root() -> Path:
    from vistamp_ros.paths import source_root

    root = source_root()
    return root if (root / "setup.py").is_file() else Path.cwd()


def bundled_bags_dir() -> Path:
    return checkout_root() / "test" / "fixtures" / "bags"


def resolve_bag(arg: str) -> Path:
    p = Path(arg).expanduser()
    if p.exists():
        return p.resolve()
    candidate = bundled_bags_dir() / arg
    if candidate.is_dir():
        return candidate
    known = sorted(d.name for d in bundled_bags_dir().glob("*") if (d / "metadata.yaml").is_file())
    raise DemoError(f"bag {arg!r} not found (a path, or a bundled bag: {', '.join(known) or 'none'})", EXIT_USAGE)


def _rel(p: Path) -> str:
    try:
        return str(Path(p).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)


def _ros_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


class Child(LoggedProcess):
    """One node / tool process: the venv python, output in a log file, stopped with SIGINT then harder."""

    def __init__(self, name: str, module: str, args: list[str], env: dict, log_dir: Path):
        self.name = name
        super().__init__([sys.executable, "-m", module, *args], env, log_dir / f"{name}.log", header=True)

    def tail(self, n: int = 15) -> str:
        return "\n".join("    " + line for line in self.output().splitlines()[-n:])

    def wait(self, timeout: float) -> int | None:
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, timeout: float = 20.0) -> int:
        """SIGINT (clean shutdown: caches saved, bags closed), then SIGTERM, then SIGKILL."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if self.proc.poll() is not None:
                break
            try:
                self.proc.send_signal(sig)
            except ProcessLookupError:
                break
            if self.wait(wait) is not None:
                break
        if not self._log.closed:
            self._log.close()
        return self.proc.returncode if self.proc.returncode is not None else -9


class Graph(BackgroundNode):
    """This process's node (own rclpy context on the run's domain), spun in a background thread."""

    def __init__(self, domain_id: int):
        from rclpy.signals import SignalHandlerOptions

        super().__init__(domain_id, "vistamp_demo", thread_name="vistamp_demo_spin",
                         signal_handler_options=SignalHandlerOptions.NO)

    def setup(self):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from vistamp_msgs.msg import TargetSphere
        from vistamp_msgs.srv import PlanToIlluminate

        self.client = self.node.create_client(PlanToIlluminate, SERVICE)
        self._lock = threading.Lock()
        self.targets: list[tuple[float, object]] = []
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.target_sub = self.node.create_subscription(TargetSphere, TARGET_TOPIC, self._on_target, latched)

    def _on_target(self, msg):
        with self._lock:
            self.targets.append((time.monotonic(), msg))

    def last_target(self):
        with self._lock:
            return self.targets[-1] if self.targets else (None, None)

    def n_targets(self) -> int:
        with self._lock:
            return len(self.targets)

    def subscribed(self, topic: str, node_name: str) -> bool:
        return any(i.node_name == node_name for i in self.node.get_subscriptions_info_by_topic(topic))


def wait_for(pred, timeout: float, children=(), what: str = "", period: float = 0.1) -> None:
    """Poll `pred` until true; DemoError when `timeout` passes or one of `children` exits."""
    deadline = time.monotonic() + timeout
    while True:
        if pred():
            return
        for c in children:
            if not c.alive():
                raise DemoError(f"{c.name} exited with code {c.proc.returncode} while waiting for {what}; "
                                f"its log ({_rel(c.log_path)}):\n{c.tail()}")
        if time.monotonic() >= deadline:
            detail = "".join(f"\n  {c.name} ({_rel(c.log_path)}):\n{c.tail(8)}" for c in children)
            raise DemoError(f"timed out after {timeout:g} s waiting for {what}{detail}")
        time.sleep(period)


def load_planner_params(path: Path, overrides: dict) -> dict:
    import yaml

    data = yaml.safe_load(path.read_text()) or {}
    params = dict((data.get("planner_node") or {}).get("ros__parameters") or {})
    params.update(overrides)
    return params


def parse_overrides(items) -> dict:
    import yaml

    out = {}
    for item in items or []:
        if ":=" not in item:
            raise DemoError(f"override {item!r} is not NAME:=VALUE", EXIT_USAGE)
        name, text = item.split(":=", 1)
        value = yaml.safe_load(text) if text.strip() else ""
        out[name.strip()] = "" if value is None else value
    return out


def read_trajectory_bag(path: Path, topics: list[str]):
    """{topic: [JointTrajectory or JointState]} read back with rosbags (the bag written by vistamp-record)."""
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    types = {"trajectory_msgs/msg/JointTrajectory": JointTrajectory, "sensor_msgs/msg/JointState": JointState}
    out = {t: [] for t in topics}
    with Reader(path) as reader:
        for conn, _t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(deserialize_message(bytes(raw), types[conn.msgtype]))
    return out


def last_joint_state(bag: Path, names: tuple[str, ...], prefix: str = "") -> list[float] | None:
    """The bag's last /joint_states positions of ``names`` (prefixed), None when it has none."""
    from rosbags.rosbag2 import Reader

    from vistamp_ros.ros.bags.types import make_typestore

    store, last = make_typestore(), None
    with Reader(bag) as reader:
        for conn, _t, raw in reader.messages():
            if conn.topic == JOINT_STATES_TOPIC:
                last = store.deserialize_cdr(raw, conn.msgtype)
    if last is None:
        return None
    index = {n: i for i, n in enumerate(last.name)}
    try:
        return [float(last.position[index[prefix + n]]) for n in names]
    except KeyError:
        return None


def render_plan(scene, robot, start_q, goal_q, fov, target, png: Path, title: str) -> Path:
    from vistamp_ros.robot.kinematics import flashlight_ray
    from vistamp_ros.viz.render import render_scene

    apex, axis = flashlight_ray(robot, goal_q)
    # draw the beam up to just behind the target (the full 3 m range would cross the whole cell)
    reach = min(fov.range, float(np.linalg.norm(target.center - apex)) + 1.5 * float(target.radius))
    states = [start_q, goal_q] if not np.allclose(start_q, goal_q) else [goal_q]
    # look at the beam from the side (the robot's side of it), slightly from above
    d = target.center - apex
    azim = float(np.degrees(np.arctan2(d[1], d[0]))) - 110.0
    return render_scene(scene, png, robot=robot, states=states, cones=[(apex, axis, fov.half_angle, reach)],
                        targets=[target], title=title, view=(20.0, azim))


def run(args, out_dir: Path, ros_home: Path, log_dir: Path, children: dict, graph_box: list) -> dict:
    from vistamp_msgs.srv import PlanToIlluminate

    from vistamp_ros.geometry.primitives import FieldOfView
    from vistamp_ros.planning.status import Status
    from vistamp_ros.planning.verify import reference_visible_fraction
    from vistamp_ros.robot.kinematics import flashlight_ray
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.ros import conversions as conv
    from vistamp_ros.ros.bringup import resolve_params_file
    from vistamp_ros.ros.selftest import DomainLease, ros_env
    from vistamp_ros.planning.registry import PLANNERS
    from vistamp_ros.robot.spec import RobotError
    from vistamp_ros.scene.loader import SceneError, load_scene

    t_start = time.monotonic()
    say = (lambda text: None) if args.quiet else (lambda text: print(f"[{time.monotonic() - t_start:5.1f} s] {text}",
                                                                    flush=True))
    bag = resolve_bag(args.bag)
    try:
        params_file = resolve_params_file(args.params)
    except FileNotFoundError as exc:
        raise DemoError(str(exc), EXIT_USAGE) from None
    # the demo's robot is the simulated controller: execution allowed (a real cell's node starts with it off)
    planner_over = {"fov_aperture_deg": float(args.aperture), "execution_enabled": True,
                    **parse_overrides(args.planner_param)}
    perception_over = {"detections_qos": "reliable", **parse_overrides(args.perception_param)}
    params = load_planner_params(params_file, planner_over)
    for name in (args.planner, args.fallback):
        if name and name not in PLANNERS:
            raise DemoError(f"unknown planner {name!r} (choose one of {', '.join(PLANNERS)})", EXIT_USAGE)
    try:  # the same models the node loads (for the checks and the picture)
        scene = load_scene(str(params.get("scene", "double_room")))
        robot = load_robot(str(params.get("robot") or scene.default_robot))
    except (SceneError, RobotError, OSError, ValueError) as exc:
        raise DemoError(f"{params_file.name} + overrides: {exc}", EXIT_USAGE) from None
    aperture = float(params.get("fov_aperture_deg", 0.0) or 0.0)
    fov_range = float(params.get("fov_range", 0.0) or 0.0)
    fov = FieldOfView(half_angle=np.deg2rad(aperture) / 2 if aperture > 0 else robot.fov.half_angle,
                      range=fov_range if fov_range > 0 else robot.fov.range)
    alpha = float(args.alpha) if args.alpha > 0 else float(params.get("default_alpha", 0.75))
    states_topic = JOINT_STATES_TOPIC
    full_topic = str(params.get("full_plan_topic", FULL_PLAN_TOPIC_DEFAULT))
    cache_dir = Path(params["cache_dir"]) if params.get("cache_dir") else (
        ros_home / "vistamp" / f"{scene.name}-{robot.name}")
    vi_cached = (cache_dir / "vi_tree.npz").exists()

    lease = DomainLease()
    graph_box.append(lease)
    env = ros_env(lease.domain_id)
    env["ROS_HOME"] = str(ros_home)
    env["PYTHONFAULTHANDLER"] = "1"
    os.environ.update({k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID", "ROS_HOME",
                                           "RMW_IMPLEMENTATION")})
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    say(f"ROS_DOMAIN_ID={lease.domain_id} (leased), ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, "
        f"ROS_HOME={_rel(ros_home)}; logs in {_rel(log_dir)}")

    def p_args(over: dict) -> list[str]:
        out = []
        for k, v in over.items():
            if isinstance(v, (list, tuple)):
                v = "[" + ", ".join(_ros_value(x) for x in v) + "]"
            out += ["-p", f"{k}:={_ros_value(v)}"]
        return out

    prefix = str(params.get("driver_joint_prefix", ""))
    initial = last_joint_state(bag, tuple(robot.arm_joint_names), prefix)
    if initial is None:
        raise DemoError(f"{bag} has no {JOINT_STATES_TOPIC} with the arm's joints: the simulated controller cannot "
                        "stand where the bag's robot stood", EXIT_USAGE)
    children["controller"] = Child("ur_controller_sim", "vistamp_ros.ros.ur_controller_sim",
                                   ["--ros-args", *p_args({"initial_positions": initial,
                                                                   **({"joint_prefix": prefix} if prefix else {})})],
                                   env, log_dir)
    say(f"starting vistamp-ur-sim (the simulated UR controller) at the bag's last joint state, planner_node "
        f"({params_file.name}: scene {scene.name}, robot {robot.name}, beam "
        f"{np.rad2deg(2 * fov.half_angle):.0f} deg / {fov.range:g} m, alpha {alpha:g}) and perception_node")
    children["planner"] = Child("planner_node", "vistamp_ros.ros.planner_node",
                                ["--ros-args", "--params-file", str(params_file), *p_args(planner_over)], env, log_dir)
    children["perception"] = Child("perception_node", "vistamp_ros.ros.perception_node",
                                   ["--ros-args", *p_args(perception_over)], env, log_dir)
    graph = Graph(lease.domain_id)
    graph_box.append(graph)
    nodes = [children["planner"], children["perception"], children["controller"]]
    wait_for(lambda: graph.client.service_is_ready(), args.startup_timeout, nodes, f"the service {SERVICE}")
    wait_for(lambda: graph.node.count_publishers(TARGET_TOPIC) >= 1, args.startup_timeout, nodes,
             f"perception_node's {TARGET_TOPIC}")
    say("both nodes are up")

    bag_out = out_dir / "trajectory_bag"
    children["record"] = Child("vistamp_record", "vistamp_ros.ros.bags.record",
                               ["--topics", full_topic, states_topic, "-o", str(bag_out),
                                "--wait-timeout", str(args.startup_timeout)], env, log_dir)
    rec = children["record"]
    wait_for(lambda: "recording [" in rec.output() and graph.subscribed(states_topic, "vistamp_record")
             and graph.subscribed(full_topic, "vistamp_record"), args.startup_timeout, [*nodes, rec],
             "vistamp-record to subscribe")
    say(f"recording {full_topic} and {states_topic} to {_rel(bag_out)}")

    say(f"replaying {_rel(bag)} (rate {args.rate:g})")
    n_before = graph.n_targets()
    children["replay"] = Child("vistamp_replay", "vistamp_ros.ros.bags.replay",
                               [str(bag), "--rate", str(args.rate), "--wait-for-subscribers", str(DISCOVERY)],
                               env, log_dir)
    replay = children["replay"]
    wait_for(lambda: not replay.alive(), args.timeout, nodes, "the replay to finish")
    if replay.proc.returncode != 0:
        raise DemoError(f"vistamp-replay exited with code {replay.proc.returncode}:\n{replay.tail()}")
    replay_log = replay.output()
    summary_line = next((ln for ln in reversed(replay_log.splitlines()) if "published" in ln), "")
    say("replay done: " + summary_line.split("]: ", 1)[-1])
    for line in replay_log.splitlines():
        if "[WARN]" in line:
            say("  replay warning: " + line.split("]: ", 1)[-1])

    # the last target sphere: settled when nothing new came for a second after the replay
    wait_for(lambda: graph.n_targets() > n_before, 15.0, nodes,
             f"a target sphere on {TARGET_TOPIC} (perception_node found no usable object in the bag's detections? "
             f"see {_rel(children['perception'].log_path)})")
    wait_for(lambda: time.monotonic() - graph.last_target()[0] > 1.0, 20.0, nodes, "the target to settle")
    _t, target_msg = graph.last_target()
    target = conv.sphere_from_msg(target_msg)
    c = target.center
    say(f"target sphere: centre [{c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}] m, radius {target.radius:.3f} m "
        f"(frame '{target_msg.header.frame_id}', {graph.n_targets() - n_before} updates)")

    wait_note = "" if vi_cached or args.planner != "fov_prm" else (
        f" (first run: planner_node builds the VI-tree for {scene.name} and caches it in {_rel(cache_dir)})")
    tries = [(args.planner, int(args.seed) + k) for k in range(max(1, args.attempts))]
    if args.fallback and args.fallback != args.planner:
        tries.append((args.fallback, int(args.seed)))
    resp, status, failures = None, "", []
    for k, (planner, seed) in enumerate(tries):
        req = PlanToIlluminate.Request()
        req.target = target_msg
        req.planner = planner
        req.seed = seed
        req.time_limit = float(args.time_limit)
        req.min_visible_fraction = float(args.alpha)
        req.execute = True
        say(f"calling {SERVICE}: planner {planner}, seed {seed}, time limit {args.time_limit:g} s, execute"
            + (wait_note if k == 0 else ""))
        future = graph.client.call_async(req)
        wait_for(future.done, args.timeout, nodes, f"the answer of {SERVICE}", period=0.2)
        resp = future.result()
        try:
            status = Status(resp.result_code).name
        except ValueError:
            status = f"UNKNOWN({resp.result_code})"
        say(f"answer: {status} ({resp.result_code}) in {resp.planning_time:.2f} s: {resp.message}")
        if resp.result_code == Status.SUCCESS:
            break
        failures.append({"planner": planner, "seed": seed, "status": status, "message": resp.message})
        if resp.result_code not in RETRY_CODES or k + 1 >= len(tries):
            rec.stop()
            raise DemoError(f"planning failed: {status} ({resp.result_code}): {resp.message}", EXIT_PLAN_FAILED)
        nxt_planner, nxt_seed = tries[k + 1]
        say(f"  a sampling failure: asking again with {nxt_planner}, seed {nxt_seed}"
            + (" (the fallback planner)" if nxt_planner != planner else ""))
    points = len(resp.trajectory.points)

    sent = "executed: goal reached" in resp.message
    time.sleep(0.5)  # the controller's last /joint_states reach the recorder
    code = rec.stop()
    if code != 0:
        raise DemoError(f"vistamp-record exited with code {code}:\n{rec.tail()}")
    recorded = read_trajectory_bag(bag_out, [full_topic, states_topic])
    counts = {t: len(v) for t, v in recorded.items()}
    expected = 1 if sent else 0
    if counts.get(full_topic, 0) != expected or not recorded.get(states_topic):
        raise DemoError(f"expected {expected} plan message(s) and the controller's /joint_states; the bag holds "
                        f"{counts}")

    names = tuple(robot.joint_names)
    if sent:
        times, pos, _ = conv.trajectory_from_msg(recorded[full_topic][0], joint_names=names)
    else:  # the start already sees the target: a one-point trajectory, nothing executed
        times, pos, _ = conv.trajectory_from_msg(resp.trajectory, joint_names=names)
    last = recorded[states_topic][-1]
    index = {n: i for i, n in enumerate(last.name)}
    final = np.array([last.position[index[prefix + n]] for n in robot.arm_joint_names])
    final = np.concatenate([pos[-1][:robot.n_base], final])  # a fixed arm: no base joints
    apex, axis = flashlight_ray(robot, final)
    seen = reference_visible_fraction(apex, axis, fov, target, scene)
    if sent:
        say(f"executed: goal reached in {resp.execution_time:.2f} s, final beam lights {seen:.3f} of the target "
            f"(recomputed from the last recorded {states_topic}: {counts[states_topic]} recorded)")
    else:
        say(f"the start already sees the target: nothing executed; its beam lights {seen:.3f} of the target")

    png = out_dir / "plan.png"
    title = (f"vistamp-demo: {bag.name} -> {resp.planner} {status}: target r = {target.radius:.3f} m, "
             f"{seen:.0%} lit (alpha {alpha:g}, beam {np.rad2deg(2 * fov.half_angle):.0f} deg); "
             f"robot at start (pale) and goal")
    render_plan(scene, robot, pos[0], pos[-1], fov, target, png, title)
    summary = {
        "status": status, "result_code": int(resp.result_code), "message": resp.message, "bag": str(bag),
        "planner": resp.planner, "seed": seed, "failed_attempts": failures,
        "planning_time": float(resp.planning_time),
        "path_length": float(resp.path_length), "visible_fraction": float(resp.visible_fraction),
        "visible_fraction_recorded": float(seen), "alpha": alpha,
        "beam_aperture_deg": float(np.rad2deg(2 * fov.half_angle)), "beam_range": float(fov.range),
        "target": {"center": [float(x) for x in target.center], "radius": float(target.radius),
                   "frame_id": str(target_msg.header.frame_id)},
        "trajectory_points": points, "duration": float(times[-1]), "start": pos[0].tolist(), "goal": pos[-1].tolist(),
        "joint_names": list(names), "recorded": counts, "trajectory_bag": str(bag_out), "plan_png": str(png),
        "logs": str(log_dir), "domain_id": lease.domain_id,
    }
    if seen < alpha - 1e-9:
        raise DemoError(f"the robot's last recorded state lights only {seen:.3f} < alpha {alpha:g} of the target",
                        EXIT_PLAN_FAILED)
    return summary


def print_summary(s: dict, out_dir: Path) -> None:
    c = s["target"]["center"]
    print("")
    print(f"vistamp-demo: {s['status']}")
    print(f"  target            centre [{c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}] m, radius {s['target']['radius']:.3f} m "
          f"(from perception_node, bag {Path(s['bag']).name})")
    retried = ""
    if s["failed_attempts"]:
        retried = ", after failed attempts: " + "; ".join(f"{f['planner']} seed {f['seed']} {f['status']}"
                                                          for f in s["failed_attempts"])
    print(f"  planner           {s['planner']} (seed {s['seed']}{retried}): {s['status']} ({s['result_code']}), "
          f"planning time {s['planning_time']:.2f} s, path length {s['path_length']:.3f}")
    print(f"  visible fraction  {s['visible_fraction']:.3f} (alpha {s['alpha']:g}, beam {s['beam_aperture_deg']:.0f} "
          f"deg); recomputed from the last recorded state: {s['visible_fraction_recorded']:.3f}")
    print(f"  trajectory        {s['trajectory_points']} points over {s['duration']:.2f} s; recorded "
          + ", ".join(f"{n} on {t}" for t, n in s["recorded"].items()))
    print(f"  files             {_rel(Path(s['plan_png']))}, {_rel(Path(s['trajectory_bag']))}, "
          f"{_rel(out_dir / 'summary.json')}, logs in {_rel(Path(s['logs']))}")
    print(f"summary: status={s['status']} planner={s['planner']} planning_time={s['planning_time']:.3f} "
          f"path_length={s['path_length']:.4f} visible_fraction={s['visible_fraction']:.4f} "
          f"points={s['trajectory_points']}", flush=True)


def main(argv=None) -> int:
    root = checkout_root()
    ap = argparse.ArgumentParser(prog="vistamp-demo", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bag", default="table_s1", help="bag directory, or a bundled bag name (default table_s1)")
    ap.add_argument("--planner", default="fov_prm", help="fov_prm (default), fov_rrt, prm, rrt, vir")
    ap.add_argument("--seed", type=int, default=2, help="planner seed (default 2)")
    ap.add_argument("--attempts", type=int, default=3,
                    help="on a sampling failure (timeout, verification) ask again with seed+1, up to this many "
                         "requests in all (default 3; 1 = no retry)")
    ap.add_argument("--fallback", default="fov_rrt",
                    help="planner asked once (seed --seed) when every attempt of --planner failed by sampling "
                         "(default fov_rrt; '' = none)")
    ap.add_argument("--time-limit", type=float, default=30.0, help="planning budget in s (default 30)")
    ap.add_argument("--alpha", type=float, default=0.0, help="min visible fraction (0 = the params file's)")
    ap.add_argument("--aperture", type=float, default=DEFAULT_APERTURE_DEG,
                    help=f"full beam aperture in degrees (default {DEFAULT_APERTURE_DEG:g}; 0 = the robot model's)")
    ap.add_argument("--params", default="ur5_cell", help="planner params file or config name (default ur5_cell)")
    ap.add_argument("-P", "--planner-param", action="append", default=[], metavar="NAME:=VALUE",
                    help="override one planner_node parameter")
    ap.add_argument("-Q", "--perception-param", action="append", default=[], metavar="NAME:=VALUE",
                    help="override one perception_node parameter")
    ap.add_argument("--rate", type=float, default=1.0, help="replay rate (default 1)")
    ap.add_argument("--out", default=str(root / "out" / "demo"), help="output directory (default out/demo)")
    ap.add_argument("--ros-home", default=str(root / "out" / "ros_home"),
                    help="ROS_HOME of the nodes: logs and the planner's caches (default out/ros_home)")
    ap.add_argument("--startup-timeout", type=float, default=90.0, help="s to wait for each process to come up")
    ap.add_argument("--timeout", type=float, default=600.0, help="s to wait for the replay and for the plan")
    ap.add_argument("--quiet", action="store_true", help="only the summary")
    args = ap.parse_args(argv)
    if not (args.rate > 0 and args.time_limit >= 0 and 0 <= args.alpha <= 1 and 0 <= args.aperture < 180):
        ap.error("--rate must be > 0, --time-limit >= 0, --alpha in [0, 1], --aperture in [0, 180)")

    out_dir = Path(args.out).expanduser().resolve()
    ros_home = Path(args.ros_home).expanduser().resolve()
    log_dir = out_dir / "logs"
    bag_out = out_dir / "trajectory_bag"
    if bag_out.exists():
        if not (bag_out / "metadata.yaml").is_file() and any(bag_out.iterdir()):
            print(f"vistamp-demo: {bag_out} exists and is not a bag: not removing it", file=sys.stderr)
            return EXIT_USAGE
        shutil.rmtree(bag_out)
    for d in (out_dir, log_dir, ros_home):
        d.mkdir(parents=True, exist_ok=True)
    for stale in (out_dir / "plan.png", out_dir / "summary.json"):
        stale.unlink(missing_ok=True)

    def _on_term(signum, _frame):
        raise Interrupted(signal.Signals(signum).name)

    previous = {s: signal.signal(s, _on_term) for s in (signal.SIGINT, signal.SIGTERM)}
    children: dict[str, Child] = {}
    extras: list = []  # DomainLease, Graph: released in the finally block
    code = 0
    try:
        summary = run(args, out_dir, ros_home, log_dir, children, extras)
        (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    except Interrupted as exc:
        print(f"\nvistamp-demo: interrupted ({exc}); stopping the nodes", file=sys.stderr)
        code = EXIT_INTERRUPTED
    except DemoError as exc:
        print(f"vistamp-demo: FAILED: {exc}", file=sys.stderr)
        code = exc.code
    except Exception as exc:  # noqa: BLE001 - one clear line, the traceback after it
        import traceback

        traceback.print_exc()
        print(f"vistamp-demo: FAILED: {type(exc).__name__}: {exc}", file=sys.stderr)
        code = EXIT_INFRA
    finally:
        # from here on a second Ctrl-C must not abandon the children: ignore it while they stop
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
        codes = {}
        for key in ("replay", "record", "perception", "planner", "controller"):
            child = children.get(key)
            if child is not None:
                codes[child.name] = child.stop(timeout=60.0 if key == "planner" else 15.0)
        for obj in reversed(extras):
            try:
                obj.close() if hasattr(obj, "close") else obj.release()
            except Exception:  # noqa: BLE001
                pass
        for s, handler in previous.items():
            signal.signal(s, handler)
    bad = {n: c for n, c in codes.items() if c != 0}
    if code == 0:
        print_summary(summary, out_dir)
        if bad:
            print(f"vistamp-demo: warning: processes exited uncleanly: {bad} (logs in {_rel(log_dir)})",
                  file=sys.stderr)
    elif codes:
        print(f"vistamp-demo: stopped {', '.join(codes)}; logs in {_rel(log_dir)}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
