"""The roadmap search's extensions (roadmap_steps.py): retraction to the stow slice, the reachable-base mask, the
direct start-to-goal connection; on the real UR5 cell_world and double room."""

from __future__ import annotations

import numpy as np

from vistamp_ros.planning.retract import first_free_chain
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_connect import ConnectOptions, add_states
from vistamp_ros.planning.roadmap_steps import (DirectConnect, ReachableBases, Retraction, connect_retracted,
                                                connect_start_to_goal, join_stow_slice, reachable_bases)

from .conftest import make_query, valid_states
from .test_retract import random_valid


def test_connect_retracted_links_a_node_to_the_stow_slice(mobile_world):
    rng = np.random.default_rng(5)
    rm = Roadmap(mobile_world.robot.dof, mobile_world.robot.joint_weights)
    query = make_query(mobile_world)
    q = next(x for x in random_valid(mobile_world, rng, 20) if first_free_chain(query, x) is not None)
    i = int(rm.add_nodes(q[None])[0])
    connect_retracted(query, rm, [i], Retraction(), ConnectOptions())  # adds the twin (straight edge or chain)
    twin_id = int(np.flatnonzero(np.all(rm.nodes == mobile_world.retracted(q), axis=1))[0])
    assert rm.connected(i, twin_id)
    n = rm.n_nodes
    assert connect_retracted(query, rm, [i], Retraction(), ConnectOptions()) == 0 and rm.n_nodes == n  # joined


def test_join_stow_slice_retracts_the_start_component_until_it_holds_a_slice_node(mobile_world):
    rng = np.random.default_rng(6)
    query = make_query(mobile_world)
    states = [x for x in random_valid(mobile_world, rng, 30) if first_free_chain(query, x) is not None][:4]
    rm = Roadmap(mobile_world.robot.dof, mobile_world.robot.joint_weights)
    ids = rm.add_nodes(np.asarray(states))
    for i in ids[1:]:
        rm.add_edge(int(ids[0]), int(i))
    tried = {int(ids[0])}
    join_stow_slice(query, rm, int(ids[0]), tried, Retraction(per_iteration=2), ConnectOptions())
    d = rm.distance(rm.nodes[ids[1:]], rm.nodes[ids[0]])
    assert tried == {int(ids[0]), *(int(i) for i in ids[1:][np.argsort(d)[:2]])}  # the two nearest others
    in_slice = np.all(rm.nodes[:, 3:] == mobile_world.robot.stow_arm, axis=1)
    labels = rm.component_labels()
    assert np.any(in_slice & (labels == labels[ids[0]]))
    n = rm.n_nodes
    join_stow_slice(query, rm, int(ids[0]), tried, Retraction(per_iteration=2), ConnectOptions())
    assert rm.n_nodes == n  # the component holds a slice node now: nothing more to do


def test_reachable_bases_mask_follows_the_start_component(mobile_world, cell_world):
    rm = Roadmap(mobile_world.robot.dof, mobile_world.robot.joint_weights)
    arm = mobile_world.robot.stow_arm
    a = rm.add_nodes(np.array([[3.6, 0.0, 0.0, *arm], [3.6, 1.0, 0.0, *arm], [-3.6, 0.0, 0.0, *arm]]))
    rm.add_edge(int(a[0]), int(a[1]))
    ok = reachable_bases(make_query(mobile_world), rm, int(a[0]), ReachableBases(0.25))
    bases = np.array([[3.62, 0.05, 1.0], [3.9, 1.2, 0.0], [-3.6, 0.0, 0.0], [0.0, 0.0, 0.0], [3.6, 2.0, 0.0]])
    np.testing.assert_array_equal(ok(bases), [True, True, False, False, False])
    assert reachable_bases(make_query(cell_world), Roadmap(6), 0, ReachableBases()) is None


def _blocked_pairs(world, rng, n):
    """Valid (start, goal) pairs a joint-space step of ~1 rad apart whose straight edge collides: only a detour
    joins them (as a start and its VisIK goal, which is near it in C-space)."""
    query = make_query(world)
    pairs = []
    while len(pairs) < n:
        a = valid_states(world, rng, 1)[0]
        b = np.clip(a + rng.normal(0.0, 0.6, a.shape), world.lower, world.upper)
        if query.valid(b) and not query.edge_valid(a, b):
            pairs.append((a, b))
    return pairs


def test_direct_connection_joins_start_and_goal_through_checked_states(cell_world):
    rng = np.random.default_rng(11)
    joined = 0
    for a, b in _blocked_pairs(cell_world, rng, 8):
        query = make_query(cell_world, start=a, seed=1)
        roadmap = Roadmap(cell_world.robot.dof, cell_world.robot.joint_weights)
        s, g = (int(i) for i in add_states(query, roadmap, np.stack([a, b])))
        tried: set[int] = set()
        ok = connect_start_to_goal(query, roadmap, s, [g], tried, DirectConnect())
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
        assert all(query.valid(q) for q in states)
        assert all(query.edge_valid(p, q) for p, q in zip(states[:-1], states[1:]))
        # a goal already tried (or joined) is not tried again
        n = roadmap.n_nodes
        assert not connect_start_to_goal(query, roadmap, s, [g], tried, DirectConnect())
        assert roadmap.n_nodes == n
    assert joined >= 3


def test_direct_connection_respects_its_budget_and_the_base(cell_world, mobile_world):
    rng = np.random.default_rng(12)
    a, b = _blocked_pairs(cell_world, rng, 1)[0]
    query = make_query(cell_world, start=a)
    roadmap = Roadmap(cell_world.robot.dof, cell_world.robot.joint_weights)
    s, g = (int(i) for i in add_states(query, roadmap, np.stack([a, b])))
    off = DirectConnect(rrt_nodes=0)
    assert not connect_start_to_goal(query, roadmap, s, [g], set(), off) and roadmap.n_nodes == 2
    assert not connect_start_to_goal(query, roadmap, s, [g], {99}, DirectConnect(goals=1)) and roadmap.n_nodes == 2
    # a mobile_world robot's goal on another base is no candidate (the RRT moves only the arm)
    q_s = np.array([3.6, 0.0, 0.0, *mobile_world.robot.stow_arm])
    q_g = q_s.copy()
    q_g[0] += 0.5
    mq = make_query(mobile_world, start=q_s)
    roadmap = Roadmap(mobile_world.robot.dof, mobile_world.robot.joint_weights)
    s, g = (int(i) for i in add_states(mq, roadmap, np.stack([q_s, q_g])))
    tried: set[int] = set()
    assert not connect_start_to_goal(mq, roadmap, s, [g], tried, DirectConnect()) and not tried


def _shoulder_wound_query(mobile_world):
    """A start with the shoulder lift near -2 pi, unwound as the session does: (corridor start, unwinding, start,
    the query confined to the start's joint box)."""
    from vistamp_ros.benchmark.problems import shoulder_wound_start
    from vistamp_ros.planning.unwinding import unwinding

    corridor = np.array(next(iter(mobile_world.scene.start_states.values())).q, dtype=float)
    wound = shoulder_wound_start(mobile_world.robot, corridor, mobile_world.exact, np.random.default_rng(4))
    unwind = unwinding(mobile_world.robot, wound)
    start = wound - unwind.offset
    query = make_query(mobile_world, start=start, seed=3).from_start(start, arm_window=unwind.arm_window,
                                                                       node_ok=unwind.box)
    return corridor, unwind, start, query


def test_a_wound_start_escapes_by_a_tree_inside_its_joint_box(mobile_world):
    """A shoulder lift near -2 pi: the start's box is a thin slab. StartEscape grows a tree from the start inside
    the box; every tree node is a valid state in the box, every tree edge a checked motion, and the start's
    component grows with it; off (escape_nodes=0) or for a start in the stow pose's winding nothing is added."""
    from vistamp_ros.planning.roadmap_steps import StartEscape

    robot = mobile_world.robot
    corridor, unwind, start, query = _shoulder_wound_query(mobile_world)
    rm = Roadmap(robot.dof, robot.joint_weights)
    s = int(add_states(query, rm, start[None])[0])
    escape = StartEscape(query, rm, s)
    for _ in range(3):
        escape.grow(query, rm, s, DirectConnect(escape_nodes=60), ConnectOptions())
    tree_ids = np.asarray(escape.ids)
    assert query.valid(start) and len(tree_ids) > 20 and rm.n_nodes == len(tree_ids)  # only the tree's nodes
    nodes = rm.nodes[tree_ids]
    assert np.all(unwind.box(nodes)) and np.all(query.valid_many(nodes[1:]))
    assert len({int(x) for x in rm.component_labels()[tree_ids]}) == 1  # one component, the start's
    u, v, _ = rm.edges
    assert len(u) >= len(tree_ids) - 1
    for a, b in zip(u[:40], v[:40]):
        assert query.edge_valid(rm.nodes[a], rm.nodes[b])
    off = StartEscape(query, rm, s)
    off.grow(query, rm, s, DirectConnect(escape_nodes=0), ConnectOptions())
    assert off.ids == [s]
    plain = make_query(mobile_world, start=corridor)
    rm2 = Roadmap(robot.dof, robot.joint_weights)
    s2 = int(add_states(plain, rm2, corridor[None])[0])
    StartEscape(plain, rm2, s2).grow(plain, rm2, s2, DirectConnect(), ConnectOptions())
    assert rm2.n_nodes == 1  # no joint box: the start is joined by the roadmap's own means


def test_a_wound_start_escapes_even_when_a_warm_roadmap_joins_it_outside_its_box(mobile_world):
    """A warm roadmap: the wound start has an edge to a large component that lies outside its joint box, so the
    union-find component is big and holds the goal. Inside the box the start reaches nothing, so StartEscape still
    grows its tree and the direct connection still tries that goal; k-nearest edges between two nodes of the box
    are not skipped for being in one component."""
    from vistamp_ros.planning.roadmap_steps import StartEscape

    robot = mobile_world.robot
    corridor, unwind, start, query = _shoulder_wound_query(mobile_world)
    assert query.confined and not make_query(mobile_world, start=corridor).confined
    rm = Roadmap(robot.dof, robot.joint_weights)
    s = int(add_states(query, rm, start[None])[0])
    outside = np.repeat(mobile_world.retracted(start)[None], 600, axis=0)
    outside[:, 0] += np.linspace(0.0, 0.5, 600)  # a chain of stow-pose states: outside the box
    assert not np.any(unwind.box(outside))
    chain = rm.add_nodes(outside)
    rm.add_edge(s, int(chain[0]))
    for a, b in zip(chain[:-1], chain[1:]):
        rm.add_edge(int(a), int(b))
    goal = start.copy()
    goal[robot.n_base + 5] += 0.3 if goal[robot.n_base + 5] < 0 else -0.3  # the last wrist joint turned
    assert query.valid(goal) and unwind.box(goal[None])[0]  # in the box, on the start's base
    g = int(add_states(query, rm, goal[None])[0])
    rm.add_edge(int(chain[-1]), g)  # joined to the chain's far end only
    assert rm.connected(s, g) and not rm.reachable(s, unwind.box)[g]
    escape = StartEscape(query, rm, s)
    escape.grow(query, rm, s, DirectConnect(escape_nodes=30, escape_goals=0), ConnectOptions())
    assert len(escape.ids) > 5  # the 601-node component did not stop it
    n_tree = rm.n_nodes
    tried: set[int] = set()
    if not rm.reachable(s, unwind.box)[g]:
        assert connect_start_to_goal(query, rm, s, [g], tried, DirectConnect()) and tried == {g}
        assert rm.reachable(s, unwind.box)[g] and rm.n_nodes >= n_tree
    box_nodes = np.flatnonzero(unwind.box(rm.nodes))
    u, v, _ = rm.edges
    in_box_edges = np.isin(u, box_nodes) & np.isin(v, box_nodes)
    assert np.count_nonzero(in_box_edges) > len(escape.ids)  # tree edges plus k-nearest ones inside the box
