"""The multi-query roadmap search of FOV-PRM (Algorithm 4), also run by the PRM baseline and VIR.

All three keep one aggregated roadmap G across queries and answer a query (s, P_S) the same way:

1. connect s to G by C-space distance (k nearest, collision-checked edges);
2. scan the FOVs stored at G's nodes for goals (the paper: "the FOV is saved at every graph node"): the nodes of
   s's component first, nearest to s first, until one sees the target; then a few hundred of the others;
3. until a path from s to a goal exists: ask the planner's *goal sampler* for new goal states, connected like any
   other node, then add a batch of samples connected to their k nearest and retry connecting s. (The paper lists
   the batch first; goals first lets a mature roadmap answer from the new goals alone, without the batch: the
   loop checks for a path after each half, so every iteration still runs both unless the query is answered.);
4. return the shortest path from s to the goals (Dijkstra).

The planners differ in the goal sampler (FOV-PRM lifts VI-tree positions by IK, VIR lifts positions from its
linked clusters, the PRM baseline has none and checks the FOV of every new batch node instead) and in which
extensions of ``roadmap_steps`` they opt into (``RoadmapOptions``: all off is the paper's loop). ``query.node_ok``
(the joint limits shifted by the start's winding offset, when the session unwinds the start) keeps the path on
nodes whose shifted copies are within the limits; Dijkstra tests it on the nodes it reaches.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_connect import (ConnectOptions, accepted, add_states, connect_nodes,
                                                  connected_to_any, has_usable_edge, path_to_goals)
from vistamp_ros.planning.roadmap_steps import (DirectConnect, ReachableBases, Retraction, StartEscape, StowSlice,
                                                connect_retracted, connect_start_to_goal, join_start_in_box,
                                                join_stow_slice, reachable_bases, stow_arm, stow_joined)

# (query, base_ok) -> goal states (m, dof); base_ok masks (m, 3) base placements (None: any base).
GoalSampler = Callable[[Query, Callable | None], np.ndarray]


@dataclass(frozen=True)
class RoadmapOptions:
    """The paper's parameters, and the extensions a planner opts into (None: off, the paper's loop)."""

    n_batch: int = 50  # samples added per iteration (authors' code: batches of 50)
    connect: ConnectOptions = field(default_factory=ConnectOptions)
    check_batch_fovs: bool = False  # PRM baseline: every new node's FOV is checked as it is added
    max_goal_candidates: int = 400  # stored FOVs of other components fully tested per scan (nearest first)
    scan_goals: int = 8  # stored-FOV goals of the start's component the scan collects before it stops
    stow_slice: StowSlice | None = None
    retraction: Retraction | None = None
    reachable_bases: ReachableBases | None = None
    direct_connect: DirectConnect | None = None


def search_roadmap(query: Query, roadmap: Roadmap, options: RoadmapOptions,
                   goal_sampler: GoalSampler | None) -> SearchOutcome:
    """One query against the persistent roadmap (see the module docstring). The roadmap keeps what it learns."""
    o, counters, node_ok = options, query.counters, query.node_ok
    n_before, m_before = roadmap.n_nodes, roadmap.n_edges
    t0 = time.perf_counter()
    s = int(add_states(query, roadmap, query.start[None])[0])  # connect(s, G)
    connect_nodes(query, roadmap, np.array([s]), o.connect)
    if o.retraction:
        connect_retracted(query, roadmap, [s], o.retraction, o.connect, use_rrt=True)
    counters.add_time("connect_start", time.perf_counter() - t0)

    t1 = time.perf_counter()
    goals = scan_stored_fovs(query, roadmap, s, o)  # foreach c in G: P_S within FOV(c)
    if o.retraction and not connected_to_any(roadmap, s, goals):
        connect_retracted(query, roadmap, goals, o.retraction, o.connect)
    counters.add_time("scan", time.perf_counter() - t1)

    iterations = 0
    retract_tried: set[int] = {s}
    direct_tried: set[int] = set()
    box_tried: set[int] = set()
    escape = StartEscape(query, roadmap, s) if o.direct_connect and node_ok is not None else None
    while (found := path_to_goals(query, roadmap, s, goals)) is None:
        if query.expired():
            return _timed_out(query, roadmap, s, goals, n_before, m_before, iterations)
        iterations += 1
        if goal_sampler is not None:  # N_t <- T.sample_goal_positions(P_S); X.insert(IK(points_to_poses(N_t)))
            add_sampled_goals(query, roadmap, s, goals, goal_sampler, o)
            if (found := path_to_goals(query, roadmap, s, goals)) is not None:
                break
            if o.direct_connect and _timed(counters, "direct", connect_start_to_goal, query, roadmap, s, goals,
                                           direct_tried, o.direct_connect) and \
                    (found := path_to_goals(query, roadmap, s, goals)) is not None:
                break
        tg = time.perf_counter()
        new_ids = grow(query, roadmap, o)  # H <- sample_c_space(n_batch); connect(H, G)
        if not has_usable_edge(query, roadmap, s):  # connect(s, G) while s has no edge it may use
            connect_nodes(query, roadmap, np.array([s]), o.connect)
            if o.direct_connect:  # a start confined to its winding: retraction cannot join it
                join_start_in_box(query, roadmap, s, box_tried, o.direct_connect, o.connect)
        if escape is not None:
            escape.grow(query, roadmap, s, o.direct_connect, o.connect, goals)
        if o.retraction:
            join_stow_slice(query, roadmap, s, retract_tried, o.retraction, o.connect)
        if o.check_batch_fovs:
            batch_goals = goals_among(query, roadmap, new_ids, len(new_ids))
            if o.retraction:
                connect_retracted(query, roadmap, batch_goals, o.retraction, o.connect)
            goals.extend(accepted(roadmap, batch_goals, node_ok))
        counters.add_time("grow", time.perf_counter() - tg)
    node_ids, _ = found  # SSSP(G, s, X)
    counters.goals_found += len(goals)
    outcome = SearchOutcome.found(roadmap.nodes[node_ids], **_stats(roadmap, n_before, m_before, iterations,
                                                                 len(goals)))
    outcome.node_ids = [int(n) for n in node_ids]
    return outcome


def grow(query: Query, roadmap: Roadmap, options: RoadmapOptions) -> np.ndarray:
    """A batch of valid samples added and connected to their k nearest; with ``stow_slice``, a share of them in
    the stow slice. Returns the new ids.

    A query that may use only nodes in a joint box (``query.node_ok``: a start planned from another winding, see
    `PlanningSession._search_unwound`) samples within that box, and uses the stow slice only if the stow pose is
    in it: a start wound where the stow pose's sheet is out of reach (a shoulder near -2 pi) would otherwise grow
    the roadmap mostly where it cannot use it."""
    slice_ = options.stow_slice
    arm = stow_arm(query) if slice_ else None
    box = query.node_ok
    if box is not None and arm is not None and not box(np.concatenate([query.start[:query.robot.n_base], arm])):
        arm = None
    batch = query.world.sample(query.rng, options.n_batch, arm, slice_.fraction if slice_ else 0.0, within=box)
    batch = batch[query.valid_many(batch)]
    new_ids = add_states(query, roadmap, batch)
    connect_nodes(query, roadmap, new_ids, options.connect)
    return new_ids


def add_sampled_goals(query: Query, roadmap: Roadmap, s: int, goals: list[int], goal_sampler: GoalSampler,
                      options: RoadmapOptions) -> None:
    """Step 3's goal half: new goal states from the planner's sampler, connected like any node (and, with
    ``retraction``, retracted unless one of them is already reachable from s)."""
    ts = time.perf_counter()
    base_ok = reachable_bases(query, roadmap, s, options.reachable_bases) if options.reachable_bases else None
    new_goals = goal_sampler(query, base_ok)
    if len(new_goals):
        goal_ids = add_states(query, roadmap, new_goals)
        connect_nodes(query, roadmap, goal_ids, options.connect)
        fresh = accepted(roadmap, goal_ids, query.node_ok)
        # Retraction (chains, a bounded arm RRT) only for goals the k-nearest edges left unreachable: a goal that
        # already answers the query needs no second way in.
        r = options.retraction
        if r and path_to_goals(query, roadmap, s, fresh) is None:
            connect_retracted(query, roadmap, goal_ids[:r.rrt_goals], r, options.connect, use_rrt=True)
            connect_retracted(query, roadmap, goal_ids[r.rrt_goals:], r, options.connect)
        goals.extend(fresh)
    query.counters.add_time("goal_sampling", time.perf_counter() - ts)


def goals_among(query: Query, roadmap: Roadmap, ids: np.ndarray, limit: int) -> np.ndarray:
    """The ids (subset of ``ids``, in their order) whose stored FOV sees the target: the cheap cone filter, then
    the two-stage test; at most ``limit`` of them."""
    if len(ids) == 0 or limit <= 0:
        return ids[:0]
    ids = ids[query.goal.in_beam(roadmap.apex[ids], roadmap.axis[ids]) & roadmap.node_ok[ids]]
    return _seeing_nodes(query, roadmap, ids, limit)


def _seeing_nodes(query: Query, roadmap: Roadmap, ids: np.ndarray, limit: int) -> np.ndarray:
    """The first ``limit`` of ``ids`` whose stored FOV passes the two-stage test (100-point filter at alpha -
    ``stored_prefilter_margin``, then the exact test, which stops once that many passed)."""
    return ids[query.seeing_beams(roadmap.apex[ids], roadmap.axis[ids], limit,
                                  query.goal.stored_prefilter_margin)]


def scan_stored_fovs(query: Query, roadmap: Roadmap, s: int, options: RoadmapOptions,
                     chunk: int = 256) -> list[int]:
    """Goals among the FOVs stored at the nodes (step 2). The nodes of the start's component are tested first,
    nearest to the start first, in chunks, until up to ``scan_goals`` of them see the target (one connected goal
    answers the query; a few give the shortest path a choice); if none does, up to ``max_goal_candidates`` nodes
    of other components are tested (goals to connect later, a chunk's worth at most). Only nodes valid in the
    current world that ``query.node_ok`` accepts, and not in ``query.rejected_goals``, are candidates. The cheap
    cone filter (numba, all nodes at once) runs first; occlusion and the exact test only on survivors."""
    n = roadmap.n_nodes
    if n == 0:
        return []
    labels = roadmap.component_labels()
    in_beam = np.flatnonzero(query.goal.in_beam(roadmap.apex[:n], roadmap.axis[:n]) & roadmap.node_ok)
    if query.node_ok is not None and len(in_beam):
        in_beam = in_beam[query.node_ok(roadmap.nodes[in_beam])]
    if query.rejected_goals:  # the verifier's denser sample saw less than alpha from them (a search again)
        in_beam = in_beam[~np.isin(in_beam, np.fromiter(query.rejected_goals, dtype=np.int64))]
    dist = roadmap.distance(roadmap.nodes[in_beam], roadmap.nodes[s])
    same = labels[in_beam] == labels[s]
    for group, limit, wanted in ((same, n, options.scan_goals), (~same, options.max_goal_candidates, chunk)):
        ids = in_beam[group][np.argsort(dist[group], kind="stable")][:limit]
        for lo in range(0, len(ids), chunk):
            if lo and query.expired():
                return []
            found = _seeing_nodes(query, roadmap, ids[lo:lo + chunk], wanted)  # in_beam already
            if len(found):
                return [int(g) for g in found]
    return []


def _timed(counters, phase: str, fn, *args):
    t = time.perf_counter()
    try:
        return fn(*args)
    finally:
        counters.add_time(phase, time.perf_counter() - t)


def _timed_out(query: Query, roadmap: Roadmap, s: int, goals: list[int], n_before: int, m_before: int,
               iterations: int) -> SearchOutcome:
    start_joined, goals_joined = stow_joined(query, roadmap, s, goals)
    if query.confined:  # the stow slice is out of this start's reach: say what confines it instead
        found = (f"{len(goals)} goal states found in the start's joint sheet, none reachable yet; the start is "
                 f"wound where its stow pose lies beyond a joint limit, so it keeps to that sheet")
    else:
        found = (f"{len(goals)} goal states found, {goals_joined} of them joined to the stow slice, the start "
                 f"{'joined' if start_joined else 'not joined'}")
    return SearchOutcome.timed_out(
        f"no roadmap path from the start to a state that sees the target in time ({found}; "
        f"roadmap {roadmap.n_nodes} nodes)",
        **_stats(roadmap, n_before, m_before, iterations, len(goals)), start_joined=int(start_joined),
        goals_joined=goals_joined)


def _stats(roadmap: Roadmap, n_before: int, m_before: int, iterations: int, n_goals: int) -> dict:
    return {"roadmap_nodes": roadmap.n_nodes, "roadmap_edges": roadmap.n_edges,
            "nodes_added": roadmap.n_nodes - n_before, "edges_added": roadmap.n_edges - m_before,
            "iterations": iterations, "goal_states": n_goals}
