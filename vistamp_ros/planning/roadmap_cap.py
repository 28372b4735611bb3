"""The growth policy of the persistent roadmaps: a cap on nodes and on size, and what is dropped at the cap.

Every FOV-PRM / PRM / VIR query adds the nodes it sampled to the planner's aggregated roadmap (the paper's
multi-query design), so without a bound any client could grow it, and its file, without limit with infeasible
requests. After each query the session calls ``enforce_cap``: while the roadmap holds at most ``max_nodes`` nodes
and its arrays at most ``max_mb`` MB nothing happens; above either, it is pruned back to ``prune_to`` of the cap
(hysteresis: not a prune at every query). Between two checks a roadmap can exceed the cap by one query's growth.

What is dropped (the least useful first): a roadmap node is useful by what it connects, so nodes are ranked by
the size of their connected component (largest first: the component that holds the common starts and stored
goal FOVs), then by their degree, then by age (older first: they have been kept by more queries), and the top
ones are kept. Isolated nodes and small components go first; a single giant component is thinned from its
least-connected nodes. Kept nodes keep their edges, stored FOVs and validity (``Roadmap.subgraph``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.planning.roadmap import Roadmap


@dataclass(frozen=True)
class RoadmapCap:
    # ours, a bound rather than a tuned value: a roadmap that had served many queries held 39k nodes when five
    # infeasible 20 s requests grew it to 154k (issue 23); 100k nodes leave room for growth and bound memory
    max_nodes: int = 100_000
    max_mb: float = 64.0  # MB of the arrays a save writes (uncompressed: the file is smaller)
    prune_to: float = 0.9  # share of the cap kept after a prune


EDGE_BYTES = 24  # two int64 ids and a float64 weight


def node_bytes(rm: Roadmap) -> int:
    """Per node: the configuration, beam apex and axis (float64) and its validity flag."""
    return 8 * rm.dof + 8 * 6 + 1


def roadmap_megabytes(rm: Roadmap) -> float:
    """Size of the arrays ``Roadmap.save`` writes, uncompressed (an upper bound of the file's size)."""
    return (rm.n_nodes * node_bytes(rm) + rm.n_edges * EDGE_BYTES) / 1e6


def usefulness_order(rm: Roadmap) -> np.ndarray:
    """Node ids, most useful first: component size, then degree, descending; then id (older first)."""
    n = rm.n_nodes
    labels = rm.component_labels()
    component_size = np.bincount(labels, minlength=n)[labels]
    u, v, _ = rm.edges
    degree = np.bincount(u, minlength=n) + np.bincount(v, minlength=n)
    return np.lexsort((np.arange(n), -degree, -component_size))  # the last key sorts first


def keep_most_useful(rm: Roadmap, n_keep: int) -> np.ndarray:
    """(n,) bool: the ``n_keep`` most useful nodes (``usefulness_order``)."""
    keep = np.zeros(rm.n_nodes, dtype=bool)
    keep[usefulness_order(rm)[:max(0, int(n_keep))]] = True
    return keep


def enforce_cap(rm: Roadmap, cap: RoadmapCap) -> tuple[Roadmap, str | None]:
    """(the roadmap, None) when within the cap; else (a pruned copy, a sentence saying what was dropped).

    The copy keeps the longest prefix of ``usefulness_order`` whose node count and size (its nodes and the edges
    between them) are within ``prune_to`` of the cap."""
    size = roadmap_megabytes(rm)
    if rm.n_nodes <= cap.max_nodes and size <= cap.max_mb:
        return rm, None
    order = usefulness_order(rm)
    rank = np.empty(rm.n_nodes, dtype=np.int64)
    rank[order] = np.arange(rm.n_nodes)
    u, v, _ = rm.edges
    # edges kept by a prefix of k nodes: those whose later-ranked end is < k
    edges_within = np.cumsum(np.bincount(np.maximum(rank[u], rank[v]), minlength=rm.n_nodes))
    k = np.arange(1, rm.n_nodes + 1)
    megabytes = (k * node_bytes(rm) + EDGE_BYTES * edges_within) / 1e6
    fits = (k <= cap.prune_to * cap.max_nodes) & (megabytes <= cap.prune_to * cap.max_mb)
    n_keep = int(k[fits][-1]) if fits.any() else 0
    keep = np.zeros(rm.n_nodes, dtype=bool)
    keep[order[:n_keep]] = True
    pruned = rm.subgraph(keep)
    return pruned, (f"roadmap over its cap ({rm.n_nodes} nodes, {size:.1f} MB; cap {cap.max_nodes} nodes, "
                    f"{cap.max_mb:g} MB): pruned to {pruned.n_nodes} nodes, {pruned.n_edges} edges "
                    f"({roadmap_megabytes(pruned):.1f} MB), smallest components and least-connected nodes first")
