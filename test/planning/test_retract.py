"""Retraction to the stow slice, the reachable-base mask and the winding offset, on the real UR5 in double_room."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.retract import arm_connect, first_free_chain, retraction_chains
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_search import RoadmapOptions, connect_retracted, reachable_bases
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

TAU = 2.0 * np.pi


@pytest.fixture(scope="module")
def ctx() -> PlanningContext:
    return PlanningContext(load_robot("ur5_mobile"), load_scene("double_room"))


def _random_valid(ctx, rng, n):
    out = []
    while len(out) < n:
        Q = ctx.sample(rng, 64)
        Q[:, ctx.robot.n_base:] = rng.uniform(-np.pi, np.pi, (64, 6))  # arms away from the stow pose
        out.extend(Q[ctx.valid_many(Q)])
    return np.asarray(out[:n])


def test_chains_end_at_the_twin_and_keep_the_base(ctx):
    q = np.array([3.6, 0.0, 1.0, 0.5, -1.0, 1.0, -0.5, 0.3, 2.0])
    chains = retraction_chains(ctx, q)
    twin = ctx.retracted(q)
    assert len(chains) == 4
    np.testing.assert_array_equal(twin[:3], q[:3])
    np.testing.assert_array_equal(twin[3:], ctx.robot.stow_arm)
    for chain in chains:
        np.testing.assert_array_equal(chain[-1], twin)
        for v in chain:
            np.testing.assert_array_equal(v[:3], q[:3])
    # the staged chains move one joint group first: the via state has the group at the stow pose, the rest at q
    via = chains[1][0]
    np.testing.assert_array_equal(via[6:], ctx.robot.stow_arm[3:])
    np.testing.assert_array_equal(via[3:6], q[3:6])


def test_retractions_are_collision_free_and_deterministic(ctx):
    rng = np.random.default_rng(3)
    joined = 0
    for i, q in enumerate(_random_valid(ctx, rng, 12)):
        chain = first_free_chain(ctx, q)
        if chain is None:
            chain = arm_connect(ctx, q, ctx.retracted(q), np.random.default_rng(i), max_nodes=300)
            again = arm_connect(ctx, q, ctx.retracted(q), np.random.default_rng(i), max_nodes=300)
            assert (chain is None) == (again is None)
            if chain is not None:
                np.testing.assert_array_equal(np.asarray(chain), np.asarray(again))
        if chain is None:
            continue
        joined += 1
        states = [q, *chain]
        np.testing.assert_array_equal(states[-1], ctx.retracted(q))
        assert all(ctx.valid(v) for v in states)
        assert all(ctx.edge_valid(a, b) for a, b in zip(states[:-1], states[1:]))
        assert all(np.array_equal(v[:3], q[:3]) for v in states)  # the base never moves
    assert joined >= 6  # most random arms fold in place (measured 54 of 60 after unwinding)


def test_connect_retracted_links_a_node_to_the_stow_slice(ctx):
    rng = np.random.default_rng(5)
    rm = Roadmap(ctx.robot.dof, ctx.robot.joint_weights)
    q = next(x for x in _random_valid(ctx, rng, 20) if first_free_chain(ctx, x) is not None)
    i = int(rm.add_nodes(q[None])[0])
    assert connect_retracted(ctx, rm, [i], RoadmapOptions(retract_goals=False)) == 0 and rm.n_nodes == 1
    connect_retracted(ctx, rm, [i], RoadmapOptions())  # adds the twin (straight edge or chain)
    twin_id = int(np.flatnonzero(np.all(rm.nodes == ctx.retracted(q), axis=1))[0])
    assert rm.connected(i, twin_id)
    n = rm.n_nodes
    assert connect_retracted(ctx, rm, [i], RoadmapOptions()) == 0 and rm.n_nodes == n  # already joined


def test_reachable_bases_mask_follows_the_start_component(ctx):
    rm = Roadmap(ctx.robot.dof, ctx.robot.joint_weights)
    arm = ctx.robot.stow_arm
    a = rm.add_nodes(np.array([[3.6, 0.0, 0.0, *arm], [3.6, 1.0, 0.0, *arm], [-3.6, 0.0, 0.0, *arm]]))
    rm.add_edge(int(a[0]), int(a[1]))
    ok = reachable_bases(ctx, rm, int(a[0]), 0.25)
    bases = np.array([[3.62, 0.05, 1.0], [3.9, 1.2, 0.0], [-3.6, 0.0, 0.0], [0.0, 0.0, 0.0], [3.6, 2.0, 0.0]])
    np.testing.assert_array_equal(ok(bases), [True, True, False, False, False])
    fixed = PlanningContext(load_robot("ur5_fixed"), load_scene("ur5_cell"))
    assert reachable_bases(fixed, Roadmap(6), 0, 0.25) is None


def test_winding_offset_unwinds_the_shoulder_and_keeps_the_stow_copy_in_limits():
    robot = load_robot("ur5_mobile")
    q = np.array([1.0, 2.0, 0.5, 0.62, 5.77, -0.51, -2.37, 4.79, -0.65])
    off = robot.winding_offset(q)
    np.testing.assert_allclose(off[:4], 0.0)
    assert off[4] == pytest.approx(TAU)  # the shoulder lift's sheet: 5.77 is -0.51 one turn up
    assert off[7] == pytest.approx(TAU)  # wrist_2 4.79 is -1.49, nearer the stow pose's 0
    assert np.all(np.isclose(off / TAU, np.round(off / TAU)))
    assert robot.within_limits(q - off)
    stow = np.concatenate([q[:3], robot.stow_arm])
    assert robot.within_limits(stow + off)
    assert not np.any(robot.winding_offset(stow))
    # the fixed UR5 retracts to home (wrist_2 = -pi/2): unwinding wrist_2 = -5.0 to 1.28 would need home's copy
    # -pi/2 - 2 pi, outside the limits, so -5.0 keeps its winding
    fixed = load_robot("ur5_fixed")
    qf = np.array([0.0, -1.5708, 1.5708, -1.5708, -5.0, 0.0])
    assert fixed.winding_offset(qf)[4] == 0.0


def test_stored_fov_scan_takes_the_nearest_goals_of_the_start_component(ctx):
    """The scan returns at most ``scan_goals`` goals, all seeing the target on the exact test, all in the start's
    component and accepted by ``node_ok``, nearest to the start first."""
    from dataclasses import replace

    from vistamp_ros.planning.roadmap_search import add_states, goals_among, scan_stored_fovs
    from vistamp_ros.geometry.primitives import Sphere

    rng = np.random.default_rng(31)
    roadmap = Roadmap(ctx.robot.dof, ctx.robot.joint_weights)
    states = _random_valid(ctx, rng, 400)
    ids = add_states(ctx, roadmap, states)
    for i in ids[1:]:  # one component: a star around node 0 (edges are not checked: only the scan is tested)
        roadmap.add_edge(int(ids[0]), int(i))
    apex, axis = roadmap.apex[ids[5]], roadmap.axis[ids[5]]
    target = Sphere(apex + 1.2 * axis, 0.05)  # seen at least by node 5, unless occluded
    seeing = [int(i) for i in ids if ctx.exact_fraction(roadmap.nodes[i], target) >= 0.75]
    assert len(seeing) >= 1
    options = replace(RoadmapOptions(), scan_goals=3)
    got = scan_stored_fovs(ctx, roadmap, int(ids[0]), target, 0.75, options)
    assert 1 <= len(got) <= 3 and set(got) <= set(seeing)
    d_got = roadmap.distance(roadmap.nodes[got], roadmap.nodes[ids[0]])
    assert np.all(np.diff(d_got) >= 0), "nearest to the start first"
    for i in seeing:  # no goal that passes the scan's filters is skipped for a farther one
        nearer = roadmap.distance(roadmap.nodes[[i]], roadmap.nodes[ids[0]])[0] < d_got[-1]
        if nearer and len(goals_among(ctx, roadmap, np.array([i]), target, 0.75, 1)):
            assert i in got
    banned = set(got)
    kept = scan_stored_fovs(ctx, roadmap, int(ids[0]), target, 0.75, options,
                            node_ok=lambda Q: ~np.any(np.all(Q[:, None] == roadmap.nodes[list(banned)][None], axis=2),
                                                      axis=1))
    assert not set(kept) & banned and set(kept) <= set(seeing)
    others = [i for i in seeing if i not in banned and len(goals_among(ctx, roadmap, np.array([i]), target, 0.75, 1))]
    assert (1 <= len(kept) <= 3) if others else not kept
