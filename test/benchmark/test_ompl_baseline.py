"""OMPL without the paper (benchmark/ompl_baseline.py): goals drawn one attempt at a time while RRTConnect grows,
accepted at our planners' threshold, on bases the mobile robot can drive to; plans verified exactly."""

from __future__ import annotations

import time

import numpy as np
import pytest

pytest.importorskip("ompl")

from vistamp_ros.benchmark.ompl_baseline import OMPLRRTConnect, RejectionGoalSampler
from vistamp_ros.benchmark.ompl_samplers import OMPLWithOurSamplers, OMPLWithShellGoals
from vistamp_ros.benchmark.problems import generate_sim_problems
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import verify_plan
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

CORRIDOR = np.array([3.6, 0.0, np.pi, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])


@pytest.fixture(scope="module")
def double_room():
    return PlanningSession(load_robot("ur5_mobile"), load_scene("double_room"))


def _query(session, target, seed=0):
    return Query.make(session.world, CORRIDOR, target, 0.75, np.random.default_rng(seed), time.perf_counter() + 30)


def test_goals_see_the_target_at_our_threshold_from_reachable_bases(double_room):
    target = Sphere(np.array([1.1, 0.0, 1.2]), 0.08)  # in the windows room, seen through an east window
    query = _query(double_room, target, seed=1)
    sampler = RejectionGoalSampler(query)
    goals = [g for g in (sampler.attempt() for _ in range(400)) if g is not None]
    assert len(goals) >= 3 and sampler.calls == 400 and sampler.goals == len(goals)
    goals = np.asarray(goals)
    assert np.all(query.valid_many(goals)) and np.all(sampler.base_ok(goals[:, :3]))
    inside_room = (goals[:, 0] > 0.1) & (goals[:, 0] < 2.25) & (np.abs(goals[:, 1]) < 2.25)
    assert not np.any(inside_room)  # every base outside the windows room, looking in through a window
    for g in goals:
        assert query.fraction(g) >= 0.75 and query.sees(g)  # query.sees: alpha + the planners' margin


@pytest.mark.parametrize("peer_class", [OMPLRRTConnect, OMPLWithOurSamplers, OMPLWithShellGoals])
def test_plans_the_tiny_trials_verified_with_the_range_given(tmp_path, peer_class):
    scene = load_scene("tiny")
    robot = load_robot(scene.default_robot)
    session = PlanningSession(robot, scene, cache_dir=tmp_path)
    peer = peer_class(session, range_=0.9)
    solved = 0
    for trial in generate_sim_problems(robot, scene, 3, 0).trials:
        result = peer.plan(trial.start_rrt, trial.target, 0.75, 10.0, seed=trial.index)
        assert result.stats["range"] == pytest.approx(0.9) and result.stats["goal_attempts"] >= 1
        assert result.stats["goals_found"] <= result.stats["goal_attempts"]
        assert 0.0 <= result.stats["time_goal_sampling"] <= result.planning_time
        if result.status != Status.SUCCESS:
            assert result.status == Status.TIMED_OUT, result.message
            continue
        solved += 1
        np.testing.assert_allclose(result.path[0], trial.start_rrt, atol=1e-9)
        verdict = verify_plan(robot, scene, session.world.exact, result.path, trial.target, 0.75, session.fov)
        assert verdict.ok and result.visible_fraction >= 0.75
    assert solved >= 2


def test_a_wound_start_is_searched_unwound_and_the_path_shifted_back(double_room):
    """Pan and wrist 3 a turn away from the stow pose's winding: the peer searches from the unwound copy (as the
    session does for our planners) and returns a verified path from the start as given, within the limits."""
    robot = double_room.robot
    wound = CORRIDOR.copy()
    wound[3], wound[8] = wound[3] - 2 * np.pi, wound[8] + 2 * np.pi
    target = Sphere(np.array([4.5, 1.0, 1.0]), 0.08)
    result = OMPLRRTConnect(double_room, range_=1.5).plan(wound, target, 0.75, 20.0, seed=3)
    assert result.status == Status.SUCCESS, result.message
    assert result.stats["unwound_joints"] == 2
    np.testing.assert_allclose(result.path[0], wound, atol=1e-9)
    assert np.all(robot.within_limits(result.path))
    verdict = verify_plan(robot, double_room.scene, double_room.world.exact, result.path, target, 0.75,
                          double_room.fov)
    assert verdict.ok
