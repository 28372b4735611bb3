"""Blended, time-optimal trajectories (smooth_trajectory.py) and the executable trajectory with its re-verification
(executable.py): limits at every sample, continuous velocity, bounded deviation from the verified path, shorter
than the stop-at-every-waypoint trapezoids, and a blend that would collide is given up."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.planning.executable import BLENDED, STOP_AT_WAYPOINTS, executable_trajectory
from vistamp_ros.planning.smooth_trajectory import (BlendOptions, blended_curve, blended_trajectory,
                                                    controller_points, deviation_from_polyline, limit_excess)
from vistamp_ros.planning.trajectory import stop_at_waypoints

VEL = np.full(6, np.pi)
ACC = np.full(6, 3.14)


def random_path(rng, n=6):
    return np.cumsum(rng.uniform(-0.8, 0.8, (n, 6)), axis=0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_blended_curve_is_within_the_deviation_and_tangent_continuous(seed):
    path = random_path(np.random.default_rng(seed))
    curve = blended_curve(path, 0.05, 0.01)
    np.testing.assert_array_equal(curve[0], path[0])
    np.testing.assert_array_equal(curve[-1], path[-1])
    assert np.linalg.norm(np.diff(curve, axis=0), axis=1).max() <= 0.01 + 1e-12
    assert deviation_from_polyline(curve, path) <= 0.05 + 1e-9
    # C1: the direction turns little between consecutive dense steps (a corner of the polyline would turn a lot)
    d = np.diff(curve, axis=0)
    d /= np.linalg.norm(d, axis=1)[:, None]
    assert np.arccos(np.clip(np.einsum("ij,ij->i", d[1:], d[:-1]), -1, 1)).max() < 0.5
    poly = np.diff(path, axis=0)
    poly /= np.linalg.norm(poly, axis=1)[:, None]
    assert np.arccos(np.clip(np.einsum("ij,ij->i", poly[1:], poly[:-1]), -1, 1)).max() > 0.5


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_limits_continuity_and_duration_against_the_trapezoids(seed):
    path = random_path(np.random.default_rng(seed))
    timed = blended_trajectory(path, VEL, ACC, 0.5, 0.5)
    # checked (and the limits lowered if needed) every 0.5 ms inside; sampled 5x finer here, within 0.2 %
    assert limit_excess(timed, 0.5 * VEL, 0.5 * ACC, dt=0.0001) <= 1.002
    times, q, qd, qdd = controller_points(timed, 0.05, path[0], path[-1])
    assert np.all(np.diff(times) > 0) and np.diff(times).max() <= 0.05 + 1e-9
    np.testing.assert_array_equal(q[0], path[0])
    np.testing.assert_array_equal(q[-1], path[-1])
    assert np.all(qd[-1] == 0) and np.all(qd[0] == 0)
    # continuous velocity: between points it changes by at most a_max * dt (plus rounding)
    assert np.abs(np.diff(qd, axis=0)).max() <= 0.5 * 3.14 * 0.05 * 1.01
    trapezoid = stop_at_waypoints(path, VEL, ACC, 0.5, 0.5)[0][-1]
    assert timed.duration < trapezoid, (timed.duration, trapezoid)  # ratios: docs/results/trajectory


def test_the_trapezoids_carry_velocities_and_accelerations_and_stay_on_the_segments():
    path = np.array([[0.0, 0.0], [1.0, 0.5], [1.5, -0.5]])
    times, q, qd, qdd = stop_at_waypoints(path, np.array([1.0, 1.0]), np.array([2.0, 2.0]), sample_dt=0.01)
    assert deviation_from_polyline(q, path) < 1e-12
    assert np.abs(qd).max() <= 1.0 + 1e-12 and np.abs(qdd).max() <= 2.0 + 1e-12
    # the integral of the velocities is the motion (trapezoid rule on 10 ms samples)
    np.testing.assert_allclose(q[0] + np.trapezoid(qd, times, axis=0), path[-1], atol=2e-3)


HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


@pytest.mark.parametrize("second_joint, offset, expected", [(3, 0.3, STOP_AT_WAYPOINTS), (2, 0.0, BLENDED)])
def test_a_blend_that_collides_is_refused_by_the_exact_checker(cell_world, second_joint, offset, expected):
    """Two segments (pan, then another joint) and a small box near the flashlight where the 0.3 rad blend cuts the
    corner, clear of both verified segments. The wide blend collides and is given up; then the quarter-size blend
    passes (elbow) or collides too and the trapezoids follow the segments exactly (wrist 1)."""
    from vistamp_ros.planning.world import World
    from vistamp_ros.robot.kinematics import flashlight_ray
    from vistamp_ros.scene.objects import box_object, with_objects

    robot = cell_world.robot
    corner = HOME.copy()
    corner[0] += 1.2
    end = corner.copy()
    end[second_joint] += 1.2
    path = np.array([HOME, corner, end])
    options = BlendOptions(max_deviation=0.3)
    free = executable_trajectory(robot, cell_world.exact, path, 0.5, 0.5, 0.005, options)
    assert free.method == BLENDED and free.notes == [] and 0.05 < free.deviation <= 0.3 + 1e-9

    curve = blended_curve(path, 0.3, 0.01)
    middle = curve[np.argmax([deviation_from_polyline(c[None], path) for c in curve])]
    apex_mid, apex_corner = flashlight_ray(robot, middle)[0], flashlight_ray(robot, corner)[0]
    probe = box_object("probe", [0.03] * 3, apex_mid + offset * (apex_mid - apex_corner))
    world = World(robot, with_objects(cell_world.scene, {"probe": probe}))
    assert world.exact.first_invalid_segment(path, 0.005) < 0, "the probe must leave the verified path free"
    out = executable_trajectory(robot, world.exact, path, 0.5, 0.5, 0.005, options)
    assert out.method == expected, out.notes
    assert "blend 0.3 rad collides" in out.notes[0]
    if expected == STOP_AT_WAYPOINTS:
        assert deviation_from_polyline(out.positions, path) < 1e-9
    else:
        assert out.deviation <= 0.075 + 1e-9
        assert world.exact.first_invalid_segment(out.positions, 0.005) < 0


def test_arcs_meeting_without_a_straight_part_between_them():
    """Each corner's arc takes half of a short middle segment: the two arcs meet, no sample is repeated (a spline
    over the chord length needs strictly increasing parameters)."""
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.1], [2.0, 0.1]])
    curve = blended_curve(path, 0.2, 0.01)
    assert np.all(np.linalg.norm(np.diff(curve, axis=0), axis=1) > 1e-12)
    timed = blended_trajectory(path, np.ones(2), np.ones(2))
    assert timed.duration > 0 and limit_excess(timed, np.ones(2), np.ones(2)) <= 1.0
