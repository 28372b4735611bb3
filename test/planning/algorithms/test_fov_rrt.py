"""FOV-RRT (fov_rrt.py): glance points, the "is close" oracle, and the planner against the goal test."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms.fov_rrt import (FOVRRTOptions, GlancePoints, first_glance, glance_points,
                                                     plan_fov_rrt)
from vistamp_ros.planning.status import Status

from ..conftest import assert_checked_path, make_query


def test_glance_points_start_at_the_apex_and_are_reachable_from_the_mount(mobile_world):
    rng = np.random.default_rng(1)
    q = np.array([3.0, 0.0, 0.0, *mobile_world.robot.stow_arm])
    target = Sphere(np.array([4.0, 0.5, 1.2]), 0.1)
    query = make_query(mobile_world, start=q, target=target)
    apex, mount = mobile_world.apex_and_mount(q)
    points = glance_points(query, q, GlancePoints())
    np.testing.assert_array_equal(points[0], apex)
    assert len(points) == 1 + 2 * 3  # two heights, each with two leans towards the target
    assert np.all(mobile_world.occluder.segments_clear_from(mount, points[1:]))
    assert len(glance_points(query, q, None)) == 1  # the paper's oracle: the apex alone
    far = make_query(mobile_world, start=q, target=Sphere(mount + np.array([50.0, 0.0, 0.0]), 0.1))
    assert len(glance_points(far, q, GlancePoints())) == 1  # nothing within beam range of this base
    del rng


def test_first_glance_is_the_first_point_with_a_line_of_sight(mobile_world):
    rng = np.random.default_rng(2)
    found = 0
    for _ in range(40):
        q = mobile_world.sample(rng, 1)[0]
        if not mobile_world.fast.state_valid(q):
            continue
        target = Sphere(mobile_world.apex_and_mount(q)[1] + rng.uniform(-1.5, 1.5, 3), 0.1)
        query = make_query(mobile_world, start=q, target=target)
        points = glance_points(query, q, GlancePoints())
        shares = [query.goal.line_of_sight_fraction(p) for p in points]
        eye = first_glance(query, q, FOVRRTOptions())
        k = next((i for i, f in enumerate(shares) if f >= 0.75), None)
        if k is None:
            assert eye is None
        else:
            np.testing.assert_array_equal(eye, points[k])
            found += 1
    assert found >= 3


def test_fov_rrt_reaches_a_seeing_state_along_checked_edges(mobile_world):
    start = np.array([3.6, 0.0, 0.0, *mobile_world.robot.stow_arm])
    solved = 0
    for k, center in enumerate(([4.5, 1.0, 1.0], [2.5, -1.0, 0.8], [4.0, -1.5, 1.4])):
        query = make_query(mobile_world, start=start, target=Sphere(np.array(center), 0.08), seed=k,
                           deadline=time.perf_counter() + 10)
        outcome = plan_fov_rrt(query)
        if outcome.status != Status.SUCCESS:
            continue
        solved += 1
        path = outcome.path
        assert_checked_path(query, path, start)
        again = plan_fov_rrt(make_query(mobile_world, start=start, target=Sphere(np.array(center), 0.08), seed=k,
                                        deadline=time.perf_counter() + 10))
        np.testing.assert_array_equal(again.path, path)  # same seed, same plan
    assert solved >= 2


def test_fov_rrt_times_out_with_the_reason(mobile_world):
    start = np.array([3.6, 0.0, 0.0, *mobile_world.robot.stow_arm])
    # a ball wider than the 10 deg beam at its 3 m range: no state sees 75 % of it
    query = make_query(mobile_world, start=start, target=Sphere(np.array([0.0, 0.0, 1.2]), 0.6),
                       deadline=time.perf_counter() + 0.2)
    outcome = plan_fov_rrt(query, replace(FOVRRTOptions(), glance=None))
    assert outcome.status == Status.TIMED_OUT and "FOV-RRT found no state" in outcome.message
