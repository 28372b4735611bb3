"""`vistamp-demo` end to end, as `make demo` runs it: a subprocess with a fresh ROS_HOME (so the planner builds the
ur5_cell VI-tree, ~1.5 min on 2 cores), then a second run on the same ROS_HOME that must load it from the cache.
Checks the exit code, the summary line against summary.json, the PNG (robot, cone and target actually drawn), the
output bag (read back with rosbags) and that no process of the run is left behind."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
BAG = REPO / "test" / "fixtures" / "bags" / "table_s1"
UR = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
JOINT_STATES = "/joint_states"
FULL_PLAN_TOPIC = "/vistamp/planned_trajectory"


def demo_command() -> list[str]:
    script = Path(sys.executable).parent / "vistamp-demo"
    if not script.exists():
        pytest.fail(f"{script} is not installed: run `{sys.executable} -m pip install -e . --no-deps`")
    return [str(script)]


def run_demo(out: Path, ros_home: Path, timeout: float = 540.0) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)  # the demo leases its own
    return subprocess.run([*demo_command(), "--out", str(out), "--ros-home", str(ros_home)], cwd=REPO, env=env,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout)


def leftover_processes(ros_home: Path) -> list[str]:
    """Processes of this user still running with the run's ROS_HOME in their environment."""
    needle = f"ROS_HOME={ros_home}".encode()
    left = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            if needle in (d / "environ").read_bytes().split(b"\0"):
                left.append((d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace"))
        except OSError:
            continue
    return left


def parse_summary_line(stdout: str) -> dict:
    lines = [ln for ln in stdout.splitlines() if ln.startswith("summary: ")]
    assert len(lines) == 1, stdout
    return dict(kv.split("=", 1) for kv in lines[0][len("summary: "):].split())


def check_png(path: Path) -> None:
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    im = mpimg.imread(path)[..., :3]
    assert im.shape[0] >= 400 and im.shape[1] >= 800, im.shape
    half = im.shape[1] // 2
    red = (im[..., 0] > 0.7) & (im[..., 1] < 0.3) & (im[..., 2] < 0.3)  # target (0.85, 0.1, 0.1)
    blue = np.all(np.abs(im - np.array([0.2, 0.4, 0.75])) < 0.12, axis=-1)  # robot links
    yellow = (im[..., 0] > 0.9) & (im[..., 1] > 0.8) & (im[..., 2] < 0.75)  # the cone (translucent)
    # the bare cell renders <= ~50 such pixels in the 3D panel and <= ~500 (legend, region outlines) in the plan
    assert red[:, :half].sum() > 500 and red[:, half:].sum() > 1500, "target not drawn"
    assert blue[:, :half].sum() > 1000 and blue[:, half:].sum() > 1000, "robot not drawn"
    assert yellow[:, :half].sum() > 500 and yellow[:, half:].sum() > 500, "cone not drawn"


def check_bag(bag: Path, summary: dict) -> None:
    """The plan and the simulated controller's /joint_states: the execution ends at the plan's goal."""
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from vistamp_ros.ros import conversions as conv
    from vistamp_ros.ros.bags.generate import load_ground_truth

    msgs: dict[str, list] = {}
    types = {FULL_PLAN_TOPIC: JointTrajectory, JOINT_STATES: JointState}
    with Reader(bag) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == {
            JOINT_STATES: "sensor_msgs/msg/JointState", FULL_PLAN_TOPIC: "trajectory_msgs/msg/JointTrajectory"}
        for conn, _t, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append(deserialize_message(bytes(raw), types[conn.topic]))
    assert len(msgs[FULL_PLAN_TOPIC]) == 1 and len(msgs[JOINT_STATES]) > 20
    times, pos, _ = conv.trajectory_from_msg(msgs[FULL_PLAN_TOPIC][0], joint_names=UR)
    assert len(times) == summary["trajectory_points"] >= 2
    assert times[0] == 0.0 and np.all(np.diff(times) > 0)
    home = np.array(load_ground_truth(BAG)["start_state"]["position"])
    assert np.max(np.abs(pos[0] - home)) < 1e-3, "the start is not the bag's joint state"  # the bag adds ~1e-4 noise
    np.testing.assert_allclose(pos[0], summary["start"], atol=1e-12)
    np.testing.assert_allclose(pos[-1], summary["goal"], atol=1e-12)
    final = conv.joint_state_to_config(msgs[JOINT_STATES][-1], UR)
    assert np.abs(final - pos[-1]).max() <= 1e-3, "the recorded execution does not end at the goal"


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.timeout(900)  # two runs; the first builds the VI-tree (~1.5 min here, more on a loaded machine)
def test_vistamp_demo_end_to_end_then_from_the_cache(tmp_path):
    import json

    ros_home = tmp_path / "ros_home"
    out = tmp_path / "demo"
    r = run_demo(out, ros_home)
    report = f"exit {r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    assert r.returncode == 0, report
    assert "vistamp-demo: SUCCESS" in r.stdout, report
    line = parse_summary_line(r.stdout)
    summary = json.loads((out / "summary.json").read_text())
    assert line["status"] == summary["status"] == "SUCCESS"
    assert line["planner"] == summary["planner"] == "fov_prm"  # the default planner, no fallback to fov_rrt
    assert int(line["points"]) == summary["trajectory_points"]
    assert float(line["visible_fraction"]) == pytest.approx(summary["visible_fraction"], abs=1e-4)
    assert summary["visible_fraction"] >= summary["alpha"] == 0.75
    # recomputed from the robot's last recorded state (within 1 mrad of the goal)
    assert summary["visible_fraction_recorded"] >= 0.75
    assert summary["visible_fraction_recorded"] == pytest.approx(summary["visible_fraction"], abs=0.02)
    assert summary["recorded"][FULL_PLAN_TOPIC] == 1 and summary["recorded"][JOINT_STATES] > 20
    assert re.search(r"executed: goal reached in \d+\.\d+ s, final beam lights 0\.\d+ of the target", r.stdout), report
    for text in ("target ", "radius", "planning time", "path length", "visible fraction", "points", "plan.png",
                 "trajectory_bag"):
        assert text in r.stdout, f"{text!r} missing from the summary\n{report}"
    check_png(out / "plan.png")
    check_bag(out / "trajectory_bag", summary)
    assert not leftover_processes(ros_home), leftover_processes(ros_home)
    planner_log = (out / "logs" / "planner_node.log").read_text()
    assert "built VI-tree" in planner_log and "planner_node stopped" in planner_log, planner_log
    assert (ros_home / "vistamp" / "ur5_cell-ur5_fixed" / "vi_tree.npz").is_file()

    # second run, same ROS_HOME: the VI-tree (and the roadmap) come from the cache
    out2 = tmp_path / "demo2"
    r2 = run_demo(out2, ros_home, timeout=300.0)
    assert r2.returncode == 0, f"exit {r2.returncode}\nstdout:\n{r2.stdout}\nstderr:\n{r2.stderr}"
    assert parse_summary_line(r2.stdout)["status"] == "SUCCESS"
    planner_log2 = (out2 / "logs" / "planner_node.log").read_text()
    assert re.search(r"loaded VI-tree from .*vi_tree\.npz", planner_log2), planner_log2
    assert "built VI-tree" not in planner_log2
    check_png(out2 / "plan.png")
    assert not leftover_processes(ros_home), leftover_processes(ros_home)


def test_vistamp_demo_bad_arguments_exit_2(tmp_path):
    r = subprocess.run([*demo_command(), "--bag", "no_such_bag", "--out", str(tmp_path / "o"),
                        "--ros-home", str(tmp_path / "h")], cwd=REPO, stdin=subprocess.DEVNULL,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "bag 'no_such_bag' not found" in r.stderr and "table_s1" in r.stderr
