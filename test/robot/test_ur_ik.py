"""The compiled UR5 IK against ur-analytic-ik (the reference): the same solution sets, FK residuals at rounding."""

from __future__ import annotations

import numpy as np
import pytest

# ur-analytic-ik has wheels for CPython 3.11 only (its 3.12 build clones Eigen from the internet): the reference is
# installed on 3.11 (requirements/test.txt) and these comparisons are skipped where it cannot be.
ur5 = pytest.importorskip("ur_analytic_ik", reason="ur-analytic-ik has no wheel for this Python").ur5

from vistamp_ros.robot import ur_ik

D, A = ur_ik.UR5_D, ur_ik.UR5_A


def _angle_gap(a, b):
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi)


def test_forward_equals_the_reference():
    for q in np.random.default_rng(0).uniform(-np.pi, np.pi, (200, 6)):
        np.testing.assert_allclose(ur_ik.forward(q, D, A), ur5.forward_kinematics(*q), atol=1e-12)


def test_solutions_equal_the_reference_sets():
    rng = np.random.default_rng(1)
    Q = rng.uniform(-np.pi, np.pi, (3000, 6))
    Ts = np.stack([ur5.forward_kinematics(*q) for q in Q])
    sols = np.empty((len(Ts), 8, 6))
    counts = np.empty(len(Ts), dtype=np.int64)
    ur_ik.solve_many(Ts, D, A, ur_ik.REACH_TOL, sols, counts)
    compared = 0
    for q, T, S, k in zip(Q, Ts, sols, counts):
        mine = S[:k]
        for s in mine:  # every solution reaches the pose
            np.testing.assert_allclose(ur_ik.forward(s, D, A), T, atol=1e-9)
        assert np.min(np.max(_angle_gap(mine, q), axis=1)) < 1e-7  # the generating angles are among them
        if abs(np.sin(q[4])) < 1e-3:
            continue  # the wrist singularity: q6 is free, the two libraries may pick different ones
        ref = np.array(ur5.inverse_kinematics(np.ascontiguousarray(T)))
        assert len(mine) == len(ref)
        gaps = np.max(_angle_gap(mine[:, None, :], ref[None, :, :]), axis=2)
        assert np.all(gaps.min(axis=1) < 1e-7) and np.all(gaps.min(axis=0) < 1e-7)
        compared += 1
    assert compared > 2900


def test_unreachable_and_boundary_poses():
    sols, counts = np.empty((2, 8, 6)), np.empty(2, dtype=np.int64)
    far = np.eye(4)
    far[:3, 3] = [2.0, 0.0, 0.3]  # beyond the arm's reach
    stretched = ur5.forward_kinematics(0.3, -np.pi / 2, 0.0, 0.2, 0.4, 0.1)  # elbow straight: q3 = 0 is a boundary
    ur_ik.solve_many(np.stack([far, stretched]), D, A, ur_ik.REACH_TOL, sols, counts)
    assert counts[0] == 0
    assert counts[1] >= 1
    for s in sols[1, : counts[1]]:
        np.testing.assert_allclose(ur_ik.forward(s, D, A), stretched, atol=1e-6)


@pytest.mark.parametrize("model", ["ur3", "ur3e", "ur5", "ur5e", "ur10", "ur10e", "ur16e", "ur20", "ur30"])
def test_fitted_lengths_are_universal_robots_published_ones(model):
    """The lengths `ur_dh.fit_ur_dh` finds in each vendored ur_description URDF give the reference's FK (UR's
    published DH parameters) to the 9-decimal rounding of the description."""
    from robot.ur_descriptions import VENDORED
    from vistamp_ros.robot.model import RobotModel
    from vistamp_ros.robot.spec import read_spec
    from vistamp_ros.paths import config_dir
    import tempfile
    from pathlib import Path

    reference = getattr(pytest.importorskip("ur_analytic_ik"), model)
    text = (config_dir() / "robots" / "ur3e_fixed.yaml").read_text()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "r.yaml"
        path.write_text(text.replace("urdf: ur_description/urdf/ur3e.urdf", f"urdf: {VENDORED / 'urdf' / f'{model}.urdf'}")
                        .replace("ur_description/config/ur3e/joint_limits.yaml",
                                 str(VENDORED / "config" / model / "joint_limits.yaml")))
        dh = RobotModel(read_spec(path)).ur_dh
    for q in np.random.default_rng(2).uniform(-np.pi, np.pi, (50, 6)):
        np.testing.assert_allclose(ur_ik.forward(q + dh.offset, dh.d, dh.a), reference.forward_kinematics(*q), atol=1e-6)
