"""Distance-shell goals (shell_goals.py): positions lie in the shell, in reach and outside obstacles, and cover the
directions around the target (behind the arm's base included); lifted goals are valid states that see the target."""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.shell_goals import ShellGoals, shell_goal_attempt, shell_positions

from .conftest import make_query


def test_positions_are_in_the_shell_in_reach_and_outside_obstacles(cell_world):
    target = Sphere(np.array([0.3, 0.55, 0.35]), 0.06)
    query = make_query(cell_world, target=target, seed=1)
    p = shell_positions(query, 4000)
    from vistamp_ros.visibility.fov import aimed_distance_bounds

    d = np.linalg.norm(p - target.center, axis=1)
    d_lo, d_hi = aimed_distance_bounds(target.radius, cell_world.fov, query.goal.threshold)
    assert len(p) > 200
    assert np.all(d >= d_lo - 1e-9) and np.all(d <= d_hi + 1e-9) and d.min() < target.radius / np.sin(
        cell_world.fov.half_angle)  # closer than the whole-ball distance: alpha < 1 needs less
    assert np.all(cell_world.reach.contains(p)) and not np.any(cell_world.solids.contains(p))
    # every horizontal direction from the target is drawn, towards the arm's mount and beyond it
    mount = cell_world.reach.anchor
    away = np.arctan2(p[:, 1] - target.center[1], p[:, 0] - target.center[0])
    assert len(np.unique(np.floor((away + np.pi) / (np.pi / 4)))) == 8
    behind = np.dot(p[:, :2] - mount[:2], target.center[:2] - mount[:2]) < 0
    assert behind.sum() > 20


def test_a_narrow_beam_shell_starts_far_from_the_target(cell_world):
    from vistamp_ros.geometry.primitives import FieldOfView
    from vistamp_ros.planning.world import World

    narrow = World(cell_world.robot, cell_world.scene, FieldOfView.from_aperture_deg(10.0, cell_world.fov.range),
                   fast=cell_world.fast, exact=cell_world.exact, occluder=cell_world.occluder)
    from vistamp_ros.visibility.fov import aimed_distance_bounds

    target = Sphere(np.array([0.3, 0.55, 0.35]), 0.08)
    query = make_query(narrow, target=target, seed=2)
    d_lo, _ = aimed_distance_bounds(0.08, narrow.fov, query.goal.threshold)
    p = shell_positions(query, 2000)
    assert d_lo > 0.75 * 0.08 / np.sin(np.radians(5.0))  # ~0.8 of the whole-ball distance, 0.7 m
    assert len(p) and np.linalg.norm(p - target.center, axis=1).min() >= d_lo - 1e-9


def test_an_attempt_gives_a_valid_state_that_sees_the_target_or_nothing(cell_world):
    rng_targets = [Sphere(np.array([x, 0.6, z]), 0.05) for x in (-0.4, 0.0, 0.4) for z in (0.2, 0.6)]
    found = []
    for k, target in enumerate(rng_targets):
        query = make_query(cell_world, target=target, seed=k, deadline=time.perf_counter() + 10)
        for _ in range(20):
            goal = shell_goal_attempt(query, ShellGoals())
            if goal is None:
                continue
            found.append(k)
            assert query.valid(goal) and query.sees(goal)
    assert len(found) >= 12 and len(set(found)) >= 4  # ~1 attempt in 5 succeeds on these shelves


def test_nothing_is_drawn_when_the_shell_is_empty(cell_world):
    huge = Sphere(np.array([0.3, 0.55, 0.35]), cell_world.fov.range)  # r / sin(theta) > range - r
    query = make_query(cell_world, target=huge, seed=0)
    assert len(shell_positions(query, 100)) == 0 and shell_goal_attempt(query) is None
