"""The multi-query roadmap search shared by FOV-PRM (Algorithm 4), the PRM baseline and VIR.

All three keep one aggregated roadmap G across queries and answer a query (s, P_S) the same way:

1. connect s to G by C-space distance (k nearest, collision-checked edges);
2. scan the FOVs stored at G's nodes for goals (the paper: "the FOV is saved at every graph node"), nearest to s
   in the roadmap metric first;
3. while s and no goal share a component: add a batch of uniform samples connected to their k nearest, retry
   connecting s, and ask the planner's *goal sampler* for new goal states, connected like any other node;
4. return the shortest path from s to the goals (Dijkstra).

The planners differ only in the goal sampler: FOV-PRM lifts VI-tree positions by IK, VIR lifts positions from its
linked clusters, and the PRM baseline has none: it checks the FOV of every new batch node instead.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext, acceptance_threshold
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.status import Status
from vistamp_ros.visibility.fov import sees_many, visible_fraction_exact
from vistamp_ros.geometry.primitives import Cone

GoalSampler = Callable[[PlanningContext, Sphere, float, np.random.Generator], np.ndarray]


@dataclass(frozen=True)
class RoadmapOptions:
    n_batch: int = 50  # samples added per iteration (authors' code: batches of 50)
    k_nearest: int = 10  # connections per new node (authors' code: k = 10)
    max_edge_length: float = 3.0  # in the robot's weighted metric; longer candidate edges are skipped
    check_batch_fovs: bool = False  # PRM baseline: every new node's FOV is checked as it is added
    max_goal_candidates: int = 400  # stored FOVs fully tested per scan (nearest in C-space first)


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


def add_states(ctx: PlanningContext, roadmap: Roadmap, states: np.ndarray) -> np.ndarray:
    """Insert already-validated states with their beams (the stored FOVs) and return their ids."""
    if len(states) == 0:
        return np.zeros(0, dtype=np.int64)
    apex, axis = ctx.beams(states)
    return roadmap.add_nodes(states, apex, axis)


def goals_among(ctx: PlanningContext, roadmap: Roadmap, ids: np.ndarray, target: Sphere, alpha: float,
                limit: int) -> np.ndarray:
    """The ids (subset of ``ids``) whose stored FOV sees the target: cheap cone filter, 100-point test, exact test."""
    if len(ids) == 0:
        return ids
    apex, axis = roadmap.apex[ids], roadmap.axis[ids]
    keep = ctx.candidates_in_beam(apex, axis, target, alpha)
    ids = ids[keep][:limit]
    if len(ids) == 0:
        return ids
    ctx.counters.fov_checks += len(ids)
    coarse = sees_many(roadmap.apex[ids], roadmap.axis[ids], ctx.fov, target, ctx.occluder, alpha - 0.1,
                       ctx.alpha_samples)
    out = [i for i in ids[coarse]
           if visible_fraction_exact(Cone(roadmap.apex[i], roadmap.axis[i], ctx.fov), target, ctx.occluder)
           >= acceptance_threshold(alpha)]
    return np.asarray(out, dtype=np.int64)


def search_roadmap(ctx: PlanningContext, roadmap: Roadmap, start: np.ndarray, target: Sphere, alpha: float,
                   rng: np.random.Generator, deadline: float, options: RoadmapOptions,
                   goal_sampler: GoalSampler | None) -> SearchOutcome:
    """One query against the persistent roadmap (see the module docstring). The roadmap keeps what it learns."""
    counters = ctx.counters
    n_before, m_before = roadmap.n_nodes, roadmap.n_edges
    t0 = time.perf_counter()
    s = int(add_states(ctx, roadmap, start[None])[0])
    connect_nodes(ctx, roadmap, np.array([s]), options)
    counters.add_time("connect_start", time.perf_counter() - t0)

    t1 = time.perf_counter()
    # Scan stored FOVs, nodes connected to s first, then nearest in C-space.
    ids = np.arange(roadmap.n_nodes, dtype=np.int64)
    labels = roadmap.component_labels()
    order = np.lexsort((roadmap.distance(roadmap.nodes, start), labels != labels[s]))
    goals = list(goals_among(ctx, roadmap, ids[order], target, alpha, options.max_goal_candidates))
    counters.add_time("scan", time.perf_counter() - t1)

    iterations = 0
    while not _connected_to_any(roadmap, s, goals):
        if time.perf_counter() >= deadline:
            return SearchOutcome.timed_out(
                f"no roadmap path from the start to a state that sees the target in time "
                f"({len(goals)} goal states found, roadmap {roadmap.n_nodes} nodes)",
                **_stats(roadmap, n_before, m_before, iterations, len(goals)))
        iterations += 1
        tg = time.perf_counter()
        batch = ctx.sample(rng, options.n_batch)
        batch = batch[ctx.valid_many(batch)]
        new_ids = add_states(ctx, roadmap, batch)
        connect_nodes(ctx, roadmap, new_ids, options)
        if len(roadmap.neighbors(s)[0]) == 0:
            connect_nodes(ctx, roadmap, np.array([s]), options)
        if options.check_batch_fovs:
            goals.extend(goals_among(ctx, roadmap, new_ids, target, alpha, len(new_ids)))
        counters.add_time("grow", time.perf_counter() - tg)
        if goal_sampler is not None:
            ts = time.perf_counter()
            new_goals = goal_sampler(ctx, target, alpha, rng)
            if len(new_goals):
                goal_ids = add_states(ctx, roadmap, new_goals)
                connect_nodes(ctx, roadmap, goal_ids, options)
                goals.extend(int(g) for g in goal_ids)
            counters.add_time("goal_sampling", time.perf_counter() - ts)
    found = roadmap.shortest_path(s, np.asarray(goals, dtype=np.int64))
    if found is None:  # cannot happen after the connectivity test, but never return a wrong success
        return SearchOutcome(Status.PLANNING_FAILED, "internal: connected goal without a path")
    node_ids, _ = found
    counters.goals_found += len(goals)
    return SearchOutcome.found(roadmap.nodes[node_ids], **_stats(roadmap, n_before, m_before, iterations,
                                                                 len(goals)))


def _connected_to_any(roadmap: Roadmap, s: int, goals: list[int]) -> bool:
    return any(roadmap.connected(s, g) for g in goals)


def _stats(roadmap: Roadmap, n_before: int, m_before: int, iterations: int, n_goals: int) -> dict:
    return {"roadmap_nodes": roadmap.n_nodes, "roadmap_edges": roadmap.n_edges,
            "nodes_added": roadmap.n_nodes - n_before, "edges_added": roadmap.n_edges - m_before,
            "iterations": iterations, "goal_states": n_goals}
