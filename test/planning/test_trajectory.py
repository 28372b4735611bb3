import numpy as np
import pytest

from vistamp_ros.planning.trajectory import stop_at_waypoints


def time_parameterize(*args, **kwargs):
    """(times, positions) of the stop-at-every-waypoint trajectory."""
    return stop_at_waypoints(*args, **kwargs)[:2]


def _finite_differences(times, points):
    dt = np.diff(times)
    vel = np.diff(points, axis=0) / dt[:, None]
    return dt, vel


def test_trajectory_respects_limits_and_keeps_waypoints():
    rng = np.random.default_rng(3)
    path = rng.uniform(-2, 2, size=(6, 9))
    path[2] = path[1]  # a zero-length segment is dropped, not divided by zero
    vel = np.full(9, 1.5)
    acc = np.full(9, 2.0)
    times, points = time_parameterize(path, vel, acc, sample_dt=0.02)
    assert times[0] == 0.0
    assert np.all(np.diff(times) > 0)
    np.testing.assert_array_equal(points[0], path[0])
    np.testing.assert_array_equal(points[-1], path[-1])
    for waypoint in path:
        assert np.min(np.linalg.norm(points - waypoint, axis=1)) < 1e-12
    _, fd_vel = _finite_differences(times, points)
    # average velocity over a sample interval never exceeds the peak velocity limit
    assert np.all(np.abs(fd_vel) <= vel + 1e-9)


def test_points_stay_on_the_straight_segments():
    path = np.array([[0.0, 0.0], [1.0, 2.0], [1.0, -1.0]])
    times, points = time_parameterize(path, np.array([1.0, 1.0]), np.array([1.0, 1.0]), sample_dt=0.05)
    for p in points:
        on_first = abs(p[1] - 2.0 * p[0]) < 1e-9 and -1e-12 <= p[0] <= 1.0 + 1e-12
        on_second = abs(p[0] - 1.0) < 1e-9
        assert on_first or on_second


def test_slowest_joint_sets_duration_triangular_and_trapezoidal():
    # Joint 1 moves 1 rad with v=1, a=1: v^2/a = 1 >= d -> triangular, duration 2*sqrt(d/a) = 2.
    t, _ = time_parameterize(np.array([[0.0, 0.0], [0.1, 1.0]]), np.array([1.0, 1.0]), np.array([1.0, 1.0]))
    assert t[-1] == pytest.approx(2.0)
    # 4 rad, v=1, a=1: accelerate 1 s (0.5 rad), cruise 3 s, decelerate 1 s -> 5 s.
    t, _ = time_parameterize(np.array([[0.0], [4.0]]), np.array([1.0]), np.array([1.0]))
    assert t[-1] == pytest.approx(5.0)
    # Scaling the velocity by 0.5 slows the cruise: accelerate 0.5 s, cruise 7.5 s, decelerate 0.5 s.
    t, _ = time_parameterize(np.array([[0.0], [4.0]]), np.array([1.0]), np.array([1.0]), velocity_scale=0.5)
    assert t[-1] == pytest.approx(8.5)


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError):
        time_parameterize(np.zeros((2, 3)), np.ones(3), np.ones(3), velocity_scale=0.0)
    with pytest.raises(ValueError):
        time_parameterize(np.zeros((2, 3)), -np.ones(3), np.ones(3))
    with pytest.raises(ValueError):
        time_parameterize(np.zeros(3), np.ones(3), np.ones(3))
