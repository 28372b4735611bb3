"""OMPL's RRTConnect fed by our goal samplers (benchmark/ompl_samplers.py); planning the tiny trials is tested with
the other peer in test_ompl_baseline.py."""

from __future__ import annotations

import pytest

pytest.importorskip("ompl")

from vistamp_ros.benchmark.ompl_samplers import OMPLWithOurSamplers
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
