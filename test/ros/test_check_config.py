"""vistamp-check-config on the shipped configurations (no problem: exit 0) and on broken ones: a missing mesh, a
joint name the URDF does not have, a tool link that does not exist, a start state in collision (each a precise
message)."""

from __future__ import annotations

import re

import pytest

from vistamp_ros.paths import config_dir
from vistamp_ros.ros.check_config import main

ROBOTS = config_dir() / "robots"


MY_CELL = config_dir() / "my_cell"


@pytest.mark.parametrize("robot, scene, camera", [
    ("ur5_fixed", "ur5_cell", config_dir() / "cell_camera.yaml"),
    ("ur3e_fixed", "ur5_cell", config_dir() / "cell_camera.yaml"),
    ("ur5_mobile", "double_room", config_dir() / "cell_camera.yaml"),
    ("ur10e_mobile", "double_room", config_dir() / "cell_camera.yaml"),
    (str(MY_CELL / "robot.yaml"), str(MY_CELL / "scene.yaml"), MY_CELL / "camera.yaml"),  # the worked example
])
def test_shipped_configs_have_no_problem(robot, scene, camera, tmp_path, capsys):
    png = tmp_path / "cell.png"
    assert main(["--robot", robot, "--scene", scene, "--camera", str(camera), "--png", str(png)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("robot ") and "problem:" not in out
    assert re.search(r"beam apex in tool0 at \[.*\] m, axis \[.*\] \(\d+\.\d deg from its z\)", out), out
    assert "within limits, collision-free" in out and png.stat().st_size > 10_000


def _broken(tmp_path, robot: str, old: str, new: str):
    text = (ROBOTS / f"{robot}.yaml").read_text()
    assert old in text
    path = tmp_path / f"{robot}_broken.yaml"
    path.write_text(text.replace(old, new).replace("ur_description/", f"{ROBOTS / 'ur_description'}/"))
    return path


def test_a_missing_mesh_is_named(tmp_path, capsys):
    urdf = (ROBOTS / "ur_description" / "urdf" / "ur3e.urdf").read_text().replace("ur3e/collision/wrist2.stl",
                                                                                  "ur3e/collision/wrist2_lost.stl")
    (tmp_path / "ur3e.urdf").write_text(urdf)
    assert main(["--robot", "ur3e_fixed", "--urdf", str(tmp_path / "ur3e.urdf")]) == 2
    err = capsys.readouterr().err
    assert "collision mesh of 'wrist_2_link' not found" in err and "wrist2_lost.stl" in err, err


def test_a_joint_the_urdf_does_not_have_is_named(tmp_path, capsys):
    path = _broken(tmp_path, "ur3e_fixed", "  elbow_joint: 6\n", "  elbow: 6\n")
    assert main(["--robot", str(path)]) == 2
    err = capsys.readouterr().err
    assert "joint_weights: unknown joints ['elbow']" in err, err


def test_a_tool_link_that_does_not_exist_is_named(tmp_path, capsys):
    path = _broken(tmp_path, "ur3e_fixed", "  link: tool0\n", "  link: flashlight_holder\n")
    assert main(["--robot", str(path)]) == 2
    err = capsys.readouterr().err
    assert "flashlight.link: 'flashlight_holder' is not a link rigid with 'tool0'" in err, err


def test_a_start_state_in_collision_is_a_problem(tmp_path, capsys):
    scene = (config_dir() / "scenes" / "ur5_cell.yaml").read_text()
    folded = scene.replace("q: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]", "q: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]")
    assert folded != scene
    (tmp_path / "cell.yaml").write_text(folded.replace("meshes/", f"{config_dir() / 'scenes' / 'meshes'}/"))
    assert main(["--robot", "ur5_fixed", "--scene", str(tmp_path / "cell.yaml")]) == 1
    out = capsys.readouterr().out
    assert "problem: start state 'home' is in collision (exact meshes) for ur5_fixed" in out, out
