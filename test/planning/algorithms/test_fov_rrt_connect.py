"""FOV-RRT-Connect (fov_rrt_connect.py): goal trees rooted at VisIK goals, met by the start tree along checked
edges; the joined path runs start -> meeting node -> a goal root."""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms.fov_rrt_connect import _join, plan_fov_rrt_connect
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.tree import SearchTree

from ..conftest import assert_checked_path, make_query

# a start in the south corridor and a ball in the first east container, 15 cm below its rim (test_session's)
DOOR_START = np.array([-1.125, -3.2, np.pi / 2, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])


def test_the_joined_path_runs_from_the_start_through_the_meeting_node_to_a_goal_root():
    w = np.ones(2)
    start_tree = SearchTree(np.array([0.0, 0.0]), w)
    a = start_tree.add(np.array([1.0, 0.0]), 0)
    goals = SearchTree(np.array([5.0, 5.0]), w)
    goals.add(np.array([3.0, 0.0]), -1)  # a second goal root
    b = goals.add(np.array([2.0, 0.0]), 1)
    meet = start_tree.add(np.array([2.0, 0.0]), a)
    np.testing.assert_array_equal(_join(start_tree, meet, goals, b), [[0, 0], [1, 0], [2, 0], [3, 0]])


def test_it_reaches_a_seeing_state_along_checked_edges_and_is_seeded(mobile_world):
    solved = 0
    for k, (start, center) in enumerate(((np.array([3.6, 0.0, 0.0, *mobile_world.robot.stow_arm]), [4.5, 1.0, 1.0]),
                                         (DOOR_START, [-0.31, -1.85, 0.85]))):
        target = Sphere(np.array(center), 0.08)
        query = make_query(mobile_world, start=start, target=target, seed=k, deadline=time.perf_counter() + 20)
        outcome = plan_fov_rrt_connect(query)
        if outcome.status != Status.SUCCESS:
            continue
        solved += 1
        assert_checked_path(query, outcome.path, start)
        assert {"tree_nodes", "goal_tree_nodes", "goal_roots", "vis_ik_calls"} <= set(outcome.stats)
        again = plan_fov_rrt_connect(make_query(mobile_world, start=start, target=target, seed=k,
                                                deadline=time.perf_counter() + 20))
        np.testing.assert_array_equal(again.path, outcome.path)  # same seed, same plan
    assert solved == 2


def test_it_times_out_saying_what_it_grew(mobile_world):
    start = np.array([3.6, 0.0, 0.0, *mobile_world.robot.stow_arm])
    query = make_query(mobile_world, start=start, target=Sphere(np.array([0.0, 0.0, 1.2]), 0.6),
                       deadline=time.perf_counter() + 0.3)
    outcome = plan_fov_rrt_connect(query)
    assert outcome.status == Status.TIMED_OUT and "goal trees" in outcome.message and "VisIK calls" in outcome.message


def test_shell_goals_root_goal_trees_where_the_start_tree_has_no_line_of_sight(mobile_world):
    """A ball deep in a door-room container (the corridor start sees nothing of it): the distance-shell goals give
    the goal trees their roots; without them (``shell_goals=None``) no shell attempt is made at all."""
    from dataclasses import replace

    from vistamp_ros.planning.algorithms.fov_rrt_connect import FOVRRTConnectOptions

    target = Sphere(np.array([-0.31, -1.85, 0.85]), 0.08)
    query = make_query(mobile_world, start=DOOR_START, target=target, seed=3, deadline=time.perf_counter() + 20)
    outcome = plan_fov_rrt_connect(query)
    assert outcome.status == Status.SUCCESS
    assert_checked_path(query, outcome.path, DOOR_START)
    st = outcome.stats
    assert st["shell_attempts"] >= 1
    # OMPL RRTConnect's rule once a goal tree exists: a new attempt only while fewer were made than half its nodes
    assert st["shell_attempts"] <= max(st["shell_attempts_first_root"], st["goal_tree_nodes"] // 2 + 1)
    off = replace(FOVRRTConnectOptions(), shell_goals=None)
    quick = make_query(mobile_world, start=DOOR_START, target=target, seed=3, deadline=time.perf_counter() + 0.5)
    assert plan_fov_rrt_connect(quick, off).stats["shell_attempts"] == 0


def test_samples_stay_in_a_wound_starts_joint_box_and_a_share_folds_the_arm(mobile_world):
    """A wound start's search is confined to ``query.node_ok`` (its path is shifted back by whole turns): every
    sample lies in that box, and with ``stow`` about its share of them has the arm at the stow pose."""
    from vistamp_ros.planning.algorithms.fov_rrt_connect import StowFolding, _sampler
    from vistamp_ros.planning.roadmap import JointBox

    robot = mobile_world.robot
    lo, hi = mobile_world.sample_lower.copy(), mobile_world.sample_upper.copy()
    lo[robot.n_base:], hi[robot.n_base:] = -np.pi, np.pi  # one winding of every arm joint
    start = np.array([3.6, 0.0, 0.0, *robot.stow_arm])
    query = make_query(mobile_world, start=start, target=Sphere(np.array([4.5, 1.0, 1.0]), 0.08))
    boxed = query.from_start(start, node_ok=JointBox(lo, hi))
    q = _sampler(boxed, 0.25, StowFolding(sample_share=0.3))(4000)
    assert np.all(JointBox(lo, hi)(q))
    stowed = np.all(q[:, robot.n_base:] == robot.stow_arm, axis=1)
    assert 0.3 <= stowed.mean() <= 0.55  # 0.3 folded, plus the start's arm (the stow pose here) in 0.25 of the rest
    free = _sampler(query, 0.0, None)(4000)
    assert not np.all(JointBox(lo, hi)(free))  # without the box, samples cover the whole limits
