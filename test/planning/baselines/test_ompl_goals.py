"""The OMPL peers' goal samplers (planning/baselines/ompl_goals.py): one bounded attempt per call, goals accepted at
our planners' threshold, on bases the mobile robot can drive to."""

from __future__ import annotations

import time

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms.fov_prm import start_goal
from vistamp_ros.planning.baselines.ompl_goals import RejectionGoalSampler, ShellGoalSampler
from vistamp_ros.planning.query import Query

pytest.importorskip("ompl")

CORRIDOR = np.array([3.6, 0.0, np.pi, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])


def _query(world, target, seed=0):
    return Query.make(world, CORRIDOR, target, 0.75, np.random.default_rng(seed), time.perf_counter() + 30)


def test_goals_see_the_target_at_our_threshold_from_reachable_bases(mobile_world):
    target = Sphere(np.array([1.1, 0.0, 1.2]), 0.08)  # in the windows room, seen through an east window
    query = _query(mobile_world, target, seed=1)
    sampler = RejectionGoalSampler(query)
    goals = [g for g in (sampler.attempt() for _ in range(400)) if g is not None]
    assert len(goals) >= 3 and sampler.calls == 400 and sampler.goals == len(goals)
    goals = np.asarray(goals)
    assert np.all(query.valid_many(goals)) and np.all(sampler.base_ok(goals[:, :3]))
    inside_room = (goals[:, 0] > 0.1) & (goals[:, 0] < 2.25) & (np.abs(goals[:, 1]) < 2.25)
    assert not np.any(inside_room)  # every base outside the windows room, looking in through a window
    for g in goals:
        assert query.fraction(g) >= 0.75 and query.sees(g)  # query.sees: alpha + the planners' margin


def test_fov_rrt_connects_goals_come_first_from_the_start_then_from_the_shell(mobile_world):
    """``ompl_shell``'s sampler: the first call is FOV-RRT's goal step at the start (the same state, same seed), the
    later ones distance-shell attempts; every goal is a valid state that sees the target, on a drivable base."""
    target = Sphere(np.array([4.5, 1.0, 1.0]), 0.08)  # in the corridor, in sight of the start
    sampler = ShellGoalSampler(_query(mobile_world, target, seed=4))
    first = sampler.attempt()
    expected = start_goal(_query(mobile_world, target, seed=4), sampler.options.start_goal)
    assert first is not None and expected is not None
    np.testing.assert_allclose(first, expected)
    goals = [g for g in (sampler.attempt() for _ in range(30)) if g is not None]
    assert sampler.calls == 31 and sampler.goals == len(goals) + 1 and len(goals) >= 3
    for g in goals:
        assert sampler.query.valid(g) and sampler.query.sees(g) and sampler.base_ok(g[None, :3])[0]
