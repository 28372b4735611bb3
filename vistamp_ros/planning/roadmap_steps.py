"""Extensions of the roadmap search beyond the paper, each opted into by a planner in its ``RoadmapOptions``.

They exist for mobile manipulators (the robot yaml's ``arm.stow_pose``) and for young roadmaps; with all of them
off (``RoadmapOptions()``), ``roadmap_search.search_roadmap`` is the paper's loop.

* ``StowSlice``: a share of each batch keeps the arm at the stow pose, so that base motions (corridors, doors) are
  sampled in the 3-D slice where only the base moves instead of the 9-D space.
* ``Retraction``: the start and the goals are also joined to their retracted twin (same base, arm at the stow
  pose) by a straight or staged chain (``retract.first_free_chain``), else a small arm-only RRT-Connect. Goals
  cluster in C-space (their k nearest are mostly other goals), so k-nearest connection alone builds islands of
  goals; folding the arm in place is the edge a mobile manipulator's goal usually has to the rest of the roadmap.
  While the start's component holds no stow-slice node, a few of its other nodes are retracted per iteration.
* ``ReachableBases``: a mobile robot's goal sampler only keeps base placements near the bases of nodes already in
  the start's component (a grid of ``cell`` cells, dilated by one). A goal whose base stands where the start's
  component never reached (a room without a door) cannot be connected, however many are found.
* ``DirectConnect``: when the new goals leave the start cut off, a bounded arm-only RRT-Connect from the start to
  the nearest goal standing on the start's base (FOV-RRT's direct extension to its VisIK goal). For a start wound
  where the stow pose is out of reach (``query.node_ok``), also ``StartEscape``: an RRT grown from the start inside
  its joint box, every joint moving, while few nodes are reachable from the start inside the box (a shoulder lift
  near -2 pi leaves a thin slab of the box free: k-nearest edges from uniform samples rarely land in it, a tree
  does). Reachable means through nodes of the box (``Roadmap.reachable``): in a warm roadmap the start's union-find
  component also holds everything joined to it through nodes outside the box.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from vistamp_ros.planning.query import Query
from vistamp_ros.planning.retract import arm_connect, first_free_chain
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_connect import (ConnectOptions, add_chain, add_states, connect_nodes,
                                                  has_usable_edge, node_at)
from vistamp_ros.planning.tree import SearchTree, extend


@dataclass(frozen=True)
class StowSlice:
    # Share of each batch in the stow slice. Half: the 3-D slice carries every base motion of the queries, the 9-D
    # half the arm motions around starts and goals (docs/results/sim20: FOV-PRM median 0.29 s, 0.52 s with 0.25).
    fraction: float = 0.5


@dataclass(frozen=True)
class Retraction:
    rrt_nodes: int = 300  # node budget of the arm-only RRT-Connect retraction (start; a few goals)
    rrt_goals: int = 2  # goals per iteration that may use it when no chain is free
    per_iteration: int = 10  # nodes of the start's component retracted per iteration while it is cut off


@dataclass(frozen=True)
class ReachableBases:
    cell: float = 0.25  # m; grid of the start component's base positions that goal bases must lie in


@dataclass(frozen=True)
class DirectConnect:
    rrt_nodes: int = 300  # node budget per attempt
    goals: int = 3  # goals tried per query
    # StartEscape, per iteration (0: off); FOV-RRT-Connect's step (docs/results/fov_rrt_connect). Measured on the
    # stuck-shoulder starts (docs/results/trapped_starts).
    escape_nodes: int = 100
    escape_step: float = 0.75
    escape_arm_share: float = 0.5
    escape_component: int = 500
    escape_goals: int = 2  # goals the tree is extended towards per call


def stow_arm(query: Query) -> np.ndarray | None:
    """The arm joints of the stow slice: the robot's stow pose, else (a mobile robot without one) the start's."""
    robot = query.robot
    if not robot.n_base:
        return None
    if robot.stow_arm is not None:
        return np.array(robot.stow_arm, dtype=np.float64)
    return np.array(query.start[robot.n_base:], dtype=np.float64)


def connect_retracted(query: Query, roadmap: Roadmap, ids, options: Retraction, connect: ConnectOptions,
                      use_rrt: bool = False) -> int:
    """Join each node of ``ids`` to its retracted twin: a free chain, else (``use_rrt``) a bounded arm-only
    RRT-Connect. The twin is added (connected to its k nearest) unless already in the roadmap, and so are the via
    states. Returns the number of nodes joined this way."""
    joined = 0
    for i in np.atleast_1d(np.asarray(ids, dtype=np.int64)):
        if query.expired():
            break
        q = roadmap.nodes[i].copy()
        r = query.world.retracted(q)
        if r is None or np.array_equal(r, q) or not query.valid(r):
            continue
        if query.node_ok is not None and not query.node_ok(r[None])[0]:
            continue  # a twin this query may not use (the start's winding cannot reach the stow pose's)
        j = node_at(query, roadmap, r, connect)
        if roadmap.has_edge(int(i), j):  # (a k-nearest path to the twin may leave a narrowed window)
            continue
        chain = first_free_chain(query, q)
        if chain is None and use_rrt:
            chain = arm_connect(query, q, r, options.rrt_nodes)
        if chain is None:
            continue
        add_chain(query, roadmap, int(i), chain, j)
        joined += 1
    return joined


def join_stow_slice(query: Query, roadmap: Roadmap, s: int, tried: set[int], options: Retraction,
                    connect: ConnectOptions) -> None:
    """If the start's component holds no stow-slice node, try the retraction chains of up to ``per_iteration`` of
    its other nodes (nearest to the start first, each node once per query): a start whose own arm cannot fold in
    place often reaches, through its roadmap neighbours, a state that can."""
    if query.robot.stow_arm is None:
        return
    labels = roadmap.component_labels()
    members = np.flatnonzero((labels == labels[s]) & roadmap.node_ok)
    if np.any(in_stow_slice(query, roadmap.nodes[members])):
        return
    members = members[~np.isin(members, np.fromiter(tried, np.int64, len(tried)))]
    members = members[np.argsort(roadmap.distance(roadmap.nodes[members], roadmap.nodes[s]), kind="stable")]
    fresh = members[: options.per_iteration].tolist()
    tried.update(fresh)
    connect_retracted(query, roadmap, fresh, options, connect)


def in_stow_slice(query: Query, nodes: np.ndarray) -> np.ndarray:
    """True for the states whose arm is exactly at the robot's stow pose."""
    return np.all(nodes[:, query.robot.n_base:] == query.robot.stow_arm, axis=1)


def stow_joined(query: Query, roadmap: Roadmap, s: int, goals: list[int]) -> tuple[bool, int]:
    """Failure diagnosis: is the start's component one holding stow-slice nodes, and how many goals' are?"""
    if query.robot.stow_arm is None:
        return False, 0
    labels = roadmap.component_labels()
    slice_labels = set(labels[in_stow_slice(query, roadmap.nodes)].tolist())
    return labels[s] in slice_labels, int(sum(labels[g] in slice_labels for g in goals))


def reachable_bases(query: Query, roadmap: Roadmap, s: int, options: ReachableBases) -> Callable | None:
    """A mask over (m, 3) base placements: True where (x, y) lies in (or next to) a grid cell holding the base of
    a node in the start's component. None for a fixed robot."""
    world = query.world
    if not world.robot.n_base:
        return None
    cell = options.cell
    labels = roadmap.component_labels()
    xy = roadmap.nodes[(labels == labels[s]) & roadmap.node_ok, :2]
    lo, hi = world.sample_lower[:2], world.sample_upper[:2]
    shape = np.maximum(1, np.ceil((hi - lo) / cell).astype(np.int64) + 1)
    idx = np.clip(np.floor((xy - lo) / cell).astype(np.int64), 0, shape - 1)
    grid = np.zeros(shape + 2, dtype=bool)  # one cell of padding each side, for the dilation
    grid[idx[:, 0] + 1, idx[:, 1] + 1] = True
    dilated = grid.copy()
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            dilated[1:-1, 1:-1] |= grid[1 + dx:shape[0] + 1 + dx, 1 + dy:shape[1] + 1 + dy]

    def base_ok(bases: np.ndarray) -> np.ndarray:
        cells = np.floor((np.asarray(bases)[:, :2] - lo) / cell).astype(np.int64)
        inside = np.all((cells >= -1) & (cells <= shape), axis=1)
        cells = np.clip(cells, -1, shape) + 1
        return inside & dilated[cells[:, 0], cells[:, 1]]

    return base_ok


def connect_start_to_goal(query: Query, roadmap: Roadmap, s: int, goals: list[int], tried: set[int],
                          options: DirectConnect) -> bool:
    """A direct way from the start to one goal when the roadmap has none yet: a bounded arm-only RRT-Connect
    (``arm_connect``) from s to the goal nearest to it in C-space among those outside s's component that stand on
    s's base (every goal, for a fixed arm; a mobile robot's goals rarely do). Each goal is tried once per query
    (``tried``), at most ``options.goals`` per query; the via states and edges join the roadmap. Returns True when
    s got joined to the goal."""
    if options.rrt_nodes <= 0 or len(tried) >= options.goals:
        return False
    nb = query.robot.n_base
    q_s = roadmap.nodes[s]
    reach = roadmap.reachable(s, query.node_ok)
    fresh = np.asarray([g for g in goals if g not in tried and not reach[g]], dtype=np.int64)
    if nb and len(fresh):
        fresh = fresh[np.all(roadmap.nodes[fresh, :nb] == q_s[:nb], axis=1)]
    if len(fresh) == 0:
        return False
    g = int(fresh[np.argmin(roadmap.distance(roadmap.nodes[fresh], q_s))])
    tried.add(g)
    chain = arm_connect(query, q_s.copy(), roadmap.nodes[g].copy(), options.rrt_nodes)
    if chain is None:
        return False
    add_chain(query, roadmap, s, chain, g)
    return True


def join_start_in_box(query: Query, roadmap: Roadmap, s: int, tried: set[int], options: DirectConnect,
                      connect: ConnectOptions) -> bool:
    """For a query confined to a joint box (``query.node_ok``: a start wound where the stow pose is out of reach,
    so retraction cannot join it) whose start still has no edge: a bounded arm-only RRT-Connect (``arm_connect``)
    from s to the arm of the box's roadmap node nearest in arm space, on s's base, then that state's k-nearest
    edges. Each node is tried once (``tried``), ``options.goals`` times per query. True when s got an edge."""
    box, nb = query.node_ok, query.robot.n_base
    if box is None or options.rrt_nodes <= 0 or len(tried) >= options.goals or has_usable_edge(query, roadmap, s):
        return False
    q_s = roadmap.nodes[s]
    inside = np.flatnonzero(box(roadmap.nodes[:roadmap.n_nodes]))
    inside = inside[(inside != s) & ~np.isin(inside, list(tried))]
    if not len(inside):
        return False
    arm_gap = roadmap.nodes[inside, nb:] - q_s[nb:]
    node = int(inside[np.argmin(np.einsum("ij,ij->i", arm_gap, arm_gap))])
    tried.add(node)
    via = np.concatenate([q_s[:nb], roadmap.nodes[node, nb:]])
    if not query.valid_many(via[None])[0]:
        return False
    chain = arm_connect(query, q_s.copy(), via, options.rrt_nodes)
    if chain is None:
        return False
    end = int(add_states(query, roadmap, np.asarray(chain[-1])[None])[0])
    add_chain(query, roadmap, s, chain, end)
    connect_nodes(query, roadmap, np.array([end]), connect)
    return True


class StartEscape:
    """One query's tree from a wound start (module docstring). It is active for a confined query
    (``Query.confined``: the start's stow twin lies outside the joint box, so retraction cannot join the start; a
    start wound by whole turns only is joined as any other). While active, ``grow`` adds up to ``escape_nodes``
    tree nodes per call (each with the edge to its parent and k-nearest edges to the roadmap) while fewer than
    ``escape_component`` nodes are reachable from the start inside the box, and extends the tree greedily towards
    the ``escape_goals`` goals nearest to it that the start cannot reach yet (RRT-Connect's CONNECT), joining a
    goal it reaches."""

    def __init__(self, query: Query, roadmap: Roadmap, s: int):
        self.tree = SearchTree(roadmap.nodes[s].copy(), query.robot.joint_weights)
        self.ids = [s]  # roadmap id of each tree node


    def grow(self, query: Query, roadmap: Roadmap, s: int, options: DirectConnect, connect: ConnectOptions,
             goals: list[int] = ()) -> None:
        if options.escape_nodes <= 0 or query.node_ok is None:
            return
        if not query.confined:  # only a start whose stow twin lies outside its box: retraction cannot join it
            return
        reach = roadmap.reachable(s, query.node_ok)  # (the union-find component also counts nodes outside the box)
        small = np.count_nonzero(reach) < options.escape_component
        first = self.tree.size
        if small:
            nb = query.robot.n_base
            arm = self.tree.node(0)[nb:] if nb else None  # a share drives the base with the start's arm (FOV-RRT's)
            samples = query.world.sample(query.rng, options.escape_nodes, arm, options.escape_arm_share,
                                         within=query.node_ok)
            for q in samples:
                if query.expired():
                    break
                extend(query, self.tree, q, options.escape_step, greedy=False)
        reached = self._towards_goals(query, roadmap, options, [g for g in goals if not reach[g]])
        self._add_new(query, roadmap, first, connect)
        for tree_index, goal in reached:
            roadmap.add_edge(self.ids[tree_index], goal, 0.0)  # the tree node is the goal's state

    def _towards_goals(self, query: Query, roadmap: Roadmap, options: DirectConnect,
                       open_goals: list[int]) -> list[tuple[int, int]]:
        if not open_goals or options.escape_goals <= 0:
            return []
        gap = [self.tree.distance_to(self.tree.nearest(roadmap.nodes[g]), roadmap.nodes[g]) for g in open_goals]
        reached = []
        for g in np.asarray(open_goals)[np.argsort(gap, kind="stable")][: options.escape_goals]:
            if query.expired():
                break
            end = extend(query, self.tree, roadmap.nodes[int(g)].copy(), options.escape_step, greedy=True)
            if end is not None and np.array_equal(self.tree.node(end), roadmap.nodes[int(g)]):
                reached.append((int(end), int(g)))
        return reached

    def _add_new(self, query: Query, roadmap: Roadmap, first: int, connect: ConnectOptions) -> None:
        new = self.tree.nodes[first:]
        if not len(new):
            return
        ids = add_states(query, roadmap, new)
        self.ids.extend(int(i) for i in ids)
        for k, parent in enumerate(self.tree.parents[first:]):
            a, b = self.ids[int(parent)], int(ids[k])
            roadmap.add_edge(a, b, float(roadmap.distance(roadmap.nodes[a][None], roadmap.nodes[b])[0]))
        connect_nodes(query, roadmap, ids, connect)
