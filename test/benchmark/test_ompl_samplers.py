"""OMPL's RRTConnect fed by our goal samplers (benchmark/ompl_samplers.py): goals drawn one attempt per sampleGoal
call while the trees grow, plans verified exactly, the attempt counts reported."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("ompl")

from vistamp_ros.benchmark.ompl_samplers import OMPLWithOurSamplers
from vistamp_ros.benchmark.problems import generate_sim_problems
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import verify_plan
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


def test_plans_the_tiny_benchmark_trials_and_verifies_them(tmp_path):
    scene = load_scene("tiny")
    robot = load_robot(scene.default_robot)
    session = PlanningSession(robot, scene, cache_dir=tmp_path)
    peer = OMPLWithOurSamplers(session)
    solved = 0
    for trial in generate_sim_problems(robot, scene, 3, 0).trials:
        result = peer.plan(trial.start_rrt, trial.target, 0.75, 10.0, seed=trial.index)
        assert result.stats["goal_attempts"] >= 1 and result.stats["goals_found"] <= result.stats["goal_attempts"]
        if result.status != Status.SUCCESS:
            assert result.status == Status.TIMED_OUT, result.message
            continue
        solved += 1
        np.testing.assert_allclose(result.path[0], trial.start_rrt, atol=1e-9)
        verdict = verify_plan(robot, scene, session.world.exact, result.path, trial.target, 0.75, session.fov)
        assert verdict.ok and result.visible_fraction >= 0.75
    assert solved >= 2


def test_the_range_given_is_the_range_used(tmp_path):
    scene = load_scene("tiny")
    peer = OMPLWithOurSamplers(PlanningSession(load_robot(scene.default_robot), scene, cache_dir=tmp_path), range_=0.7)
    trial = generate_sim_problems(peer.robot, scene, 1, 0).trials[0]
    result = peer.plan(trial.start_rrt, trial.target, 0.75, 10.0, seed=0)
    assert result.stats["range"] == pytest.approx(0.7)
