"""vistamp-bringup: planner_node + perception_node in one process, parameters from config/planner_ur5_cell.yaml with
command-line overrides; the launch file compiles, and where ROS 2 launch is installed it starts a planner."""

from __future__ import annotations

import importlib
import py_compile
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ros import helpers as H

REPO = Path(__file__).resolve().parents[2]


HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


@pytest.mark.ros
def test_bringup_runs_both_nodes_in_one_process(tmp_path):
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    from vistamp_ros.planning.roadmap import Roadmap

    # a stale roadmap (built for another scene: its key does not match) must be logged and replaced
    stale = Roadmap(6, np.ones(6), key="built-for-another-scene")
    stale.add_nodes(np.zeros((5, 6)))
    stale.save(tmp_path / "cache" / "roadmap_fov_prm.npz")
    ros = H.ModuleRos()
    try:
        args = ["--planner-params", "ur5_cell", "-P", "prebuild:=false", "-P", f"cache_dir:={tmp_path / 'cache'}",
                "-P", "autosave_period:=0.0", "-Q", "target_topic:=/bringup_test/target"]
        proc, peer = H.start_and_connect(ros, tmp_path / "bringup.log", {}, "test_bringup",
                                         module="vistamp_ros.ros.bringup", args=args)
        try:
            assert H.wait_until(lambda: {"planner_node", "perception_node"} <= set(peer.node.get_node_names()),
                                H.DISCOVERY), peer.node.get_node_names()
            assert H.wait_until(lambda: "/bringup_test/target" in dict(peer.node.get_topic_names_and_types()),
                                H.DISCOVERY), "the perception override did not apply"
            resp = peer.call(H.make_request(center=(0.55, 0.0, 0.85), start=HOME, names=H.UR, planner="fov_rrt",
                                            seed=1, time_limit=30.0))
            # velocity_scale 0.3 comes from config/planner_ur5_cell.yaml
            H.check_trajectory(resp, load_robot("ur5_fixed"), load_scene("ur5_cell"), HOME, (0.55, 0.0, 0.85), 0.1,
                               vel_scale=0.3)
        finally:
            peer.close()
            rc = proc.terminate()
        out = proc.output()
        assert rc == 0, out
        assert "running planner_node and perception_node in one process" in out
        assert "planner_ur5_cell.yaml" in out
        assert "discarded fov_prm roadmap cache" in out and "does not match" in out, out
    finally:
        ros.close()


def test_bringup_bad_params_file_exits_2(tmp_path):
    out = subprocess.run([sys.executable, "-m", "vistamp_ros.ros.bringup", "--planner-params", "no_such_setup"],
                         stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stdout + out.stderr
    assert "no config/planner_no_such_setup.yaml" in out.stderr and "ur5_cell" in out.stderr


def test_launch_file_and_params_files():
    import yaml

    py_compile.compile(str(REPO / "launch" / "vistamp.launch.py"), doraise=True)
    for name in ("double_room", "ur5_cell"):
        data = yaml.safe_load((REPO / "config" / f"planner_{name}.yaml").read_text())
        params = data["planner_node"]["ros__parameters"]
        assert params["scene"] == name
        assert params["robot"] == {"double_room": "ur5_mobile", "ur5_cell": "ur5_fixed"}[name]


def test_rviz_config_shows_the_topics_the_nodes_publish():
    import yaml

    rviz = yaml.safe_load((REPO / "config" / "rviz" / "vistamp.rviz").read_text())
    manager = rviz["Visualization Manager"]
    topics = {d["Topic"]["Value"]: d["Class"] for d in manager["Displays"] if "Topic" in d}
    params = yaml.safe_load((REPO / "config" / "planner_ur5_cell.yaml").read_text())["planner_node"]["ros__parameters"]
    assert topics[params["marker_topic"]] == topics[params["scene_marker_topic"]] == "rviz_default_plugins/MarkerArray"
    assert topics["/vistamp/target_marker"] == "rviz_default_plugins/Marker"  # perception_node's marker_topic
    robot = next(d for d in manager["Displays"] if d["Class"] == "rviz_default_plugins/RobotModel")
    assert robot["Description Topic"]["Value"] == "/robot_description"
    assert manager["Global Options"]["Fixed Frame"] == params["planning_frame"]


def _ros_launch_or_skip():
    """ROS 2's launch and launch_ros with vistamp_ros installed in an ament prefix (a colcon workspace), or a skip
    naming what is missing (the PyPI wheels have neither; PyPI's package named `launch` is another project)."""
    try:
        import launch
        importlib.import_module("launch_ros")
    except ImportError as exc:
        pytest.skip(f"ROS 2 launch is not installed ({exc}): this venv has only the PyPI wheels")
    if not hasattr(launch, "LaunchService"):
        pytest.skip(f"the importable `launch` ({launch.__file__}) is not ROS 2's")
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        get_package_prefix("vistamp_ros")
    except PackageNotFoundError:
        pytest.skip("vistamp_ros is not installed in an ament prefix (colcon build; source install/setup.bash)")
    return launch


@pytest.mark.ros
def test_the_launch_file_starts_a_planner_that_answers(tmp_path):
    """The launched nodes inherit this process's environment: the session's ROS_DOMAIN_ID, loopback discovery."""
    launch = _ros_launch_or_skip()
    import os
    import threading

    from launch.actions import IncludeLaunchDescription
    from launch.launch_description_sources import PythonLaunchDescriptionSource

    params = tmp_path / "planner.yaml"
    params.write_text((REPO / "config" / "planner_ur5_cell.yaml").read_text()
                      .replace("prebuild: true", "prebuild: false"))
    service = launch.LaunchService()
    service.include_launch_description(IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(REPO / "launch" / "vistamp.launch.py")),
        launch_arguments={"planner_params": str(params), "start_perception": "false"}.items()))
    runner = threading.Thread(target=service.run, daemon=True)
    runner.start()
    peer = H.Peer(int(os.environ["ROS_DOMAIN_ID"]), "launch_test_client")
    try:
        assert peer.wait_for_service(timeout=120), "the launched planner_node never offered its service"
    finally:
        peer.close()
        service.shutdown()
        runner.join(timeout=60)
    assert not runner.is_alive(), "the launch service did not stop"
