import numpy as np
import pytest

from vistamp_ros.robot import ik
from vistamp_ros.robot import kinematics as K


def test_arm_ik_reproduces_pose_and_contains_seed(fixed, rng):
    inv_mount = np.linalg.inv(fixed.mount)
    n_found = 0
    for q in fixed.sample(rng, 100):
        T = inv_mount @ K.tool0_pose(fixed, q)
        S = ik.arm_ik(fixed, T)
        assert S.shape[1] == 6 and len(S) >= 1
        assert fixed.within_limits(S).all()
        for s in S:
            assert np.abs(inv_mount @ K.tool0_pose(fixed, s) - T).max() <= 1e-8
        # the state we started from is among the solutions (all 2 pi variants are kept)
        assert np.abs(S - q).max(axis=1).min() < 1e-7
        assert len(np.unique(np.round(S, 7), axis=0)) == len(S)
        n_found += len(S)
        one = ik.arm_ik(fixed, T, variants="one")
        assert 1 <= len(one) <= 8 and fixed.within_limits(one).all()
    assert n_found > 100 * 8  # 2 pi variants multiply the up-to-8 solutions


def test_arm_ik_wraps_into_narrowed_limits(fixed, rng):
    """Every joint value returned lies in the limits; with +-2 pi limits a solution at angle a also appears at a -/+ 2 pi."""
    q = np.array([0.3, -1.0, 1.2, -0.5, 1.0, 0.2])
    S = ik.arm_ik(fixed, np.linalg.inv(fixed.mount) @ K.tool0_pose(fixed, q))
    assert np.all(S[:, 2] >= -np.pi) and np.all(S[:, 2] <= np.pi)  # elbow +-pi: no shifted copies
    assert np.any(np.isclose(S[:, 0], 0.3 - 2 * np.pi)) and np.any(np.isclose(S[:, 0], 0.3))


def test_unreachable_gives_no_solution(fixed):
    T = np.eye(4)
    T[:3, 3] = [0.0, 2.0, 0.089159]  # 2 m from the shoulder
    assert ik.arm_ik(fixed, T).shape == (0, 6)
    apex = (fixed.mount @ [2.0, 0.0, 0.1, 1.0])[:3]
    assert ik.ik_flashlight(fixed, apex, [1, 0, 0], np.random.default_rng(0)).shape == (0, 6)


def test_look_at_poses():
    apex, target = np.array([0.5, 0.2, 1.0]), np.array([1.5, -0.3, 0.2])
    T = ik.look_at_poses(apex, target, 6)
    z = (target - apex) / np.linalg.norm(target - apex)
    assert T.shape == (6, 4, 4)
    for Ti in T:
        R = Ti[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)
        assert np.allclose(R[:, 2], z) and np.allclose(Ti[:3, 3], apex)
    # rolls are evenly spaced: consecutive x axes differ by 60 degrees
    assert np.isclose(T[0, :3, 0] @ T[1, :3, 0], np.cos(np.pi / 3))
    with pytest.raises(ValueError):
        ik.look_at_poses(apex, apex, 4)


@pytest.mark.parametrize("name", ["ur5_mobile", "ur5_fixed"])
def test_ik_flashlight_puts_apex_and_axis(name, rng):
    from vistamp_ros.robot import load_robot

    robot = load_robot(name)
    cases = [([1.0, 0.5, 1.0], [1.0, 0.0, -0.5]), ([-2.0, 1.0, 0.3], [0.0, 0.0, -1.0]), ([0.3, -3.0, 1.4], [0.0, -1.0, 0.2])]
    if robot.n_base == 0:
        mount = np.asarray(robot.mount)[:3, 3]  # apexes relative to the arm's mount
        cases = [((mount + p).tolist(), x) for p, x in
                 (([0.5, 0.2, 0.3], [0.0, 0.0, -1.0]), ([0.3, -0.4, 0.6], [1.0, 0.0, 0.0]),
                  ([-0.4, 0.1, 0.5], [-0.3, 0.5, 0.2]))]
    for apex, axis in cases:
        S = ik.ik_flashlight(robot, apex, axis, rng)
        assert S.shape[1] == robot.dof and len(S) > 0, (apex, axis)
        assert robot.within_limits(S).all()
        a, x = K.flashlight_rays(robot, S)
        assert np.abs(a - apex).max() <= 1e-8
        assert np.abs(x - np.asarray(axis) / np.linalg.norm(axis)).max() <= 1e-8
        rolls = np.unique(np.round(np.arctan2(*K.frame_poses_batch(robot, S, [robot.apex_frame])[:, 0, :2, 0].T), 6))
        assert len(rolls) > 1  # the roll about the beam is sampled


def test_ik_flashlight_mobile_bases_in_limits(mobile):
    S = ik.ik_flashlight(mobile, [4.8, -4.8, 1.0], [1, 0, 0], np.random.default_rng(1), variants="one")
    assert len(S) > 0 and mobile.within_limits(S).all()
    assert ik.ik_flashlight(mobile, [0, 0, 3.0], [0, 0, 1], np.random.default_rng(1)).shape == (0, 9)  # too high


def test_kernel_timings_report(fixed):
    from vistamp_ros.robot.bench import kernel_timings

    t = kernel_timings(fixed, n_batch=500, n_ik=20, repeat=1)
    for key in ("fk_batch_us_per_cfg", "arm_ik_calls_per_s", "ik_flashlight_ms_per_call"):
        assert t[key] > 0 and np.isfinite(t[key])
    assert t["arm_ik_solutions_per_call"] >= 1
