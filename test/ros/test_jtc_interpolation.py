"""The simulated controller's trajectory sampling (joint_trajectory_controller's splines) and goal validation."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.ros.jtc_interpolation import TrajectoryPoints, sample
from vistamp_ros.ros.ur_controller_sim import parse_goal


def points(with_v=True, with_a=True):
    t = np.array([0.5, 1.0, 2.0])
    p = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
    v = np.array([[0.8, -0.8], [0.6, -0.4], [0.0, 0.0]]) if with_v else None
    a = np.array([[0.0, 0.0], [-1.0, 1.0], [0.0, 0.0]]) if with_a else None
    return TrajectoryPoints(t, p, v, a)


@pytest.mark.parametrize("with_v, with_a", [(True, True), (True, False), (False, False)])
def test_the_spline_passes_through_every_point_with_its_fields(with_v, with_a):
    tp = points(with_v, with_a)
    start = (np.array([0.0, 1.0]), np.zeros(2))
    for k, t in enumerate(tp.times):
        q, qd, qdd = sample(tp, start, t - 1e-12 if k else t)
        np.testing.assert_allclose(q, tp.positions[k], atol=1e-9)
        if with_v and k:
            np.testing.assert_allclose(qd, tp.velocities[k], atol=1e-6)
        if with_a and k:
            np.testing.assert_allclose(qdd, tp.accelerations[k], atol=1e-4)
    # between points: the polynomial, continuous across a point
    left, right = sample(tp, start, 1.0 - 1e-9), sample(tp, start, 1.0 + 1e-9)
    np.testing.assert_allclose(left[0], right[0], atol=1e-6)
    if with_v:
        np.testing.assert_allclose(left[1], right[1], atol=1e-5)


def test_before_the_first_point_from_the_start_state_and_after_the_last_it_holds():
    tp = points()
    start = (np.array([-0.5, 1.5]), np.zeros(2))
    np.testing.assert_allclose(sample(tp, start, 0.0)[0], start[0], atol=1e-12)
    q, qd, _ = sample(tp, start, 5.0)
    np.testing.assert_array_equal(q, tp.positions[-1])
    np.testing.assert_array_equal(qd, np.zeros(2))


def _msg(names, times, positions, velocities=None):
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    msg = JointTrajectory(joint_names=list(names))
    for k, t in enumerate(times):
        pt = JointTrajectoryPoint(positions=list(positions[k]), time_from_start=Duration(sec=int(t),
                                                                                        nanosec=int((t % 1) * 1e9)))
        if velocities is not None:
            pt.velocities = list(velocities[k])
        msg.points.append(pt)
    return msg


def test_goals_the_controller_would_reject():
    joints = ("a", "b")
    ok = parse_goal(_msg(("b", "a"), [1.0], [[2.0, 1.0]]), joints, 100.0, 100.0)
    assert isinstance(ok, TrajectoryPoints)
    np.testing.assert_array_equal(ok.positions, [[1.0, 2.0]])  # reordered by name
    cases = [
        (_msg(("a", "c"), [1.0], [[0, 0]]), "are not the controller's joints"),
        (_msg(("a", "b"), [], []), "no points"),
        (_msg(("a", "b"), [1.0, 1.0], [[0, 0], [1, 1]]), "increase strictly"),
        (_msg(("a", "b"), [1.0], [[0, 0]], velocities=[[0.0]]), "'velocities' must have 2 values"),
        (_msg(("a", "b"), [1.0], [[np.nan, 0]]), "non-finite"),
    ]
    for msg, text in cases:
        why = parse_goal(msg, joints, 100.0, 100.0)
        assert isinstance(why, str) and text in why, (text, why)
    late = parse_goal(_msg(("a", "b"), [1.0], [[0, 0]]), joints, 100.0, 102.0)
    assert isinstance(late, str) and "ended" in late
