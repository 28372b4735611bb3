"""The OMPL peers as planners of the session (planning/baselines/ompl_rrtconnect.py): RRTConnect with goals drawn
while it grows, the range of their options, wound starts unwound, every plan verified exactly."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from vistamp_ros.benchmark.problems import generate_sim_problems
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.baselines.ompl_rrtconnect import OMPLOptions
from vistamp_ros.planning.session import PlanningSession, SessionOptions
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import verify_plan
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

pytest.importorskip("ompl")

CORRIDOR = np.array([3.6, 0.0, np.pi, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])
PEERS = ("ompl_rrtconnect", "ompl_ours", "ompl_shell")


@pytest.mark.parametrize("peer", PEERS)
def test_plans_the_tiny_trials_verified_with_the_range_given(tmp_path, peer):
    scene = load_scene("tiny")
    robot = load_robot(scene.default_robot)
    options = replace(SessionOptions(), **{peer: OMPLOptions(range=0.9)})
    session = PlanningSession(robot, scene, cache_dir=tmp_path, options=options)
    solved = 0
    for trial in generate_sim_problems(robot, scene, 3, 0).trials:
        result = session.plan(trial.start_rrt, trial.target, peer, 0.75, 10.0, seed=trial.index)
        if result.status != Status.SUCCESS:
            assert result.status in (Status.TIMED_OUT, Status.TARGET_NOT_VISIBLE), result.message
            continue
        assert result.stats["range"] == pytest.approx(0.9) and result.stats["goal_attempts"] >= 1
        assert 1 <= result.stats["goal_states"] <= result.stats["goal_attempts"]
        assert 0.0 <= result.stats["time_goal_sampling"] <= result.planning_time
        solved += 1
        np.testing.assert_allclose(result.path[0], trial.start_rrt, atol=1e-9)
        verdict = verify_plan(robot, scene, session.world.exact, result.path, trial.target, 0.75, session.fov)
        assert verdict.ok and result.visible_fraction >= 0.75
    assert solved >= 2


def test_the_session_default_ranges_are_the_measured_ones(tmp_path):
    scene = load_scene("tiny")
    session = PlanningSession(load_robot(scene.default_robot), scene, cache_dir=tmp_path)
    trial = generate_sim_problems(session.robot, scene, 1, 0).trials[0]
    ranges = {peer: session.plan(trial.start_rrt, trial.target, peer, 0.75, 10.0, seed=0).stats.get("range")
              for peer in PEERS}
    assert ranges == {"ompl_rrtconnect": 1.5, "ompl_ours": 0.75, "ompl_shell": 0.75}


def test_a_wound_start_is_searched_unwound_and_the_path_shifted_back():
    """Pan and wrist 3 a turn away from the stow pose's winding: the session searches from the unwound copy and
    returns a verified path from the start as given, within the limits."""
    session = PlanningSession(load_robot("ur5_mobile"), load_scene("double_room"))
    robot = session.robot
    wound = CORRIDOR.copy()
    wound[3], wound[8] = wound[3] - 2 * np.pi, wound[8] + 2 * np.pi
    target = Sphere(np.array([4.5, 1.0, 1.0]), 0.08)
    result = session.plan(wound, target, "ompl_rrtconnect", 0.75, 20.0, seed=3)
    assert result.status == Status.SUCCESS, result.message
    assert result.stats["unwound_joints"] == 2
    np.testing.assert_allclose(result.path[0], wound, atol=1e-9)
    assert np.all(robot.within_limits(result.path))
    verdict = verify_plan(robot, session.scene, session.world.exact, result.path, target, 0.75, session.fov)
    assert verdict.ok
