"""OMPL's RRTConnect fed by our goal samplers (benchmark/ompl_samplers.py); planning the tiny trials is tested with
the other peer in test_ompl_baseline.py."""

from __future__ import annotations

import pytest

pytest.importorskip("ompl")

import time

import numpy as np

from vistamp_ros.benchmark.ompl_samplers import OMPLWithOurSamplers, ShellGoalsAsOMPLSampler
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms.fov_prm import start_goal
from vistamp_ros.planning.query import Query
from vistamp_ros.benchmark.problems import generate_sim_problems
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


def test_the_range_given_is_the_range_used(tmp_path):
    scene = load_scene("tiny")
    peer = OMPLWithOurSamplers(PlanningSession(load_robot(scene.default_robot), scene, cache_dir=tmp_path), range_=0.7)
    trial = generate_sim_problems(peer.robot, scene, 1, 0).trials[0]
    result = peer.plan(trial.start_rrt, trial.target, 0.75, 10.0, seed=0)
    assert result.stats["range"] == pytest.approx(0.7)


def test_fov_rrt_connects_goals_come_first_from_the_start_then_from_the_shell():
    """``ompl_shell``'s sampler: the first call is FOV-RRT's goal step at the start (the same state, same seed), the
    later ones distance-shell attempts; every goal is a valid state that sees the target, on a drivable base."""
    session = PlanningSession(load_robot("ur5_mobile"), load_scene("double_room"))
    start = np.array([3.6, 0.0, np.pi, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])
    target = Sphere(np.array([4.5, 1.0, 1.0]), 0.08)  # in the corridor, in sight of the start

    def query(seed):
        return Query.make(session.world, start, target, 0.75, np.random.default_rng(seed), time.perf_counter() + 30)

    sampler = ShellGoalsAsOMPLSampler(query(4))
    first = sampler.attempt()
    expected = start_goal(query(4), sampler.options.start_goal)
    assert first is not None and expected is not None
    np.testing.assert_allclose(first, expected)
    goals = [g for g in (sampler.attempt() for _ in range(30)) if g is not None]
    assert sampler.calls == 31 and sampler.goals == len(goals) + 1 and len(goals) >= 3
    for g in goals:
        assert sampler.query.valid(g) and sampler.query.sees(g) and sampler.base_ok(g[None, :3])[0]
