"""Two-process round trip of the `plan_to_illuminate` service (vistamp_msgs/srv/PlanToIlluminate) over DDS on loopback.

    vistamp-selftest                 # spawn a test server process, call it, print the answers; exit 0 if all pass
    vistamp-selftest --serve         # only the test server (until Ctrl-C / SIGTERM / --lifetime seconds)

The server does NOT plan: it checks the request the way the real planner node does at its door (target, cloud,
joint state, planner name, alpha, time limit), answers with the matching result code and echoes the target it
would plan for as `planned_target` (for a cloud: a ball enclosing its finite points). It proves that the message
package, the conversions and the middleware work across processes; `vistamp-demo` (when installed) does the
real planning.

Discovery is kept on this machine: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, and a ROS_DOMAIN_ID leased for this run
(see `DomainLease`) so parallel runs do not answer each other.
"""

from __future__ import annotations

import argparse
import fcntl
import os
import random
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vistamp_ros.planning.registry import DEFAULT_PLANNER, PLANNERS
from vistamp_ros.ros.dds import stay_on_machine

SERVICE_NAME = "plan_to_illuminate"
SERVICE_TYPE = "vistamp_msgs/srv/PlanToIlluminate"
DISCOVERY_TIMEOUT = 15.0  # s; Fast DDS sometimes needs ~3 s to announce a service across processes


# ---------------------------------------------------------------------------------------------------------------
# Environment: loopback-only discovery and a leased domain id (no rclpy needed here).

_LOCK_DIR = Path(tempfile.gettempdir()) / "vistamp_ros_domains"


class DomainLease:
    """An exclusive ROS_DOMAIN_ID in [lo, hi] for this process, held by a flock on a file in the temp dir.

    Fast DDS derives its ports from the domain id (0..101 are safe on Linux); two runs that lease from here never
    share a domain while both are alive. `prefer` is tried first. Release with `release()` (or at process exit).
    """

    def __init__(self, lo: int = 1, hi: int = 100, prefer: int | None = None, exclude: tuple[int, ...] = ()):
        _LOCK_DIR.mkdir(parents=True, exist_ok=True)
        ids = list(range(lo, hi + 1))
        random.Random(os.getpid() ^ time.monotonic_ns()).shuffle(ids)
        if prefer is not None and lo <= prefer <= hi:
            ids.remove(prefer)
            ids.insert(0, prefer)
        self.domain_id: int | None = None
        self._fd: int | None = None
        for d in ids:
            if d in exclude:
                continue
            fd = os.open(_LOCK_DIR / f"{d}.lock", os.O_CREAT | os.O_RDWR, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            self.domain_id, self._fd = d, fd
            return
        raise RuntimeError(f"all ROS domain ids {lo}..{hi} are leased by other processes ({_LOCK_DIR})")

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> "DomainLease":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def ros_env(domain_id: int, base: dict | None = None) -> dict:
    """A copy of `base` (default os.environ) for a ROS process: loopback discovery, `domain_id`, Fast DDS, and
    ROS_HOME (logs) defaulting to <cwd>/.ros_home."""
    env = dict(os.environ if base is None else base)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; would warn next to the new variable
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env.setdefault("ROS_HOME", str(Path.cwd() / ".ros_home"))
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _apply_ros_env_here() -> None:
    """Loopback discovery for this process too (read by rcl at init)."""
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    os.environ.setdefault("ROS_HOME", str(Path.cwd() / ".ros_home"))


# ---------------------------------------------------------------------------------------------------------------
# The server's answer (a pure function of the request).


def bounding_ball(points: np.ndarray) -> tuple[np.ndarray, float]:
    """A ball containing every point: centre of the bounding box, radius to the farthest point (not minimal)."""
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    return center, float(np.sqrt(((points - center) ** 2).sum(axis=1).max()))


def answer(request, response, planning_frame: str = "world"):
    """Fill `response` (PlanToIlluminate.Response) for `request` the way the planner node's input checks do."""
    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv

    t0 = time.perf_counter()
    planner = request.planner or DEFAULT_PLANNER
    response.planner = planner

    def done(status: Status, message: str):
        response.result_code = int(status)
        response.message = message
        response.planning_time = time.perf_counter() - t0
        return response

    if planner not in PLANNERS:
        return done(Status.UNKNOWN_PLANNER, f"unknown planner '{request.planner}' (known: {', '.join(PLANNERS)})")
    alpha = request.min_visible_fraction
    if not (np.isfinite(alpha) and 0.0 <= alpha <= 1.0):
        return done(Status.INVALID_ALPHA, f"min_visible_fraction must be in (0, 1] (0 = default), got {alpha}")
    if not (np.isfinite(request.time_limit) and request.time_limit >= 0.0):
        return done(Status.INVALID_TIME_LIMIT, f"time_limit must be >= 0 s (0 = default), got {request.time_limit}")

    if conv.cloud_given(request.target_cloud):
        frame = request.target_cloud.header.frame_id
        try:
            points = conv.points_from_cloud(request.target_cloud)
        except conv.CloudError as exc:
            return done(Status.INVALID_POINT_CLOUD, f"target_cloud: {exc}")
        if points.shape[0] == 0:
            return done(Status.INVALID_POINT_CLOUD, "target_cloud has no finite point")
        center, radius = bounding_ball(points)
        sphere, source = Sphere(center, radius), f"cloud of {points.shape[0]} points"
    else:
        frame = request.target.header.frame_id
        sphere, source = conv.sphere_from_msg(request.target), "target"
        if not (np.isfinite(sphere.center).all() and np.isfinite(sphere.radius) and sphere.radius > 0.0):
            return done(
                Status.INVALID_TARGET,
                f"target must have a finite centre and a radius > 0, got centre {sphere.center.tolist()} "
                f"radius {sphere.radius}",
            )
    if frame not in ("", planning_frame, "/" + planning_frame):
        return done(Status.FRAME_TRANSFORM_FAILURE, f"{source} is in frame '{frame}', the planner works in '{planning_frame}'")
    response.planned_target = conv.sphere_to_msg(sphere, frame_id=planning_frame)

    if request.start_state.name:
        names = list(request.start_state.name)
        try:
            q = conv.joint_state_to_config(request.start_state, names)
        except conv.JointStateError as exc:
            return done(Status.INVALID_JOINT_STATE, f"start_state: {exc}")
        response.goal_state = conv.config_to_joint_state(q, names)
        response.trajectory = conv.trajectory_to_msg([0.0], q[None, :], names)
    return done(
        Status.SUCCESS,
        f"selftest server: {source} accepted (centre {np.round(sphere.center, 4).tolist()}, radius "
        f"{sphere.radius:.4g}); no planning done",
    )


# ---------------------------------------------------------------------------------------------------------------
# Server process


def serve(lifetime: float = 0.0) -> int:
    """Serve `plan_to_illuminate` until SIGINT/SIGTERM, `lifetime` seconds (0 = forever) or the parent's death."""
    _apply_ros_env_here()
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from vistamp_msgs.srv import PlanToIlluminate

    parent = os.getppid()
    context = rclpy.Context()
    stay_on_machine()  # loopback-only sockets when discovery is LOCALHOST (ros/dds.py)
    rclpy.init(context=context)
    node = rclpy.create_node("vistamp_selftest_server", context=context)
    node.create_service(PlanToIlluminate, SERVICE_NAME, lambda req, resp: answer(req, resp))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    print(f"READY service /{SERVICE_NAME} domain {context.get_domain_id()} pid {os.getpid()}", flush=True)
    deadline = time.monotonic() + lifetime if lifetime > 0 else float("inf")
    try:
        while context.ok() and time.monotonic() < deadline and os.getppid() == parent:
            executor.spin_once(timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        if context.ok():
            context.try_shutdown()
    return 0


# ---------------------------------------------------------------------------------------------------------------
# Client side


class PlanClient:
    """A node of its own (own rclpy context) calling `plan_to_illuminate` synchronously."""

    def __init__(self, domain_id: int | None = None, name: str = "vistamp_selftest_client"):
        _apply_ros_env_here()
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from vistamp_msgs.srv import PlanToIlluminate

        self._rclpy = rclpy
        self.context = rclpy.Context()
        if domain_id is None:
            stay_on_machine()  # loopback-only sockets when discovery is LOCALHOST (ros/dds.py)
            rclpy.init(context=self.context)
        else:
            stay_on_machine()  # loopback-only sockets when discovery is LOCALHOST (ros/dds.py)
            rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.client = self.node.create_client(PlanToIlluminate, SERVICE_NAME)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def wait_for_service(self, timeout: float = DISCOVERY_TIMEOUT) -> bool:
        return self.client.wait_for_service(timeout_sec=timeout)

    def call(self, request, timeout: float = 30.0):
        """The response, or raises TimeoutError."""
        future = self.client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            self.client.remove_pending_request(future)
            raise TimeoutError(f"no answer from /{SERVICE_NAME} within {timeout} s")
        return future.result()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()

    def __enter__(self) -> "PlanClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class ServerProcess:
    """`python -m vistamp_ros.ros.selftest --serve` in a child process; always stop it with `stop()`."""

    proc: subprocess.Popen
    log_path: Path

    @classmethod
    def start(cls, env: dict, lifetime: float = 300.0, log_dir: str | None = None) -> "ServerProcess":
        fd, log = tempfile.mkstemp(prefix="vistamp_selftest_server_", suffix=".log", dir=log_dir)
        with os.fdopen(fd, "w") as out:
            proc = subprocess.Popen(
                [sys.executable, "-m", "vistamp_ros.ros.selftest", "--serve", "--lifetime", str(lifetime)],
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=subprocess.STDOUT,
            )
        return cls(proc, Path(log))

    def output(self) -> str:
        try:
            return self.log_path.read_text(errors="replace")
        except OSError:
            return ""

    def stop(self, timeout: float = 10.0) -> int | None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=timeout)
        return self.proc.returncode

    def cleanup(self) -> None:
        self.stop()
        try:
            self.log_path.unlink()
        except OSError:
            pass


def example_requests():
    """(label, request, expected Status) triples exercised by the self-test."""
    from sensor_msgs.msg import JointState
    from vistamp_msgs.srv import PlanToIlluminate

    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros import conversions as conv

    out = []
    req = PlanToIlluminate.Request(planner="fov_prm", seed=7)
    req.target = conv.sphere_to_msg(Sphere([1.0, 0.5, 0.6], 0.1), frame_id="world")
    out.append(("sphere target", req, Status.SUCCESS))

    req = PlanToIlluminate.Request()
    req.target = conv.sphere_to_msg(Sphere([1.0, 0.5, 0.6], 0.0), frame_id="world")
    out.append(("radius 0", req, Status.INVALID_TARGET))

    rng = np.random.default_rng(0)
    pts = np.array([0.8, -0.2, 0.9]) + 0.05 * rng.standard_normal((2000, 3))
    req = PlanToIlluminate.Request(planner="fov_rrt")
    req.target_cloud = conv.cloud_from_points(pts, frame_id="world", dtype=np.float64)
    out.append(("2000-point float64 cloud", req, Status.SUCCESS))

    req = PlanToIlluminate.Request(planner="rrt")
    req.target = conv.sphere_to_msg(Sphere([1.0, 0.5, 0.6], 0.1), frame_id="world")
    req.start_state = JointState(name=["wrist_1_joint", "shoulder_pan_joint"], position=[0.3, float("nan")])
    out.append(("start state with NaN", req, Status.INVALID_JOINT_STATE))

    req = PlanToIlluminate.Request(planner="astar")
    req.target = conv.sphere_to_msg(Sphere([1.0, 0.5, 0.6], 0.1), frame_id="world")
    out.append(("unknown planner", req, Status.UNKNOWN_PLANNER))
    return out


def run_selftest(discovery_timeout: float = DISCOVERY_TIMEOUT) -> int:
    """Spawn the server, call it with `example_requests()`, print each answer; 0 if every code is as expected."""
    from vistamp_ros.planning.status import Status

    _apply_ros_env_here()
    lease = DomainLease()
    env = ros_env(lease.domain_id)
    server = ServerProcess.start(env)
    failures = 0
    t_start = time.monotonic()
    try:
        with PlanClient(domain_id=lease.domain_id) as client:
            print(f"vistamp-selftest: server pid {server.proc.pid}, ROS_DOMAIN_ID {lease.domain_id}, loopback only")
            if not client.wait_for_service(discovery_timeout):
                print(f"FAIL: /{SERVICE_NAME} did not appear within {discovery_timeout} s", file=sys.stderr)
                print(server.output(), file=sys.stderr)
                return 1
            print(f"service /{SERVICE_NAME} found after {time.monotonic() - t_start:.2f} s")
            for label, request, expected in example_requests():
                t = time.monotonic()
                resp = client.call(request)
                ok = resp.result_code == int(expected)
                failures += not ok
                got = Status(resp.result_code).name if resp.result_code in Status._value2member_map_ else resp.result_code
                print(f"  [{'ok' if ok else 'FAIL'}] {label:28s} -> {got} ({(time.monotonic() - t) * 1e3:.0f} ms): "
                      f"{resp.message}")
    finally:
        server.stop()
        if failures:
            print(server.output(), file=sys.stderr)
        server.cleanup()
        lease.release()
    print(f"vistamp-selftest: {'PASSED' if not failures else f'{failures} FAILED'}")
    return 1 if failures else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="vistamp-selftest", description=__doc__.split("\n\n")[0])
    parser.add_argument("--serve", action="store_true", help="only run the test server")
    parser.add_argument("--lifetime", type=float, default=0.0, help="server: exit after this many seconds (0 = never)")
    parser.add_argument("--timeout", type=float, default=DISCOVERY_TIMEOUT, help="client: service discovery timeout [s]")
    args = parser.parse_args(argv)
    if args.serve:
        return serve(args.lifetime)
    return run_selftest(args.timeout)


if __name__ == "__main__":
    sys.exit(main())
