"""Graph operations of the roadmap planners: insert checked states with their stored FOVs, connect them to their k
nearest by checked edges, add a chain of checked via states. Shared by the search loop and its extensions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.planning.query import Query
from vistamp_ros.planning.roadmap import Roadmap


@dataclass(frozen=True)
class ConnectOptions:
    k_nearest: int = 10  # connections per new node (authors' code: k = 10)
    max_edge_length: float = 3.0  # in the robot's weighted metric; longer candidate edges are skipped


def add_states(query: Query, roadmap: Roadmap, states: np.ndarray) -> np.ndarray:
    """Insert already-validated states with their beams (the stored FOVs) and return their ids."""
    if len(states) == 0:
        return np.zeros(0, dtype=np.int64)
    apex, axis = query.world.beams(states)
    return roadmap.add_nodes(states, apex, axis)


def connect_nodes(query: Query, roadmap: Roadmap, ids: np.ndarray, options: ConnectOptions) -> int:
    """Connect each node to its k nearest (collision-checked); stops at the query's deadline. Returns the number
    of edges added."""
    added = 0
    if roadmap.n_nodes < 2:
        return 0
    k = min(options.k_nearest + 1, roadmap.n_nodes)
    nbrs, dists = roadmap.nearest(roadmap.nodes[ids], k)
    nbrs, dists = np.atleast_2d(nbrs), np.atleast_2d(dists)
    node_ok, box = roadmap.node_ok, (query.node_ok if query.confined else None)
    for row, i in enumerate(ids):
        if row and query.expired():
            break
        node_edges = 0
        # An edge inside one component adds no connectivity, only path quality (which shortcutting restores): once
        # a node has one edge, skip candidates already in its component. Not between two nodes of a confined
        # query's joint box (``Query.confined``): the components do not know which of their paths stay inside it.
        both_in_box = box(roadmap.nodes[np.maximum(nbrs[row], 0)]) & box(roadmap.nodes[i]) if box is not None \
            else np.zeros(len(nbrs[row]), dtype=bool)
        for j, d, keep in zip(nbrs[row], dists[row], both_in_box):
            if j < 0 or j == i or d > options.max_edge_length or not node_ok[j] or roadmap.has_edge(i, j):
                continue
            if node_edges and not keep and roadmap.connected(i, j):
                continue
            if query.edge_valid(roadmap.nodes[j], roadmap.nodes[i]):
                roadmap.add_edge(i, j, float(d))
                added += 1
                node_edges += 1
    return added


def node_at(query: Query, roadmap: Roadmap, q: np.ndarray, options: ConnectOptions) -> int:
    """The id of the node equal to ``q``, added (and connected to its k nearest) if there is none."""
    if roadmap.n_nodes:
        nbr, dist = roadmap.nearest(q[None], 1)
        if dist[0, 0] < 1e-9:
            return int(nbr[0, 0])
    j = int(add_states(query, roadmap, q[None])[0])
    connect_nodes(query, roadmap, np.array([j]), options)
    return j


def add_chain(query: Query, roadmap: Roadmap, i: int, chain: list[np.ndarray], j: int) -> None:
    """Add the checked via states of ``chain`` (which ends at node j's state) as nodes, and its edges from i."""
    prev = i
    for k, v in enumerate(chain):
        nxt = j if k == len(chain) - 1 else int(add_states(query, roadmap, np.asarray(v)[None])[0])
        roadmap.add_edge(prev, nxt, float(roadmap.distance(roadmap.nodes[prev][None], v)[0]))
        prev = nxt


def accepted(roadmap: Roadmap, ids, node_ok) -> list[int]:
    """The ids whose states ``node_ok`` (a ``JointBox``, or None: all) accepts."""
    ids = np.asarray(ids, dtype=np.int64)
    if node_ok is not None and len(ids):
        ids = ids[node_ok(roadmap.nodes[ids])]
    return [int(i) for i in ids]


def path_to_goals(query: Query, roadmap: Roadmap, s: int, goals: list[int]):
    """The shortest path from s to a goal through the nodes ``query.node_ok`` accepts, or None (cheap union-find
    test first). Edges not yet checked in the current world (the roadmap outlived a scene change) are checked on
    the path found, in order: a colliding one is blocked and the search runs again (Lazy PRM's repair)."""
    goals = np.asarray(goals, dtype=np.int64)
    while connected_to_any(roadmap, s, goals):
        found = roadmap.shortest_path(s, goals, box=query.node_ok)
        if found is None:
            return None
        for a, b in roadmap.unverified_edges(found[0]):
            if not query.edge_valid(roadmap.nodes[a], roadmap.nodes[b]):
                roadmap.block_edge(a, b)
                break
            roadmap.mark_verified(a, b)
        else:
            return found
    return None


def has_usable_edge(query: Query, roadmap: Roadmap, s: int) -> bool:
    """Does node s have an edge to a valid node that ``query.node_ok`` accepts (any edge, without a box)?"""
    nbrs = roadmap.neighbors(s)[0]
    nbrs = nbrs[roadmap.node_ok[nbrs]]
    return bool(len(nbrs)) if query.node_ok is None else bool(np.any(query.node_ok(roadmap.nodes[nbrs])))


def connected_to_any(roadmap: Roadmap, s: int, goals: list[int]) -> bool:
    return any(roadmap.connected(s, g) for g in goals)
