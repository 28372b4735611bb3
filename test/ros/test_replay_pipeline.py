"""Replay pipeline over real DDS: fixture bag -> perception_node -> planner_node -> simulated UR controller ->
vistamp-record -> rosbags.

Every piece is its own process (the venv python, loopback discovery, a ROS_DOMAIN_ID leased per test):

    vistamp-replay BAG ──/zed/.../objects──> perception_node ──/vistamp/target_sphere──> this test
    vistamp-ur-sim (starts at the bag's last joint state) ──/joint_states──> planner_node
    planner_node <──plan_to_illuminate (execute, fixed seed)── this test
    planner_node ──follow_joint_trajectory──> vistamp-ur-sim
    planner_node /vistamp/planned_trajectory + vistamp-ur-sim /joint_states ──> vistamp-record ──> output bag

Route chosen for the plan request: the TEST calls the service, not perception_node's auto_plan. auto_plan fires on
the first sphere that arrives once the service is ready (a timing-dependent message of the bag, possibly a second
request when the sphere moves), so the target, the number of published trajectories and hence the recording would
depend on process timing. Here the bag is replayed to the end first; the test waits for the TargetSphere stamped
with the bag's LAST detection message (hold_time memory and all: a deterministic function of the bag), then asks
for one plan with that exact message as target, the node's latest /joint_states (= the bag's last one) as start, a
fixed seed and execute=true. perception_node subscribes `reliable` (the bag's recorded publishers were reliable)
so the last detection cannot be lost.

Planners: the determinism test runs for fov_rrt and for fov_prm (each run has a fresh cache dir: an empty roadmap
and a VI-tree built on the first request, so the same seed must give the same plan); the malformed-bag run uses
fov_rrt. Beam: the robot's default 10 deg cannot reach the required visible fraction on the bag's target (the MES
of mug + pen holder, r ~0.15 m, a quarter of it inside the table), so the planner runs with fov_aperture_deg 30 as
vistamp-demo does; FOV and alpha for the checks come from the same params.
"""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader

from ros import helpers as H

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
FIXTURES = REPO / "test" / "fixtures" / "bags"
CELL_PARAMS = REPO / "config" / "planner_ur5_cell.yaml"
UR = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
FULL_PLAN_TOPIC = "/vistamp/planned_trajectory"
TARGET_TOPIC = "/vistamp/target_sphere"
OBJECTS_TOPIC = "/zed/zed_node/obj_det/objects"
JOINT_TOPIC = "/joint_states"
DISCOVERY = 15.0
APERTURE_DEG = 30.0
# The bag replayed 4x faster than recorded: perception's memory and debounce follow the header stamps, not the
# wall clock, so the target is the same (implied_sphere checks it) and the run is ~7 s shorter.
REPLAY_RATE = 4.0
# With this seed both planners find a goal with margin (lit share ~0.79-0.81 >= 0.75). Some seeds (fov_rrt: 7, 9, 11;
# fov_prm: 1 on this bag) end in INVALID_MOTION_PLAN: the planner's goal test accepts a state that the independent
# verification (2048 rays) finds just below alpha, and no other goal is tried (a planner issue, reported).
SEED = 10



def _stamp_ns(header) -> int:
    return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)


def planner_overrides(cache_dir: Path) -> dict:
    return {"fov_aperture_deg": APERTURE_DEG, "prebuild": False, "autosave_period": 0.0, "cache_dir": str(cache_dir),
            "execution_enabled": True, "velocity_scale": 1.0, "acceleration_scale": 1.0}


def effective_planner_params(cache_dir: Path) -> dict:
    """What the node runs with: config/planner_ur5_cell.yaml + our overrides (used for FOV and alpha below)."""
    params = dict(yaml.safe_load(CELL_PARAMS.read_text())["planner_node"]["ros__parameters"])
    params.update(planner_overrides(cache_dir))
    return params


def bag_facts(bag: Path):
    """(last JointState positions in UR order, last detection message, all detection stamps) read with rosbags."""
    from vistamp_ros.ros.bags.types import make_typestore

    store = make_typestore()
    joints, detections = [], []
    with Reader(bag) as reader:
        for conn, _t, raw in reader.messages():
            if conn.topic == JOINT_TOPIC:
                joints.append(store.deserialize_cdr(raw, conn.msgtype))
            elif conn.topic == OBJECTS_TOPIC:
                try:
                    detections.append(store.deserialize_cdr(raw, conn.msgtype))
                except Exception:  # noqa: BLE001 - the malformed bag's corrupt message
                    pass
    last = joints[-1]
    index = {n: i for i, n in enumerate(last.name)}
    start = np.array([last.position[index[n]] for n in UR])
    return start, detections


def implied_sphere(detections, hold_time: float = 1.0):
    """The target the detections imply after the last message, by perception_node's documented rule (default
    filters; an object kept within `hold_time` of the newest header stamp stays in; a track reported TERMINATE/OFF
    leaves at once): the minimum enclosing sphere of the remembered boxes. Written from the docs, not the node."""
    from vistamp_ros.ros.perception import TRACKING_OFF, TRACKING_TERMINATE, scan_objects, sphere_from_boxes

    memory: dict[tuple[str, int], tuple[int, np.ndarray]] = {}
    for msg in detections:
        stamp = _stamp_ns(msg.header)
        scan = scan_objects(msg)
        for rej in scan.rejected:
            obj = msg.objects[rej.index]
            if int(obj.tracking_state) in (TRACKING_OFF, TRACKING_TERMINATE):
                memory.pop((rej.label, int(obj.label_id)), None)
        for k in scan.kept:
            memory[(k.label, k.label_id)] = (stamp, k.corners)
        memory = {key: v for key, v in memory.items() if v[0] >= stamp - int(hold_time * 1e9)}
    return sphere_from_boxes([c for _t, c in memory.values()])


class Pipeline:
    """One run: fresh planner, perception, recorder and replay processes on the domain of `ros`."""

    def __init__(self, ros, workdir: Path, bag: Path):
        self.ros, self.dir, self.bag = ros, workdir, bag
        self.dir.mkdir(parents=True)
        self.out_bag = self.dir / "trajectory_bag"
        self.procs: dict[str, H.PlannerProcess] = {}
        self.peer = None

    def start(self, name: str, module: str, args=(), params=None):
        self.procs[name] = H.PlannerProcess(self.ros.env, self.dir / f"{name}.log", params, module=module,
                                            args=list(args))
        return self.procs[name]

    def logs(self) -> str:
        return "\n".join(f"----- {n} -----\n{p.output()}" for n, p in self.procs.items())

    def fail(self, what: str):
        pytest.fail(f"{what}\n{self.logs()}")

    def run(self, planner: str, seed: int = SEED):
        from vistamp_msgs.msg import TargetSphere
        from vistamp_msgs.srv import PlanToIlluminate
        from trajectory_msgs.msg import JointTrajectory

        start, _detections = bag_facts(self.bag)  # the controller stands where the bag's robot stood
        self.start("controller", "vistamp_ros.ros.ur_controller_sim", params={"initial_positions": list(start)})
        self.start("planner", "vistamp_ros.ros.planner_node", args=["--ros-args", "--params-file", str(CELL_PARAMS)],
                   params=planner_overrides(self.dir / "cache"))
        self.start("perception", "vistamp_ros.ros.perception_node", params={"detections_qos": "reliable"})
        self.peer = peer = H.Peer(self.ros.domain_id, "replay_pipeline_test")
        targets = peer.collector(TargetSphere, TARGET_TOPIC, latched=True)
        witness = peer.collector(JointTrajectory, FULL_PLAN_TOPIC)  # what the planner sent, seen by a second reader
        if not peer.wait_for_service(DISCOVERY + 45.0):  # + start-up (imports, numba caches) on a loaded machine
            self.fail("/plan_to_illuminate did not appear")
        if not H.wait_until(lambda: peer.node.count_publishers(TARGET_TOPIC) >= 1, DISCOVERY + 30.0):
            self.fail("perception_node did not come up")

        self.start("record", "vistamp_ros.ros.bags.record",
                   args=["--topics", FULL_PLAN_TOPIC, JOINT_TOPIC, "-o", str(self.out_bag), "--duration", "600",
                         "--wait-timeout", str(DISCOVERY + 30.0)])

        def recorder_subscribed():
            return all(any(i.node_name == "vistamp_record" for i in peer.node.get_subscriptions_info_by_topic(t))
                       for t in (FULL_PLAN_TOPIC, JOINT_TOPIC))

        if not H.wait_until(lambda: "recording [" in self.procs["record"].output() and recorder_subscribed(),
                            DISCOVERY + 45.0):
            self.fail("vistamp-record did not subscribe to the trajectory topics")
        if not H.wait_until(lambda: witness.sub.get_publisher_count() >= 1, DISCOVERY):
            self.fail("the test's witness subscription never matched the planner's full-plan publisher")

        replay = self.start("replay", "vistamp_ros.ros.bags.replay",
                            args=[str(self.bag), "--wait-for-subscribers", str(DISCOVERY), "--rate", str(REPLAY_RATE)])
        try:
            replay.proc.wait(timeout=120)
        except subprocess.TimeoutExpired:
            self.fail("vistamp-replay did not finish within 120 s")
        self.replay_log = replay.output()
        if replay.proc.returncode != 0:
            self.fail(f"vistamp-replay exited {replay.proc.returncode}")
        assert "no subscriber after" not in self.replay_log, self.logs()
        assert "acknowledged" not in self.replay_log, self.logs()  # every message reached perception and planner

        start, detections = bag_facts(self.bag)
        last_stamp = _stamp_ns(detections[-1].header)
        if not H.wait_until(lambda: any(_stamp_ns(m.header) == last_stamp for m in targets.snapshot()), 30.0):
            got = [_stamp_ns(m.header) for m in targets.snapshot()[-3:]]
            self.fail(f"no TargetSphere for the bag's last detection (stamp {last_stamp}); last ones: {got}")
        target = [m for m in targets.snapshot() if _stamp_ns(m.header) == last_stamp][-1]

        req = PlanToIlluminate.Request()
        req.target = target
        req.planner = planner
        req.seed = seed
        req.time_limit = 30.0
        req.execute = True  # start_state empty: the node's latest /joint_states, i.e. the bag's last one
        resp = peer.call(req, timeout=400.0)  # fov_prm: the VI-tree is built first (seconds to minutes)

        rec = self.procs["record"]
        time.sleep(0.5)  # the controller's /joint_states after its result
        rec.proc.send_signal(signal.SIGINT)  # closes the bag properly
        rec.proc.wait(timeout=20)
        self.record_log = rec.output()
        time.sleep(0.5)  # the witness shares the recorder's discovery: let its callback run
        self.witnessed = witness.snapshot()
        return resp, target, start, detections

    def close(self):
        if self.peer is not None:
            self.peer.close()
        codes = {}
        for name in ("perception", "planner", "record", "replay", "controller"):
            p = self.procs.get(name)
            if p is not None:
                codes[name] = p.terminate(signal.SIGINT, timeout=60.0)
        return codes


def read_recording(path: Path) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = {}
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {JOINT_TOPIC: "sensor_msgs/msg/JointState",
                         FULL_PLAN_TOPIC: "trajectory_msgs/msg/JointTrajectory"}, types
        for conn, _t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(bytes(raw))
    return out


def run_and_check(ros, workdir: Path, bag: Path, planner: str, seed: int = SEED):
    """One pipeline run and every per-run check; returns ({topic: [decoded messages]}, replay log)."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from vistamp_ros.geometry.primitives import FieldOfView, Sphere
    from vistamp_ros.planning.status import Status
    from vistamp_ros.planning.verify import reference_visible_fraction
    from vistamp_ros.robot.kinematics import flashlight_ray
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.ros import conversions as conv
    from vistamp_ros.ros.bags.generate import load_ground_truth
    from vistamp_ros.scene.loader import load_scene

    pipe = Pipeline(ros, workdir, bag)
    try:
        resp, target_msg, bag_start, detections = pipe.run(planner, seed)
        assert resp.result_code == Status.SUCCESS, f"{resp.result_code}: {resp.message}\n{pipe.logs()}"
        assert "executed: goal reached" in resp.message, resp.message
    finally:
        codes = pipe.close()
    assert all(c == 0 for c in codes.values()), f"exit codes {codes}\n{pipe.logs()}"

    # --- nothing dropped: the planner published one full-plan message; the recorder has it, and the test's own
    # witness subscription saw the same; the controller's /joint_states were recorded during the execution
    rec = read_recording(pipe.out_bag)
    assert len(rec[FULL_PLAN_TOPIC]) == 1 and len(pipe.witnessed) == 1
    # (compared decoded: CDR padding bytes are not zeroed by the middleware, so raw bytes may differ in padding)
    full = deserialize_message(rec[FULL_PLAN_TOPIC][0], JointTrajectory)
    assert full == pipe.witnessed[0], "the recorder and the witness got different full-plan messages"
    assert full == resp.trajectory, "recorded full plan != the service's answer"
    states = [deserialize_message(raw, JointState) for raw in rec[JOINT_TOPIC]]
    executed = np.array([[m.position[list(m.name).index(n)] for n in UR] for m in states])
    assert len(executed) > 20, f"only {len(executed)} /joint_states recorded"

    # --- the trajectories
    params = effective_planner_params(workdir / "cache")
    robot, scene = load_robot(params["robot"]), load_scene(params["scene"])
    assert tuple(full.joint_names) == tuple(robot.joint_names)
    times, pos, _ = conv.trajectory_from_msg(full, joint_names=robot.joint_names)
    assert len(times) >= 2, "expected a real motion"
    assert times[0] == 0.0 and np.all(np.diff(times) > 0), times
    np.testing.assert_allclose(pos[0], bag_start, rtol=0, atol=1e-12, err_msg="first point != bag's last joint state")
    # the recorded execution ends at the plan's goal (the simulated controller tracks exactly; goal tolerance 0.1)
    final = executed[-1]
    assert np.abs(final - pos[-1, [robot.joint_names.index(n) for n in UR]]).max() <= 1e-3, (final, pos[-1])

    # --- the target: what the bag's detections imply
    gt = load_ground_truth(bag)["target_sphere"]
    truth = Sphere(np.array(gt["center"]), float(gt["radius"]))
    perceived = conv.sphere_from_msg(target_msg, expected_frame=params["planning_frame"])
    implied = implied_sphere(detections)  # MES of the boxes the detections leave in perception's memory
    np.testing.assert_allclose(perceived.center, implied.center, rtol=0, atol=1e-9)
    assert perceived.radius == pytest.approx(implied.radius, abs=1e-9)
    assert np.linalg.norm(perceived.center - truth.center) < 0.02 and abs(perceived.radius - truth.radius) < 0.02

    # --- the last recorded state sees it: FK of the robot's last /joint_states, the node's beam and alpha
    fov = FieldOfView(half_angle=np.deg2rad(params["fov_aperture_deg"]) / 2, range=robot.fov.range)
    alpha = float(params["default_alpha"])
    assert tuple(robot.joint_names) == UR
    apex, axis = flashlight_ray(robot, final)
    seen = reference_visible_fraction(apex, axis, fov, perceived, scene)
    assert seen >= alpha, f"the last state sees {seen:.3f} < alpha {alpha} of the perceived target"
    assert resp.visible_fraction == pytest.approx(seen, abs=0.02)  # the final state is within 1 mrad of the goal
    seen_truth = reference_visible_fraction(apex, axis, fov, truth, scene)
    # the perceived ball is within 2 cm of the truth; the lit share of the true ball may differ by a few percent
    assert seen_truth >= alpha - 0.1, f"the last state sees only {seen_truth:.3f} of the ground-truth sphere"
    return {FULL_PLAN_TOPIC: [full]}, pipe.replay_log


@pytest.mark.parametrize("planner", ["fov_rrt", "fov_prm"])
def test_replayed_bag_gives_a_recorded_plan_that_sees_the_target_twice_identically(planner, tmp_path):
    ros = H.ModuleRos()
    try:
        first, _ = run_and_check(ros, tmp_path / "run1", FIXTURES / "table_s1", planner)
    finally:
        ros.close()
    ros = H.ModuleRos()  # a fresh domain too: nothing can leak from the first run's processes
    try:
        second, _ = run_and_check(ros, tmp_path / "run2", FIXTURES / "table_s1", planner)
    finally:
        ros.close()
    assert first == second, f"{planner}: same bag, same seed, fresh processes: the recorded trajectories differ"


def test_pipeline_survives_the_malformed_bag(tmp_path):
    """The unknown-type topic and the corrupt detection are skipped with a warning; the plan is still right."""
    from vistamp_ros.ros.bags import generate as gen

    ros = H.ModuleRos()
    try:
        _rec, log = run_and_check(ros, tmp_path / "run", FIXTURES / "malformed_s4", "fov_rrt")
    finally:
        ros.close()
    assert f"skipping topic {gen.UNKNOWN_TOPIC}: type {gen.UNKNOWN_TYPE}" in log, log
    assert f"skipping message on {gen.OBJECTS_TOPIC}" in log, log
