"""Retraction: joining a state to its arm-folded twin (same base, arm at the robot's stow pose).

The PRM family samples half of its nodes in the *stow slice* (arm folded, base free: a 3-D roadmap of base
motions through corridors and doors). Starts and goals sit far from that slice in the arm's six joints, and goals
cluster (a goal's k nearest are mostly other goals), so k-nearest connection alone tends to leave them on islands.
Folding the arm in place is the connection a mobile manipulator usually has. Tried in order:

1. *chains*: straight to the twin; to the stow pose's 2 pi copy nearest the state, then turning the wound joints
   back in place; or one joint group first (the wrist; the shoulder lift and elbow, which raise the arm out of a
   bin or a window; everything but the pan) and the other joints after;
2. *arm RRT-Connect* (for the start, and a few goals per iteration): a bidirectional RRT between the state and its
   twin that samples only the arm joints, the base fixed, with a node budget (deterministic for a given generator).
"""

from __future__ import annotations

import numpy as np

from vistamp_ros.planning.query import Query
from vistamp_ros.planning.tree import SearchTree, extend
from vistamp_ros.planning.world import World

# Arm-joint groups moved first by the staged chains (indices into the arm's joints).
STAGES = ((3, 4, 5), (1, 2), (1, 2, 3, 4, 5))


def retraction_chains(world: World, q: np.ndarray) -> list[list[np.ndarray]]:
    """Via-state chains from ``q`` to ``world.retracted(q)``: straight, then staged. Empty without a stow pose."""
    r = world.retracted(q)
    if r is None:
        return []
    chains = [[r]]
    idx0 = world.robot.n_base
    # the stow pose's 2 pi copy nearest q (within the limits): fold there, then turn the wound joints in place
    tau = 2.0 * np.pi
    lo, hi = world.lower[idx0:], world.upper[idx0:]
    m = np.round((q[idx0:] - r[idx0:]) / tau)
    wound_arm = r[idx0:] + tau * m
    wound_arm = np.where((wound_arm >= lo) & (wound_arm <= hi), wound_arm, r[idx0:])
    if not np.array_equal(wound_arm, r[idx0:]):
        wound = r.copy()
        wound[idx0:] = wound_arm
        chains.append([wound, r])
    for group in STAGES:
        via = np.array(q, dtype=np.float64)
        idx = idx0 + np.asarray(group)
        via[idx] = r[idx]
        if not np.array_equal(via, q) and not np.array_equal(via, r):
            chains.append([via, r])
    return chains


def first_free_chain(query: Query, q: np.ndarray) -> list[np.ndarray] | None:
    """The first chain of ``retraction_chains`` whose via states and edges are all collision-free."""
    for chain in retraction_chains(query.world, q):
        states = [q, *chain]
        if all(query.valid(v) for v in chain) and all(query.edge_valid(a, b)
                                                       for a, b in zip(states[:-1], states[1:])):
            return chain
    return None


def arm_connect(query: Query, a: np.ndarray, b: np.ndarray, max_nodes: int = 300,
                max_extension: float = 0.5) -> list[np.ndarray] | None:
    """RRT-Connect (Kuffner & LaValle 2000) from ``a`` to ``b`` moving only the arm (both share the base).

    Returns the via states after ``a`` up to and including ``b``, or None when the two trees (``max_nodes`` in
    all) do not meet, or at the query's deadline. ``max_extension`` is in the robot's weighted metric. Arm samples
    stay in ``query.arm_window`` when the session has narrowed it (the start's winding). Draws from ``query.rng``.
    """
    world = query.world
    nb = world.robot.n_base
    lo, hi = (world.sample_lower[nb:], world.sample_upper[nb:]) if query.arm_window is None else query.arm_window
    tree_a = SearchTree(a, world.robot.joint_weights)
    trees = [tree_a, SearchTree(b, world.robot.joint_weights)]
    while trees[0].size + trees[1].size < max_nodes and not query.expired():
        q_rand = np.array(a, dtype=np.float64)
        q_rand[nb:] = query.rng.uniform(lo, hi)
        grown, other = trees
        new = extend(query, grown, q_rand, max_extension, greedy=False)
        if new is not None:
            reached = extend(query, other, grown.node(new), max_extension, greedy=True)
            if reached is not None and np.array_equal(other.node(reached), grown.node(new)):
                from_a = grown is tree_a
                pa = grown.path_to(new) if from_a else other.path_to(reached)
                pb = other.path_to(reached) if from_a else grown.path_to(new)
                return [*pa[1:], *pb[::-1][1:]]
        trees.reverse()
    return None
