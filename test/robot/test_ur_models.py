"""Every UR arm of ur_description, nominal and calibrated: the IK reproduces the requested tool0 pose on the loaded
URDF (the chain collision checking and the verifier use), and an arm that is not a UR is refused at load."""

from __future__ import annotations

import re

import numpy as np
import pytest

from vistamp_ros.paths import config_dir
from vistamp_ros.robot.ik import arm_ik
from vistamp_ros.robot.kinematics import tool0_pose
from vistamp_ros.robot.model import load_robot
from vistamp_ros.robot.spec import RobotError

from robot.ur_descriptions import MODELS, VENDORED, perturbed_urdf

def fixed_robot(tmp_path, model: str, urdf_text: str | None = None):
    """ur3e_fixed.yaml with the arm replaced by `model` (its vendored URDF, or `urdf_text` written beside)."""
    urdf = VENDORED / "urdf" / f"{model}.urdf"
    if urdf_text is not None:
        urdf = tmp_path / f"{model}_calibrated.urdf"
        urdf.write_text(urdf_text)
    text = (config_dir() / "robots" / "ur3e_fixed.yaml").read_text()
    text = (text.replace("name: ur3e_fixed", f"name: {model}_test")
                .replace("urdf: ur_description/urdf/ur3e.urdf", f"urdf: {urdf}")
                .replace("ur_description/config/ur3e/joint_limits.yaml", str(VENDORED / "config" / model / "joint_limits.yaml")))
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    return load_robot(path)


def _assert_ik_reproduces_poses(robot, rng, n: int = 25):
    nb, checked = robot.n_base, 0
    for _ in range(n):
        q = np.zeros(robot.dof)
        q[nb:] = rng.uniform(np.maximum(robot.lower[nb:], -np.pi), np.minimum(robot.upper[nb:], np.pi))
        T = np.linalg.inv(robot.mount) @ tool0_pose(robot, q)
        sols = arm_ik(robot, T, variants="one", arm_limits=(np.full(6, -2 * np.pi), np.full(6, 2 * np.pi)))
        assert len(sols)
        for s in sols:
            state = np.concatenate([np.zeros(nb), s])
            reached = np.linalg.inv(robot.mount) @ tool0_pose(robot, state)
            assert np.linalg.norm(reached[:3, 3] - T[:3, 3]) <= 1e-6
            assert np.abs(reached[:3, :3] - T[:3, :3]).max() <= 1e-6
        if abs(np.sin(q[nb + 4])) < 0.05 or abs(np.sin(q[nb + 2])) < 0.15:
            continue  # near the wrist (q5 = 0) and elbow (q3 = 0, pi) singularities branches merge: any will do
        gap = np.abs((sols - q[nb:] + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
        assert gap.min() < 1e-6, (q, sols)  # the state the pose came from is among the solutions
        checked += 1
    assert checked >= n // 2


@pytest.mark.parametrize("model", MODELS)
def test_nominal_description_ik_is_exact(tmp_path, model):
    robot = fixed_robot(tmp_path, model)
    assert robot.ur_dh.exact  # ur_description's arms are exactly UR DH chains (to its 9-decimal rounding)
    _assert_ik_reproduces_poses(robot, np.random.default_rng(1))


@pytest.mark.parametrize("model", MODELS)
def test_calibrated_description_ik_is_refined_onto_it(tmp_path, model):
    rng = np.random.default_rng(sum(map(ord, model)))
    nominal = (VENDORED / "urdf" / f"{model}.urdf").read_text()
    robot = fixed_robot(tmp_path, model, perturbed_urdf(nominal, rng))
    assert not robot.ur_dh.exact and robot.ur_dh.residual_m > 1e-5  # the six-length chain cannot express it
    _assert_ik_reproduces_poses(robot, rng)


def test_an_arm_that_is_not_a_ur_gets_the_numeric_ik(tmp_path):
    """The elbow axis turned 0.4 rad out of parallel with the shoulder's: no UR DH chain fits (the closed form is off
    by decimetres), so the seeded numeric IK (numeric_ik.py) serves it, and its solutions reach the poses."""
    text = (VENDORED / "urdf" / "ur5e.urdf").read_text()
    bent = re.sub(r'(<joint name="elbow_joint" type="revolute">(?:(?!</joint>).)*?<origin rpy=")0 0 0(")',
                  r"\g<1>0.4 0 0\2", text, flags=re.S)
    assert bent != text
    robot = fixed_robot(tmp_path, "ur5e", bent)
    assert robot.ur_dh.residual_m > 0.05 and robot.numeric_ik is not None
    (tmp_path / "nominal").mkdir()
    assert fixed_robot(tmp_path / "nominal", "ur5e").numeric_ik is None  # a UR keeps the closed form
    rng = np.random.default_rng(3)
    solved = 0
    for _ in range(25):
        q = rng.uniform(-np.pi, np.pi, 6)
        T = np.linalg.inv(robot.mount) @ tool0_pose(robot, q)
        sols = arm_ik(robot, T, variants="one", arm_limits=(np.full(6, -2 * np.pi), np.full(6, 2 * np.pi)))
        for s in sols:
            reached = np.linalg.inv(robot.mount) @ tool0_pose(robot, s)
            assert np.linalg.norm(reached[:3, 3] - T[:3, 3]) <= 1e-6
            assert np.abs(reached[:3, :3] - T[:3, :3]).max() <= 1e-6
        solved += bool(len(sols))
    assert solved >= 24  # seeded local search: a pose may be missed, never answered wrongly


def test_a_missing_mesh_is_named(tmp_path):
    text = (VENDORED / "urdf" / "ur5e.urdf").read_text().replace("ur5e/collision/forearm.stl", "ur5e/collision/nope.stl")
    with pytest.raises(RobotError, match=r"collision mesh of 'forearm_link' not found: .*nope\.stl"):
        fixed_robot(tmp_path, "ur5e", text)


def test_a_continuous_wrist_has_no_position_limits_and_must_be_given_some(tmp_path):
    """The UR3e's wrist 3 is a continuous joint: its <limit> carries effort and velocity only. It once read as
    [0, 0] (the wrist locked: no IK solutions); now the robot file must bound it, and says so."""
    robot = fixed_robot(tmp_path, "ur3e")
    assert robot.upper[5] - robot.lower[5] == pytest.approx(4 * np.pi)  # ur3e_fixed.yaml's position_limits
    text = (config_dir() / "robots" / "ur3e_fixed.yaml").read_text()
    unbounded = tmp_path / "unbounded.yaml"
    unbounded.write_text(re.sub(r"  position_limits:\n    wrist_3_joint: \[[^\]]*\]\n", "", text)
                         .replace("ur_description/", f"{VENDORED}/"))
    with pytest.raises(RobotError, match=r"position_limits\.wrist_3_joint: the URDF gives no finite limits"):
        load_robot(unbounded)
