"""The query's direct start-to-goal connection (roadmap_search.connect_start_to_goal) and FOV-PRM's start goal
(fov_prm.start_goal first in the sampler), on the real UR5 cell and double room."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.fov_prm import FOVPRMOptions, start_goal, vi_tree_goal_sampler
from vistamp_ros.planning.fov_rrt import FOVRRTOptions
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_search import RoadmapOptions, add_states, connect_start_to_goal
from vistamp_ros.planning.vi_tree import VITreeOptions, build_vi_tree
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

ALPHA = 0.75


@pytest.fixture(scope="module")
def cell() -> PlanningContext:
    return PlanningContext(load_robot("ur5_fixed"), load_scene("ur5_cell"))


def _valid(ctx, rng, n):
    out = []
    while len(out) < n:
        Q = ctx.sample(rng, 64)
        out.extend(Q[ctx.valid_many(Q)])
    return np.asarray(out[:n])


def _blocked_pairs(ctx, rng, n):
    """Valid (start, goal) pairs a joint-space step of ~1 rad apart whose straight edge collides: only a detour
    joins them (as a start and its VisIK goal, which is near it in C-space)."""
    pairs = []
    while len(pairs) < n:
        a = _valid(ctx, rng, 1)[0]
        b = np.clip(a + rng.normal(0.0, 0.6, a.shape), ctx.lower, ctx.upper)
        if ctx.valid(b) and not ctx.edge_valid(a, b):
            pairs.append((a, b))
    return pairs


def test_direct_connection_joins_start_and_goal_through_checked_states(cell):
    rng = np.random.default_rng(11)
    options = RoadmapOptions()
    joined = 0
    for a, b in _blocked_pairs(cell, rng, 8):
        roadmap = Roadmap(cell.robot.dof, cell.robot.joint_weights)
        s, g = (int(i) for i in add_states(cell, roadmap, np.stack([a, b])))
        tried: set[int] = set()
        ok = connect_start_to_goal(cell, roadmap, s, [g], tried, options, np.random.default_rng(1))
        assert tried == {g}
        assert ok == roadmap.connected(s, g)
        if not ok:
            assert roadmap.n_edges == 0
            continue
        joined += 1
        path, _ = roadmap.shortest_path(s, np.array([g]))
        states = roadmap.nodes[path]
        np.testing.assert_array_equal(states[0], a)
        np.testing.assert_array_equal(states[-1], b)
        assert len(states) > 2  # the straight edge collides, so the connection detours
        assert all(cell.valid(q) for q in states)
        assert all(cell.edge_valid(p, q) for p, q in zip(states[:-1], states[1:]))
        # a goal already tried (or joined) is not tried again
        n = roadmap.n_nodes
        assert not connect_start_to_goal(cell, roadmap, s, [g], tried, options, np.random.default_rng(1))
        assert roadmap.n_nodes == n
    assert joined >= 3


def test_direct_connection_respects_its_budget_and_the_base(cell):
    rng = np.random.default_rng(12)
    a, b = _blocked_pairs(cell, rng, 1)[0]
    roadmap = Roadmap(cell.robot.dof, cell.robot.joint_weights)
    s, g = (int(i) for i in add_states(cell, roadmap, np.stack([a, b])))
    off = RoadmapOptions(direct_rrt_nodes=0)
    assert not connect_start_to_goal(cell, roadmap, s, [g], set(), off, rng) and roadmap.n_nodes == 2
    full = RoadmapOptions(direct_goals=1)
    assert not connect_start_to_goal(cell, roadmap, s, [g], {99}, full, rng) and roadmap.n_nodes == 2
    # a mobile robot's goal on another base is no candidate (the RRT moves only the arm)
    mobile = PlanningContext(load_robot("ur5_mobile"), load_scene("double_room"))
    q_s = np.array([3.6, 0.0, 0.0, *mobile.robot.stow_arm])
    q_g = q_s.copy()
    q_g[0] += 0.5
    roadmap = Roadmap(mobile.robot.dof, mobile.robot.joint_weights)
    s, g = (int(i) for i in add_states(mobile, roadmap, np.stack([q_s, q_g])))
    tried: set[int] = set()
    assert not connect_start_to_goal(mobile, roadmap, s, [g], tried, RoadmapOptions(), rng) and not tried


def test_fov_prm_sampler_puts_the_start_goal_first(cell):
    tree = build_vi_tree(cell.scene, cell.occluder, VITreeOptions())
    rng = np.random.default_rng(13)
    checked = 0
    for start in _valid(cell, rng, 40):
        apex, axis = cell.beams(start[None])
        target = Sphere(apex[0] + 0.8 * axis[0], 0.06)  # in front of the beam: the start has a line of sight
        want = start_goal(cell, start, target, ALPHA, np.random.default_rng(5), FOVRRTOptions())
        if want is None:
            continue
        got = vi_tree_goal_sampler(tree, FOVPRMOptions(), start)(cell, target, ALPHA, np.random.default_rng(5))
        np.testing.assert_array_equal(got[0], want)
        assert cell.valid(got[0]) and cell.sees(got[0], target, ALPHA)
        again = vi_tree_goal_sampler(tree, FOVPRMOptions(start_goal=None), start)(
            cell, target, ALPHA, np.random.default_rng(5))
        assert len(got) >= 1 and not any(np.array_equal(q, want) for q in again)
        checked += 1
        if checked >= 4:
            break
    assert checked >= 2
