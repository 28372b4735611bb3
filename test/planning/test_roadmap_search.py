"""The roadmap search loop (roadmap_search.py): the stored-FOV scan, and the loop with and without extensions."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_connect import add_states
from vistamp_ros.planning.roadmap_search import RoadmapOptions, goals_among, scan_stored_fovs, search_roadmap
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.world import World
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

from .conftest import make_query
from .test_retract import random_valid


def test_stored_fov_scan_takes_the_nearest_goals_of_the_start_component(mobile_world):
    """The scan returns at most ``scan_goals`` goals, all seeing the target on the exact test, all in the start's
    component and accepted by ``node_ok``, nearest to the start first."""
    rng = np.random.default_rng(31)
    roadmap = Roadmap(mobile_world.robot.dof, mobile_world.robot.joint_weights)
    states = random_valid(mobile_world, rng, 400)
    query = make_query(mobile_world)
    ids = add_states(query, roadmap, states)
    for i in ids[1:]:  # one component: a star around node 0 (edges are not checked: only the scan is tested)
        roadmap.add_edge(int(ids[0]), int(i))
    apex, axis = roadmap.apex[ids[5]], roadmap.axis[ids[5]]
    target = Sphere(apex + 1.2 * axis, 0.05)  # seen at least by node 5, unless occluded
    query = make_query(mobile_world, target=target)
    seeing = [int(i) for i in ids if query.goal.exact_fraction(mobile_world.beam(roadmap.nodes[i])) >= 0.75]
    assert len(seeing) >= 1
    options = replace(RoadmapOptions(), scan_goals=3)
    s = int(ids[0])
    got = scan_stored_fovs(query, roadmap, s, options)
    assert 1 <= len(got) <= 3 and set(got) <= set(seeing)
    d_got = roadmap.distance(roadmap.nodes[got], roadmap.nodes[s])
    assert np.all(np.diff(d_got) >= 0), "nearest to the start first"
    for i in seeing:  # no goal that passes the scan's filters is skipped for a farther one
        nearer = roadmap.distance(roadmap.nodes[[i]], roadmap.nodes[s])[0] < d_got[-1]
        if nearer and len(goals_among(query, roadmap, np.array([i]), 1)):
            assert i in got
    banned = set(got)
    query.node_ok = lambda Q: ~np.any(np.all(Q[:, None] == roadmap.nodes[list(banned)][None], axis=2), axis=1)
    kept = scan_stored_fovs(query, roadmap, s, options)
    assert not set(kept) & banned and set(kept) <= set(seeing)
    others = [i for i in seeing if i not in banned and len(goals_among(query, roadmap, np.array([i]), 1))]
    assert (1 <= len(kept) <= 3) if others else not kept


def test_paper_loop_answers_from_a_sampled_goal_and_times_out_without_one():
    """All extensions off (``RoadmapOptions()``): the fixed arm in the cell reaches a goal state the sampler hands
    it; a sampler that finds nothing ends in TIMED_OUT at the deadline, saying how many goals it had."""
    import time

    mobile_world = World(load_robot("ur5_fixed"), load_scene("ur5_cell"))
    rng = np.random.default_rng(2)
    start = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
    while True:  # a goal state: any valid state, and the target in front of its beam
        goal = mobile_world.sample(rng, 1)[0]
        if mobile_world.fast.state_valid(goal):
            apex, axis = mobile_world.beams(goal[None])
            target = Sphere(apex[0] + 0.9 * axis[0], 0.05)
            if make_query(mobile_world, target=target).sees(goal):
                break
    roadmap = Roadmap(mobile_world.robot.dof, mobile_world.robot.joint_weights)
    query = make_query(mobile_world, start=start, target=target, seed=3, deadline=time.perf_counter() + 30)
    outcome = search_roadmap(query, roadmap, RoadmapOptions(), lambda q, base_ok: goal[None])
    assert outcome.status == Status.SUCCESS
    np.testing.assert_array_equal(outcome.path[0], start)
    np.testing.assert_array_equal(outcome.path[-1], goal)
    assert all(query.edge_valid(a, b) for a, b in zip(outcome.path[:-1], outcome.path[1:]))
    empty = make_query(mobile_world, start=start, target=Sphere(np.array([5.0, 5.0, 5.0]), 0.05),
                       deadline=time.perf_counter() + 0.3)
    failed = search_roadmap(empty, Roadmap(mobile_world.robot.dof, mobile_world.robot.joint_weights), RoadmapOptions(),
                            lambda q, base_ok: np.zeros((0, 6)))
    assert failed.status == Status.TIMED_OUT and "0 goal states found" in failed.message
    assert failed.stats["iterations"] >= 1
