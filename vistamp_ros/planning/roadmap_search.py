"""The multi-query roadmap search shared by FOV-PRM (Algorithm 4), the PRM baseline and VIR.

All three keep one aggregated roadmap G across queries and answer a query (s, P_S) the same way:

1. connect s to G by C-space distance (k nearest, collision-checked edges);
2. scan the FOVs stored at G's nodes for goals (the paper: "the FOV is saved at every graph node"): the nodes of
   s's component first, nearest to s first, until one sees the target; then a few hundred of the others;
3. until a path from s to a goal exists: ask the planner's *goal sampler* for new goal states, connected like any
   other node, then add a batch of samples connected to their k nearest and retry connecting s. (The paper lists
   the batch first; goals first lets a mature roadmap answer from the new goals alone, without the batch: the
   loop checks for a path after each half, so every iteration still runs both unless the query is answered.)
   When the new goals leave s cut off, a bounded arm-only RRT-Connect from s to the nearest goal standing on s's
   base is tried (a few goals per query): FOV-RRT's direct extension to its VisIK goal, which FOV-PRM's sampler
   puts first (a fixed arm's goals all qualify);
4. return the shortest path from s to the goals (Dijkstra).

Additions for mobile manipulators, shared by all three planners (they need the robot yaml's ``arm.stow_pose``):

* *the stow slice*: half of each batch keeps the arm at the stow pose, so that base motions (corridors, doors)
  are sampled in 3-D;
* *retraction* (``retract.py``): the start and every goal are also joined to their retracted twin (same base, arm
  at the stow pose) by a straight or staged chain (the start also by a small arm-only RRT-Connect). Goals cluster
  in C-space (their k nearest are mostly other goals), so k-nearest connection alone builds islands of goals;
  folding the arm in place is the edge a mobile manipulator's goal usually has to the rest of the roadmap. While
  s's component holds no stow-slice node, a few of its other nodes are retracted per iteration;
* *reachable bases*: a mobile robot's goal sampler only keeps base placements near the bases of nodes already in
  s's component (a grid of ``footprint_cell`` cells, dilated by one). A goal whose base stands where s's component
  never reached (e.g. inside a room without a door) cannot be connected, however many are found. The footprint
  grows with the roadmap, so the restriction loosens over the iterations;
* *windings*: the session plans from the start's copy nearest the stow pose (``RobotModel.winding_offset``) and
  passes ``node_ok``, the joint limits shifted by that offset (a ``JointBox``), which keeps the path on nodes whose
  shifted copies are within the limits (Dijkstra tests it on the nodes it reaches).

The planners differ only in the goal sampler: FOV-PRM lifts VI-tree positions by IK, VIR lifts positions from its
linked clusters, and the PRM baseline has none: it checks the FOV of every new batch node instead.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.retract import arm_connect, first_free_chain
from vistamp_ros.planning.roadmap import JointBox, Roadmap
from vistamp_ros.planning.status import Status

# (ctx, target, alpha, rng, base_ok) -> goal states; base_ok masks (m, 3) base placements (None: any base).
GoalSampler = Callable[[PlanningContext, Sphere, float, np.random.Generator, Callable | None], np.ndarray]


@dataclass(frozen=True)
class RoadmapOptions:
    n_batch: int = 50  # samples added per iteration (authors' code: batches of 50)
    k_nearest: int = 10  # connections per new node (authors' code: k = 10)
    max_edge_length: float = 3.0  # in the robot's weighted metric; longer candidate edges are skipped
    check_batch_fovs: bool = False  # PRM baseline: every new node's FOV is checked as it is added
    max_goal_candidates: int = 400  # stored FOVs fully tested per scan (nearest in C-space first)
    retract_goals: bool = True  # join the start and goals to their arm-folded twins (robots with a stow pose)
    retract_rrt_nodes: int = 300  # node budget of the arm-only RRT-Connect retraction (start; a few goals)
    retract_rrt_goals: int = 2  # goals per iteration that may use it when no chain is free
    retract_per_iteration: int = 10  # nodes of the start's component retracted per iteration while it is cut off
    # Share of each batch in the stow slice (mobile robots). Half: the 3-D slice carries every base motion of the
    # queries, the 9-D half the arm motions around starts and goals (20 sim trials: FOV-PRM median 0.29 s, 0.52 s
    # with 0.25).
    stow_fraction: float = 0.5
    footprint_cell: float = 0.25  # m; grid of the start component's base positions that goal bases must lie in
    scan_goals: int = 8  # stored-FOV goals the scan collects (nearest to the start first) before it stops
    # Direct start-to-goal RRT-Connect (``connect_start_to_goal``), as FOV-RRT's goal-biased tree does from its
    # VisIK goal: node budget per attempt, and goals tried per query (0 nodes: off, the paper's FOV-PRM).
    direct_rrt_nodes: int = 300
    direct_goals: int = 3


def connect_nodes(ctx: PlanningContext, roadmap: Roadmap, ids: np.ndarray, options: RoadmapOptions) -> int:
    """Connect each node to its k nearest (collision-checked). Returns the number of edges added."""
    added = 0
    if roadmap.n_nodes < 2:
        return 0
    k = min(options.k_nearest + 1, roadmap.n_nodes)
    nbrs, dists = roadmap.nearest(roadmap.nodes[ids], k)
    nbrs, dists = np.atleast_2d(nbrs), np.atleast_2d(dists)
    for row, i in enumerate(ids):
        node_edges = 0
        for j, d in zip(nbrs[row], dists[row]):
            if j < 0 or j == i or d > options.max_edge_length or roadmap.has_edge(i, j):
                continue
            # An edge inside one component adds no connectivity, only path quality (which shortcutting restores):
            # once a node has one edge, skip candidates already in its component.
            if node_edges and roadmap.connected(i, j):
                continue
            if ctx.edge_valid(roadmap.nodes[j], roadmap.nodes[i]):
                roadmap.add_edge(i, j, float(d))
                added += 1
                node_edges += 1
    return added


def connect_retracted(ctx: PlanningContext, roadmap: Roadmap, ids, options: RoadmapOptions,
                      rng: np.random.Generator | None = None) -> int:
    """Join each node of ``ids`` to its retracted twin (see ``retract``): a free chain, else (with ``rng``) a
    bounded arm-only RRT-Connect. The twin is added (connected to its k nearest) unless already in the roadmap,
    and so are the via states. Returns the number of nodes joined this way."""
    if not options.retract_goals:
        return 0
    joined = 0
    for i in np.atleast_1d(np.asarray(ids, dtype=np.int64)):
        q = roadmap.nodes[i].copy()
        r = ctx.retracted(q)
        if r is None or np.array_equal(r, q) or not ctx.valid(r):
            continue
        j = _node_at(ctx, roadmap, r, options)
        if roadmap.has_edge(int(i), j):  # (a k-nearest path to the twin may leave a narrowed window)
            continue
        chain = first_free_chain(ctx, q)
        if chain is None and rng is not None:
            chain = arm_connect(ctx, q, r, rng, options.retract_rrt_nodes)
        if chain is None:
            continue
        _add_chain(ctx, roadmap, int(i), chain, j)
        joined += 1
    return joined


def _add_chain(ctx: PlanningContext, roadmap: Roadmap, i: int, chain: list[np.ndarray], j: int) -> None:
    """Add the checked via states of ``chain`` (which ends at node j's state) as nodes, and its edges from i."""
    prev = i
    for k, v in enumerate(chain):
        nxt = j if k == len(chain) - 1 else int(add_states(ctx, roadmap, np.asarray(v)[None])[0])
        roadmap.add_edge(prev, nxt, float(roadmap.distance(roadmap.nodes[prev][None], v)[0]))
        prev = nxt


def connect_start_to_goal(ctx: PlanningContext, roadmap: Roadmap, s: int, goals: list[int], tried: set[int],
                          options: RoadmapOptions, rng: np.random.Generator) -> bool:
    """A direct way from the start to one goal when the roadmap has none yet: a bounded arm-only RRT-Connect
    (``arm_connect``, ``direct_rrt_nodes`` nodes) from s to the goal nearest to it in C-space among those outside
    s's component that stand on s's base (every goal, for a fixed arm; a mobile robot's goals rarely do). Each
    goal is tried once per query (``tried``), at most ``direct_goals`` per query; the via states and edges join
    the roadmap. Returns True when s got joined to the goal."""
    if options.direct_rrt_nodes <= 0 or len(tried) >= options.direct_goals:
        return False
    nb = ctx.robot.n_base
    q_s = roadmap.nodes[s]
    fresh = np.asarray([g for g in goals if g not in tried and not roadmap.connected(s, g)], dtype=np.int64)
    if nb and len(fresh):
        fresh = fresh[np.all(roadmap.nodes[fresh, :nb] == q_s[:nb], axis=1)]
    if len(fresh) == 0:
        return False
    g = int(fresh[np.argmin(roadmap.distance(roadmap.nodes[fresh], q_s))])
    tried.add(g)
    chain = arm_connect(ctx, q_s.copy(), roadmap.nodes[g].copy(), rng, options.direct_rrt_nodes)
    if chain is None:
        return False
    _add_chain(ctx, roadmap, s, chain, g)
    return True


def join_stow_slice(ctx: PlanningContext, roadmap: Roadmap, s: int, tried: set[int],
                    options: RoadmapOptions) -> None:
    """If the start's component holds no stow-slice node, try the retraction chains of up to
    ``retract_per_iteration`` of its other nodes (nearest to the start first, each node once per query): a start
    whose own arm cannot fold in place often reaches, through its roadmap neighbours, a state that can."""
    if ctx.robot.stow_arm is None or not options.retract_goals:
        return
    labels = roadmap.component_labels()
    members = np.flatnonzero(labels == labels[s])
    if np.any(_in_stow_slice(ctx, roadmap.nodes[members])):
        return
    members = members[~np.isin(members, np.fromiter(tried, np.int64, len(tried)))]
    members = members[np.argsort(roadmap.distance(roadmap.nodes[members], roadmap.nodes[s]), kind="stable")]
    fresh = members[: options.retract_per_iteration].tolist()
    tried.update(fresh)
    connect_retracted(ctx, roadmap, fresh, options)


def _in_stow_slice(ctx: PlanningContext, nodes: np.ndarray) -> np.ndarray:
    """True for the states whose arm is exactly at the robot's stow pose."""
    return np.all(nodes[:, ctx.robot.n_base:] == ctx.robot.stow_arm, axis=1)


def _node_at(ctx: PlanningContext, roadmap: Roadmap, q: np.ndarray, options: RoadmapOptions) -> int:
    """The id of the node equal to ``q``, added (and connected to its k nearest) if there is none."""
    if roadmap.n_nodes:
        nbr, dist = roadmap.nearest(q[None], 1)
        if dist[0, 0] < 1e-9:
            return int(nbr[0, 0])
    j = int(add_states(ctx, roadmap, q[None])[0])
    connect_nodes(ctx, roadmap, np.array([j]), options)
    return j


def reachable_bases(ctx: PlanningContext, roadmap: Roadmap, s: int, cell: float) -> Callable | None:
    """A mask over (m, 3) base placements: True where (x, y) lies in (or next to) a grid cell holding the base of
    a node in the start's component. None for a fixed robot."""
    if not ctx.robot.n_base:
        return None
    labels = roadmap.component_labels()
    xy = roadmap.nodes[labels == labels[s], :2]
    lo, hi = ctx.sample_lower[:2], ctx.sample_upper[:2]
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


def add_states(ctx: PlanningContext, roadmap: Roadmap, states: np.ndarray) -> np.ndarray:
    """Insert already-validated states with their beams (the stored FOVs) and return their ids."""
    if len(states) == 0:
        return np.zeros(0, dtype=np.int64)
    apex, axis = ctx.beams(states)
    return roadmap.add_nodes(states, apex, axis)


def goals_among(ctx: PlanningContext, roadmap: Roadmap, ids: np.ndarray, target: Sphere, alpha: float,
                limit: int) -> np.ndarray:
    """The ids (subset of ``ids``, in their order) whose stored FOV sees the target: cheap cone filter, then
    ``_seeing_nodes``; at most ``limit`` of them."""
    if len(ids) == 0 or limit <= 0:
        return ids[:0]
    ids = ids[ctx.candidates_in_beam(roadmap.apex[ids], roadmap.axis[ids], target, alpha)]
    return _seeing_nodes(ctx, roadmap, ids, target, alpha, limit)


def _seeing_nodes(ctx: PlanningContext, roadmap: Roadmap, ids: np.ndarray, target: Sphere, alpha: float,
                  limit: int) -> np.ndarray:
    """The first ``limit`` of ``ids`` whose stored FOV passes the 100-point test at alpha - 0.1 and the exact
    test (the exact one stops once that many passed)."""
    return ids[ctx.seeing_beams(roadmap.apex[ids], roadmap.axis[ids], target, alpha, limit, margin=0.1)]


def scan_stored_fovs(ctx: PlanningContext, roadmap: Roadmap, s: int, target: Sphere, alpha: float,
                     options: RoadmapOptions, node_ok: JointBox | None = None, chunk: int = 256) -> list[int]:
    """Goals among the FOVs stored at the nodes (step 2). The nodes of the start's component are tested first,
    nearest to the start first, in chunks, until up to ``scan_goals`` of them see the target (one connected goal
    answers the query; a few give the shortest path a choice); if none does, up to ``max_goal_candidates`` nodes
    of other components are tested (goals to connect later, a chunk's worth at most). Only nodes ``node_ok``
    accepts are candidates. The cheap cone filter (numba, all nodes at once) runs first; occlusion and the exact
    test only on survivors."""
    n = roadmap.n_nodes
    if n == 0:
        return []
    labels = roadmap.component_labels()
    in_beam = np.flatnonzero(ctx.candidates_in_beam(roadmap.apex[:n], roadmap.axis[:n], target, alpha))
    if node_ok is not None and len(in_beam):
        in_beam = in_beam[node_ok(roadmap.nodes[in_beam])]
    dist = roadmap.distance(roadmap.nodes[in_beam], roadmap.nodes[s])
    same = labels[in_beam] == labels[s]
    for group, limit, wanted in ((same, n, options.scan_goals), (~same, options.max_goal_candidates, chunk)):
        ids = in_beam[group][np.argsort(dist[group], kind="stable")][:limit]
        for lo in range(0, len(ids), chunk):
            found = _seeing_nodes(ctx, roadmap, ids[lo:lo + chunk], target, alpha, wanted)  # in_beam already
            if len(found):
                return [int(g) for g in found]
    return []


def search_roadmap(ctx: PlanningContext, roadmap: Roadmap, start: np.ndarray, target: Sphere, alpha: float,
                   rng: np.random.Generator, deadline: float, options: RoadmapOptions,
                   goal_sampler: GoalSampler | None, node_ok: JointBox | None = None) -> SearchOutcome:
    """One query against the persistent roadmap (see the module docstring). The roadmap keeps what it learns.

    ``node_ok`` (a ``JointBox``, optional) restricts the returned path to the nodes inside it: the session passes
    the joint limits shifted by the start's winding offset."""
    counters = ctx.counters
    n_before, m_before = roadmap.n_nodes, roadmap.n_edges
    t0 = time.perf_counter()
    s = int(add_states(ctx, roadmap, start[None])[0])
    connect_nodes(ctx, roadmap, np.array([s]), options)
    connect_retracted(ctx, roadmap, [s], options, rng)
    counters.add_time("connect_start", time.perf_counter() - t0)

    t1 = time.perf_counter()
    goals = scan_stored_fovs(ctx, roadmap, s, target, alpha, options, node_ok)
    if not _connected_to_any(roadmap, s, goals):
        connect_retracted(ctx, roadmap, goals, options)
    counters.add_time("scan", time.perf_counter() - t1)

    iterations = 0
    retract_tried: set[int] = {s}
    direct_tried: set[int] = set()
    while (found := _path_to_goals(roadmap, s, goals, node_ok)) is None:
        if time.perf_counter() >= deadline:
            start_joined, goals_joined = _stow_joined(ctx, roadmap, s, goals)
            return SearchOutcome.timed_out(
                f"no roadmap path from the start to a state that sees the target in time "
                f"({len(goals)} goal states found, {goals_joined} of them joined to the stow slice, the start "
                f"{'joined' if start_joined else 'not joined'}; roadmap {roadmap.n_nodes} nodes)",
                **_stats(roadmap, n_before, m_before, iterations, len(goals)), start_joined=int(start_joined),
                goals_joined=goals_joined)
        iterations += 1
        if goal_sampler is not None:
            _add_sampled_goals(ctx, roadmap, s, goals, goal_sampler, target, alpha, rng, options, node_ok)
            if (found := _path_to_goals(roadmap, s, goals, node_ok)) is not None:
                break
            if _timed(counters, "direct", connect_start_to_goal, ctx, roadmap, s, goals, direct_tried, options,
                      rng) and (found := _path_to_goals(roadmap, s, goals, node_ok)) is not None:
                break
        tg = time.perf_counter()
        batch = ctx.sample(rng, options.n_batch, options.stow_fraction)
        batch = batch[ctx.valid_many(batch)]
        new_ids = add_states(ctx, roadmap, batch)
        connect_nodes(ctx, roadmap, new_ids, options)
        if len(roadmap.neighbors(s)[0]) == 0:
            connect_nodes(ctx, roadmap, np.array([s]), options)
        join_stow_slice(ctx, roadmap, s, retract_tried, options)
        if options.check_batch_fovs:
            batch_goals = goals_among(ctx, roadmap, new_ids, target, alpha, len(new_ids))
            connect_retracted(ctx, roadmap, batch_goals, options)
            goals.extend(_accepted(roadmap, batch_goals, node_ok))
        counters.add_time("grow", time.perf_counter() - tg)
    node_ids, _ = found
    counters.goals_found += len(goals)
    outcome = SearchOutcome.found(roadmap.nodes[node_ids], **_stats(roadmap, n_before, m_before, iterations,
                                                                 len(goals)))
    outcome.node_ids = [int(n) for n in node_ids]
    return outcome


def _add_sampled_goals(ctx: PlanningContext, roadmap: Roadmap, s: int, goals: list[int], goal_sampler: GoalSampler,
                       target: Sphere, alpha: float, rng: np.random.Generator, options: RoadmapOptions,
                       node_ok: JointBox | None) -> None:
    """Step 3's goal half: new goal states from the planner's sampler, connected like any node (and retracted,
    unless one of them is already reachable from s)."""
    ts = time.perf_counter()
    base_ok = reachable_bases(ctx, roadmap, s, options.footprint_cell)
    new_goals = goal_sampler(ctx, target, alpha, rng, base_ok)
    if len(new_goals):
        goal_ids = add_states(ctx, roadmap, new_goals)
        connect_nodes(ctx, roadmap, goal_ids, options)
        accepted = _accepted(roadmap, goal_ids, node_ok)
        # Retraction (chains, a bounded arm RRT) only for goals the k-nearest edges left unreachable: a goal that
        # already answers the query needs no second way in.
        if _path_to_goals(roadmap, s, accepted, node_ok) is None:
            k = options.retract_rrt_goals
            connect_retracted(ctx, roadmap, goal_ids[:k], options, rng)
            connect_retracted(ctx, roadmap, goal_ids[k:], options)
        goals.extend(accepted)
    ctx.counters.add_time("goal_sampling", time.perf_counter() - ts)


def _timed(counters, phase: str, fn, *args):
    t = time.perf_counter()
    try:
        return fn(*args)
    finally:
        counters.add_time(phase, time.perf_counter() - t)


def _stow_joined(ctx: PlanningContext, roadmap: Roadmap, s: int, goals: list[int]) -> tuple[bool, int]:
    """Failure diagnosis: is the start's component one holding stow-slice nodes, and how many goals' are?"""
    if ctx.robot.stow_arm is None:
        return False, 0
    labels = roadmap.component_labels()
    slice_labels = set(labels[_in_stow_slice(ctx, roadmap.nodes)].tolist())
    return labels[s] in slice_labels, int(sum(labels[g] in slice_labels for g in goals))


def _accepted(roadmap: Roadmap, ids, node_ok: JointBox | None) -> list[int]:
    ids = np.asarray(ids, dtype=np.int64)
    if node_ok is not None and len(ids):
        ids = ids[node_ok(roadmap.nodes[ids])]
    return [int(i) for i in ids]


def _path_to_goals(roadmap: Roadmap, s: int, goals: list[int], node_ok: JointBox | None):
    """The shortest path from s to a goal through accepted nodes, or None (cheap union-find test first)."""
    if not _connected_to_any(roadmap, s, goals):
        return None
    return roadmap.shortest_path(s, np.asarray(goals, dtype=np.int64), box=node_ok)


def _connected_to_any(roadmap: Roadmap, s: int, goals: list[int]) -> bool:
    return any(roadmap.connected(s, g) for g in goals)


def _stats(roadmap: Roadmap, n_before: int, m_before: int, iterations: int, n_goals: int) -> dict:
    return {"roadmap_nodes": roadmap.n_nodes, "roadmap_edges": roadmap.n_edges,
            "nodes_added": roadmap.n_nodes - n_before, "edges_added": roadmap.n_edges - m_before,
            "iterations": iterations, "goal_states": n_goals}
