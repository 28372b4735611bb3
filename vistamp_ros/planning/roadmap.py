"""A growing, persistent roadmap graph for the PRM-family planners (PRM, FOV-PRM, VIR).

Metric: weighted Euclidean, ``d(a, b) = || w * (a - b) ||_2`` with per-joint weights ``w`` (the planners pass
``robot.joint_weights``; the reference weights base translation 9 and arm joint i 9 - i). Internally nodes are
stored twice: raw ``q`` and scaled ``x = w * q``, so that the metric is plain Euclidean on ``x``.

Nearest neighbours, two levels (no per-insert rebuild - the reference rebuilt its k-d tree on every insertion):
a static ``cKDTree`` over the first ``n_indexed`` nodes plus a numba brute-force scan of the tail added since;
the tree is rebuilt when the tail outgrows ``max(min_tail, rebuild_ratio * n_indexed)``, so every node is
re-indexed O(log n) times in all (amortised O(log n) work per insert). Measured (2 shared cores, uniform 9-D points,
the worst case for a k-d tree), per 10-NN query: 50k nodes - brute force ~1.1 ms, cKDTree ~0.7 ms single / ~0.1 ms
batched; 5k nodes - brute force ~35 us, cKDTree ~0.1 ms; a 50k-node rebuild ~25 ms. Hence brute force for a tail of
up to ~1k nodes and the tree for the bulk, queried in batches where the planner can.

Edges: adjacency dicts (neighbour -> weight) for O(1) membership plus flat arrays from which a CSR is built lazily
for a bidirectional Dijkstra (numba, binary heaps, the start side against all goals at once); edges added since
the last build go to a small tail CSR, so a query that adds a start node and a few edges does not re-sort all of
them. Components: union-find with path halving and union by size. Per node: the stored FOV (flashlight apex/axis, NaN
until set), so FOV scans need no FK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from vistamp_ros.planning.cache_io import CorruptCacheError, cache_key, load_npz_checked, save_npz_atomic

FORMAT_KIND = "roadmap"
FORMAT_VERSION = 2  # 2: no per-target caches; node validity and the scene version it holds for


def roadmap_key(scene, robot, extra: str = "") -> str:
    """Cache key of a roadmap: the scene geometry, the robot (name, limits, weights, and its kinematics and collision
    geometry: `RobotModel.content_hash`) and planner-specific text (e.g. the collision checker's resolution)."""
    return cache_key("roadmap", scene.content_hash(), getattr(robot, "name", ""), getattr(robot, "content_hash", ""),
                     np.asarray(robot.lower, dtype=float).tolist(), np.asarray(robot.upper, dtype=float).tolist(),
                     np.asarray(robot.joint_weights, dtype=float).tolist(), extra)


@nb.njit(cache=True)
def _csr(src, dst, w, n):
    """CSR (indptr (n+1,), indices, weights) of the half-edges src -> dst by a counting sort over src (stable: a
    node's neighbours keep the edge order, as ``np.argsort(src, kind="stable")`` would give, in O(m + n))."""
    indptr = np.zeros(n + 1, dtype=np.int64)
    for k in range(src.shape[0]):
        indptr[src[k] + 1] += 1
    for i in range(n):
        indptr[i + 1] += indptr[i]
    pos = indptr[:-1].copy()
    idx = np.empty(src.shape[0], dtype=np.int64)
    ww = np.empty(src.shape[0], dtype=np.float64)
    for k in range(src.shape[0]):
        p = pos[src[k]]
        idx[p], ww[p] = dst[k], w[k]
        pos[src[k]] = p + 1
    return indptr, idx, ww


@nb.njit(cache=True)
def _brute_knn(X, lo, hi, Q, k):
    """k nearest rows of X[lo:hi] to each row of Q (squared distances, ascending); -1 / inf pad."""
    m = Q.shape[0]
    idx = np.full((m, k), -1, dtype=np.int64)
    d2 = np.full((m, k), np.inf)
    for a in range(m):
        for i in range(lo, hi):
            s = 0.0
            for j in range(X.shape[1]):
                t = X[i, j] - Q[a, j]
                s += t * t
            if s < d2[a, k - 1]:
                p = k - 1
                while p > 0 and d2[a, p - 1] > s:
                    d2[a, p] = d2[a, p - 1]
                    idx[a, p] = idx[a, p - 1]
                    p -= 1
                d2[a, p] = s
                idx[a, p] = i
    return idx, d2


@nb.njit(cache=True, inline="always")
def _heap_push(hk, hv, size, key, v):
    i = size  # sift up
    while i > 0:
        p = (i - 1) // 2
        if hk[p] > key:
            hk[i], hv[i] = hk[p], hv[p]
            i = p
        else:
            break
    hk[i], hv[i] = key, v
    return size + 1


@nb.njit(cache=True, inline="always")
def _heap_pop(hk, hv, size):
    key, u = hk[0], hv[0]
    size -= 1
    if size > 0:  # sift the last element down from the root
        lk, lv = hk[size], hv[size]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= size:
                break
            if c + 1 < size and hk[c + 1] < hk[c]:
                c += 1
            if hk[c] < lk:
                hk[i], hv[i] = hk[c], hv[c]
                i = c
            else:
                break
        hk[i], hv[i] = lk, lv
    return key, u, size


@nb.njit(cache=True)
def _bidirectional_dijkstra(indptr, indices, weights, tail_ptr, tail_idx, tail_w, n, start, goals, allowed, Q, lo,
                            hi):
    """Bidirectional Dijkstra between ``start`` and the set ``goals`` over the union of two CSR adjacencies (the
    indexed edges and the tail added since), with lazy-deletion binary heaps: side 0 grows from the start, side 1
    from every goal at once, always the side whose heap top is lower. Each relaxed edge u -> v that reaches a node
    labelled by the other side offers the path cost d_side(u) + w + d_other(v) as ``best``; the search stops once
    the two heap tops sum to at least ``best`` (heap tops bound every unsettled label from below, so no cheaper
    path remains). In a roadmap this settles a few thousand nodes where a one-sided search settles most of the
    start's component. With no goals it is plain Dijkstra from the start, run to exhaustion.

    A node v other than the start is never entered if ``allowed[v]`` is False or ``Q[v]`` leaves the box
    [lo, hi] (tested when v is first reached); the caller removes goals that fail this. Returns (meeting node or
    -1, pred towards the start (n,), pred towards a goal (n,), best cost, start-side distances (n,))."""
    inside = np.zeros(n, dtype=np.int8)  # 0 untested, 1 enterable, 2 not
    inside[start] = 1
    dist = np.full((2, n), np.inf)
    pred = np.full((2, n), -1, dtype=np.int64)
    done = np.zeros((2, n), dtype=np.bool_)
    cap = indices.shape[0] + tail_idx.shape[0] + goals.shape[0] + 2
    hk = np.empty((2, cap))
    hv = np.empty((2, cap), dtype=np.int64)
    size = np.zeros(2, dtype=np.int64)
    n_main = indptr.shape[0] - 1  # nodes added after the indexed CSR was built have edges in the tail only
    dist[0, start] = 0.0
    size[0] = _heap_push(hk[0], hv[0], 0, 0.0, start)
    best, meet = np.inf, -1
    for g in goals:
        if dist[1, g] > 0.0:
            dist[1, g] = 0.0
            size[1] = _heap_push(hk[1], hv[1], size[1], 0.0, g)
        if g == start:
            best, meet = 0.0, start
    while True:
        top0 = hk[0, 0] if size[0] > 0 else np.inf
        top1 = hk[1, 0] if size[1] > 0 else np.inf
        if goals.shape[0] > 0:
            if top0 + top1 >= best or (size[0] == 0 or size[1] == 0):
                break
            side = 0 if top0 <= top1 else 1
        else:
            if size[0] == 0:
                break
            side = 0
        key, u, sz = _heap_pop(hk[side], hv[side], size[side])
        size[side] = sz
        if done[side, u] or key > dist[side, u]:
            continue
        done[side, u] = True
        e0, e1 = (indptr[u], indptr[u + 1]) if u < n_main else (0, 0)
        t0, t1 = tail_ptr[u], tail_ptr[u + 1]
        for k in range(e0, e1 + t1 - t0):
            if k < e1:
                v, nd = indices[k], key + weights[k]
            else:
                v, nd = tail_idx[k - e1 + t0], key + tail_w[k - e1 + t0]
            if inside[v] == 0:
                inside[v] = 1 if allowed[v] else 2
                if inside[v] == 1:
                    for j in range(Q.shape[1]):
                        if not (lo[j] <= Q[v, j] <= hi[j]):
                            inside[v] = 2
                            break
            if inside[v] == 2:
                continue
            if nd < dist[side, v]:
                dist[side, v] = nd
                pred[side, v] = u
                size[side] = _heap_push(hk[side], hv[side], size[side], nd, v)
            through = nd + dist[1 - side, v]
            if through < best:
                best, meet = through, v
    return meet, pred[0], pred[1], best, dist[0]


@dataclass(frozen=True)
class JointBox:
    """Axis-aligned joint box [lo, hi] (dof,); called on states (m, dof) it says which lie inside."""

    lo: np.ndarray
    hi: np.ndarray

    def __call__(self, Q) -> np.ndarray:
        Q = np.asarray(Q, dtype=np.float64)
        return np.all((Q >= self.lo) & (Q <= self.hi), axis=-1)


class Roadmap:
    """Nodes (configurations), undirected weighted edges, components, caches. Ids are 0..n-1 in insertion order."""

    def __init__(self, dof: int, weights=None, key: str = "", capacity: int = 1024,
                 rebuild_ratio: float = 0.25, min_tail: int = 1024):
        self.dof = int(dof)
        w = np.ones(self.dof) if weights is None else np.asarray(weights, dtype=np.float64).reshape(self.dof)
        if not np.all(np.isfinite(w) & (w > 0)):
            raise ValueError("roadmap weights must be positive and finite")
        self.weights = w
        self.key = key
        self.rebuild_ratio, self.min_tail = float(rebuild_ratio), int(min_tail)
        cap = max(16, int(capacity))
        self._n = 0
        self._q = np.empty((cap, self.dof))
        self._x = np.empty((cap, self.dof))
        self._apex = np.full((cap, 3), np.nan)
        self._axis = np.full((cap, 3), np.nan)
        self._uf = np.arange(cap, dtype=np.int64)
        self._uf_size = np.ones(cap, dtype=np.int64)
        self._adj: list[dict[int, float]] = []
        self._eu, self._ev, self._ew = np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty(cap)
        self._m = 0
        self._blocked: set[tuple[int, int]] = set()  # edges found colliding (see block_edge)
        # Scene changes (``revalidate``): the nodes valid in the current world, and per edge the world version it
        # was last checked in; an edge checked in an older world is verified lazily when a path uses it.
        self._node_ok = np.ones(cap, dtype=bool)
        self._edge_version = np.zeros(cap, dtype=np.int64)
        self._edge_id: dict[tuple[int, int], int] = {}
        self.world_version = 0
        self.scene_version = ""  # content hash of the scene whose validity the nodes carry (saved with them)
        self._labels: np.ndarray | None = None  # component_labels() until the next node or merge
        self._csr = None
        self._kd: cKDTree | None = None
        self._kd_n = 0
        self.n_kd_rebuilds = 0

    # ---- nodes ---------------------------------------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return self._n

    @property
    def n_edges(self) -> int:
        return self._m

    @property
    def nodes(self) -> np.ndarray:
        """(n, dof) view of the configurations (do not modify)."""
        return self._q[: self._n]

    @property
    def apex(self) -> np.ndarray:
        return self._apex[: self._n]

    @property
    def axis(self) -> np.ndarray:
        return self._axis[: self._n]

    def _grow(self, need: int) -> None:
        cap = len(self._q)
        if need <= cap:
            return
        new = max(need, 2 * cap)

        def grow(a, fill):
            b = np.full((new,) + a.shape[1:], fill, dtype=a.dtype)
            b[:cap] = a
            return b

        self._q, self._x = grow(self._q, 0.0), grow(self._x, 0.0)
        self._apex, self._axis = grow(self._apex, np.nan), grow(self._axis, np.nan)
        self._node_ok = grow(self._node_ok, True)
        self._uf = np.concatenate([self._uf, np.arange(cap, new, dtype=np.int64)])
        self._uf_size = grow(self._uf_size, 1)

    def add_nodes(self, Q, apex=None, axis=None) -> np.ndarray:
        """Append configurations (k, dof) (optionally their beam apex/axis (k,3)); returns their ids (k,)."""
        Q = np.asarray(Q, dtype=np.float64).reshape(-1, self.dof)
        if not np.all(np.isfinite(Q)):
            raise ValueError("roadmap nodes must be finite")
        k, n0 = len(Q), self._n
        self._grow(n0 + k)
        self._q[n0 : n0 + k] = Q
        self._x[n0 : n0 + k] = Q * self.weights
        self._adj.extend({} for _ in range(k))
        self._n = n0 + k
        self._labels = None
        ids = np.arange(n0, n0 + k)
        if apex is not None or axis is not None:
            self.set_flashlight(ids, apex, axis)
        return ids

    def set_flashlight(self, ids, apex, axis) -> None:
        ids = np.asarray(ids, dtype=np.int64)
        self._apex[ids] = np.asarray(apex, dtype=np.float64).reshape(-1, 3)
        self._axis[ids] = np.asarray(axis, dtype=np.float64).reshape(-1, 3)

    def distance(self, a, b) -> np.ndarray:
        """Weighted Euclidean distance between configurations (broadcasting over leading dims)."""
        return np.linalg.norm((np.asarray(a) - np.asarray(b)) * self.weights, axis=-1)

    # ---- nearest neighbours ------------------------------------------------------------------------------------
    def _maybe_reindex(self) -> None:
        tail = self._n - self._kd_n
        if tail > max(self.min_tail, self.rebuild_ratio * self._kd_n):
            self._kd = cKDTree(self._x[: self._n].copy())
            self._kd_n = self._n
            self.n_kd_rebuilds += 1

    def nearest(self, Q, k: int) -> tuple[np.ndarray, np.ndarray]:
        """k nearest nodes of each query configuration: (ids (m,k), dists (m,k)) ascending; -1 / inf when n < k.

        A 1-D query returns (k,) arrays.
        """
        Q = np.asarray(Q, dtype=np.float64)
        single = Q.ndim == 1
        X = Q.reshape(-1, self.dof) * self.weights
        k = int(k)
        if k <= 0:
            raise ValueError("k must be positive")
        self._maybe_reindex()
        ids = np.full((len(X), k), -1, dtype=np.int64)
        d2 = np.full((len(X), k), np.inf)
        if self._kd is not None and self._kd_n > 0:
            dd, ii = self._kd.query(X, k=k)
            dd, ii = dd.reshape(len(X), k), ii.reshape(len(X), k)
            valid = ii < self._kd_n
            ids[valid], d2[valid] = ii[valid], dd[valid] ** 2
        if self._n > self._kd_n:
            ti, td = _brute_knn(self._x, self._kd_n, self._n, np.ascontiguousarray(X), k)
            ids = np.concatenate([ids, ti], axis=1)
            d2 = np.concatenate([d2, td], axis=1)
            order = np.argsort(d2, axis=1, kind="stable")[:, :k]
            ids, d2 = np.take_along_axis(ids, order, 1), np.take_along_axis(d2, order, 1)
        dist = np.sqrt(d2)
        return (ids[0], dist[0]) if single else (ids, dist)

    # ---- edges and components ----------------------------------------------------------------------------------
    def has_edge(self, i: int, j: int) -> bool:
        return int(j) in self._adj[int(i)]

    def add_edge(self, i: int, j: int, weight: float | None = None) -> bool:
        """Add the undirected edge {i, j}; weight defaults to the metric distance. False if i == j or present."""
        i, j = int(i), int(j)
        if not (0 <= i < self._n and 0 <= j < self._n):
            raise IndexError(f"edge ({i}, {j}) outside 0..{self._n - 1}")
        if i == j or j in self._adj[i]:
            return False
        w = float(self.distance(self._q[i], self._q[j])) if weight is None else float(weight)
        if not (w >= 0.0 and np.isfinite(w)):
            raise ValueError(f"edge weight must be finite and >= 0, got {w}")
        self._adj[i][j] = w
        self._adj[j][i] = w
        if self._m == len(self._eu):
            grown = (np.concatenate([a, np.empty_like(a)]) for a in (self._eu, self._ev, self._ew, self._edge_version))
            self._eu, self._ev, self._ew, self._edge_version = grown
        self._eu[self._m], self._ev[self._m], self._ew[self._m] = i, j, w
        self._edge_version[self._m] = self.world_version  # added edges were checked in the current world
        self._edge_id[(min(i, j), max(i, j))] = self._m
        self._m += 1  # the CSR keeps its indexed edges; this one joins the tail (see _get_csr)
        self.union(i, j)
        return True

    def block_edge(self, i: int, j: int) -> None:
        """Exclude the edge {i, j} from shortest paths (the exact verifier found it colliding between the fast
        checker's samples). Components keep it (union-find cannot split), so a query may find its goals
        "connected" yet get no path: the search then keeps growing. Blocked edges are not saved."""
        self._blocked.add((min(int(i), int(j)), max(int(i), int(j))))
        self._csr = None

    def _blocked_mask(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """True where the edge {u[e], v[e]} is blocked."""
        if not self._blocked:
            return np.zeros(len(u), dtype=bool)
        lo, hi = np.minimum(u, v).astype(np.int64), np.maximum(u, v).astype(np.int64)
        blocked = np.array([a * self._n + b for a, b in self._blocked], dtype=np.int64)
        return np.isin(lo * self._n + hi, blocked)

    @property
    def n_blocked(self) -> int:
        return len(self._blocked)

    # ---- scene changes -----------------------------------------------------------------------------------------
    @property
    def node_ok(self) -> np.ndarray:
        """(n,) bool: the node's state is valid in the current world (read-only view)."""
        view = self._node_ok[: self._n]
        view.flags.writeable = False
        return view

    def revalidate(self, node_ok: np.ndarray, scene_version: str = "") -> None:
        """Adopt a new world: ``node_ok`` (n,) marks the nodes valid in it. Every edge becomes unverified (checked
        again, lazily, when a path uses it: ``unverified_edges`` / ``mark_verified`` / ``block_edge``), the blocks
        of the old world are lifted, and the components are rebuilt from the edges between valid nodes (so an
        obstacle that cuts the roadmap splits its components)."""
        node_ok = np.asarray(node_ok, dtype=bool).reshape(self._n)
        self._node_ok[: self._n] = node_ok
        self.world_version += 1
        self.scene_version = scene_version
        self._blocked.clear()
        u, v = self._eu[: self._m], self._ev[: self._m]
        live = node_ok[u] & node_ok[v]
        graph = coo_matrix((np.ones(int(live.sum())), (u[live], v[live])), shape=(self._n, self._n))
        _, labels = connected_components(graph, directed=False)
        first = np.full(labels.max() + 1 if self._n else 0, self._n, dtype=np.int64)
        np.minimum.at(first, labels, np.arange(self._n))  # the smallest node id of each component is its root
        self._uf[: self._n] = first[labels]
        self._uf_size[: self._n] = np.bincount(labels, minlength=len(first))[labels]
        self._labels = None
        self._csr = None

    def subgraph(self, keep) -> "Roadmap":
        """A new roadmap of the nodes ``keep`` (n,) bool marks, in their order, with their stored FOVs, validity and
        the edges between them (blocked ones left out, as ``save`` does); each edge keeps the world version it was
        checked in, and the components are those of the kept edges between valid nodes."""
        keep = np.asarray(keep, dtype=bool).reshape(self._n)
        new_id = np.cumsum(keep) - 1
        u, v, w = self._eu[: self._m], self._ev[: self._m], self._ew[: self._m]
        e = keep[u] & keep[v] & ~self._blocked_mask(u, v)
        out = Roadmap(self.dof, self.weights, key=self.key, capacity=max(16, int(keep.sum())),
                      rebuild_ratio=self.rebuild_ratio, min_tail=self.min_tail)
        out.add_nodes(self._q[: self._n][keep], self._apex[: self._n][keep], self._axis[: self._n][keep])
        for i, j, wij in zip(new_id[u[e]].tolist(), new_id[v[e]].tolist(), w[e].tolist()):
            out.add_edge(i, j, wij)
        out.scene_version = self.scene_version
        node_ok = self._node_ok[: self._n][keep]
        if not np.all(node_ok):
            out.revalidate(node_ok, self.scene_version)  # components of the valid nodes only
        out.world_version = self.world_version
        out._edge_version[: out._m] = self._edge_version[: self._m][e]
        return out

    def unverified_edges(self, path: list[int]) -> list[tuple[int, int]]:
        """The edges of ``path`` (consecutive node ids) not yet checked in the current world."""
        if self.world_version == 0:  # never revalidated: every edge was checked when it was added
            return []
        out = []
        for a, b in zip(path[:-1], path[1:]):
            e = self._edge_id[(min(a, b), max(a, b))]
            if self._edge_version[e] < self.world_version:
                out.append((int(a), int(b)))
        return out

    def mark_verified(self, i: int, j: int) -> None:
        self._edge_version[self._edge_id[(min(int(i), int(j)), max(int(i), int(j)))]] = self.world_version

    def neighbors(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        adj = self._adj[int(i)]
        return np.fromiter(adj.keys(), np.int64, len(adj)), np.fromiter(adj.values(), np.float64, len(adj))

    @property
    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u (E,), v (E,), w (E,)) in insertion order."""
        return self._eu[: self._m], self._ev[: self._m], self._ew[: self._m]

    def find(self, i: int) -> int:
        uf = self._uf
        i = int(i)
        while uf[i] != i:
            uf[i] = uf[uf[i]]
            i = int(uf[i])
        return i

    def union(self, i: int, j: int) -> None:
        a, b = self.find(i), self.find(j)
        if a == b:
            return
        if self._uf_size[a] < self._uf_size[b]:
            a, b = b, a
        self._uf[b] = a
        self._uf_size[a] += self._uf_size[b]
        self._labels = None

    def connected(self, i: int, j: int) -> bool:
        return self.find(i) == self.find(j)

    def component_labels(self) -> np.ndarray:
        """(n,) the union-find root of every node (equal labels = same connected component); read-only, cached
        until the next node or merge (the query loop asks several times per iteration)."""
        if self._labels is None:
            uf = self._uf[: self._n]
            while True:
                nxt = uf[uf]
                if np.array_equal(nxt, uf):
                    break
                uf[:] = nxt
            self._labels = uf.copy()
            self._labels.flags.writeable = False
        return self._labels

    # ---- shortest paths ----------------------------------------------------------------------------------------
    def _build_csr(self, lo: int, hi: int, n: int):
        """CSR (indptr (n+1,), indices, weights) of the undirected edges lo..hi-1, blocked ones at infinity."""
        u, v, w = self._eu[lo:hi], self._ev[lo:hi], self._ew[lo:hi]
        src = np.concatenate([u, v]).astype(np.int64)
        dst = np.concatenate([v, u]).astype(np.int64)
        ww = np.concatenate([w, w]).astype(np.float64)
        ww[self._blocked_mask(src, dst)] = np.inf
        return _csr(src, dst, ww, n)

    def _get_csr(self):
        """(indexed CSR, tail CSR). The indexed part covers the first ``m0`` edges and is rebuilt (a counting sort of
        all 2m half-edges, ~2 ms at 150k edges) only when the tail of edges added since outgrows ``max(4096, m0 / 8)``
        or an edge is blocked; the tail's CSR is rebuilt per query (the same counting sort, of the few tail edges)."""
        if self._csr is None or self._m - self._csr[1] > max(4096, self._csr[1] // 8):
            self._csr = (self._build_csr(0, self._m, self._n), self._m)
        main, m0 = self._csr
        return main, self._build_csr(m0, self._m, self._n)

    def _run_dijkstra(self, start: int, goals: np.ndarray, allowed: np.ndarray | None, box: "JointBox | None"):
        main, tail = self._get_csr()
        ok = self._node_ok[: self._n].copy()
        if allowed is not None:
            ok &= np.asarray(allowed, dtype=np.bool_)
        lo, hi = (np.full(self.dof, -np.inf), np.full(self.dof, np.inf)) if box is None else (box.lo, box.hi)
        return _bidirectional_dijkstra(*main, *tail, self._n, int(start), np.ascontiguousarray(goals, dtype=np.int64),
                                       ok, self._q[: self._n], np.asarray(lo, dtype=np.float64),
                                       np.asarray(hi, dtype=np.float64))

    def shortest_path(self, start: int, goals, allowed: np.ndarray | None = None,
                      box: "JointBox | None" = None) -> tuple[list[int], float] | None:
        """The cheapest path from ``start`` to any of ``goals`` (bidirectional Dijkstra): (node ids start..goal,
        cost) or None. The path may only pass through nodes valid in the current world (``node_ok``) that
        ``allowed`` (n,) bool marks and whose configurations lie in ``box``; the start is always allowed."""
        goals = np.atleast_1d(np.asarray(goals, dtype=np.int64))
        start = int(start)
        goals = goals[(goals >= 0) & (goals < self._n)]
        goals = goals[[self.connected(start, g) for g in goals]] if len(goals) else goals
        goals = goals[self._node_ok[goals]]
        if len(goals) and (allowed is not None or box is not None):
            keep = np.ones(len(goals), dtype=bool) if allowed is None else np.asarray(allowed, dtype=bool)[goals]
            if box is not None:
                keep &= box(self._q[goals])
            goals = goals[keep | (goals == start)]
        if len(goals) == 0:
            return None
        meet, to_start, to_goal, cost, _ = self._run_dijkstra(start, goals, allowed, box)
        if meet < 0:
            return None
        path = [int(meet)]
        while path[-1] != start:
            path.append(int(to_start[path[-1]]))
        path.reverse()
        while to_goal[path[-1]] >= 0:
            path.append(int(to_goal[path[-1]]))
        return path, float(cost)

    def reachable(self, start: int, box: "JointBox | None" = None) -> np.ndarray:
        """(n,) True for the nodes a path from ``start`` can reach. Without a box: the start's component (union-find).
        With one: only through valid nodes inside it (Dijkstra from the start, not entering the others), since the
        union-find components also join nodes through edges that leave the box."""
        if box is None:
            labels = self.component_labels()
            return labels == labels[int(start)]
        return np.isfinite(self._run_dijkstra(int(start), np.zeros(0, np.int64), None, box)[4])

    def distances_from(self, start: int) -> np.ndarray:
        """(n,) shortest-path costs from ``start`` (inf where unreachable)."""
        return self._run_dijkstra(int(start), np.zeros(0, np.int64), None, None)[4]

    # ---- persistence -------------------------------------------------------------------------------------------
    def save(self, path) -> str | None:
        """Atomic npz: nodes, stored FOVs, node validity and the scene version it is for, edges (blocked ones
        left out), weights, key. Returns where a non-file in the way was moved (``save_npz_atomic``)."""
        keep = ~self._blocked_mask(self._eu[: self._m], self._ev[: self._m])
        return save_npz_atomic(path, dict(
            kind=np.str_(FORMAT_KIND), format_version=np.int64(FORMAT_VERSION), key=np.str_(self.key),
            dof=np.int64(self.dof), weights=self.weights, q=self.nodes, apex=self.apex, axis=self.axis,
            node_ok=self.node_ok, scene_version=np.str_(self.scene_version),
            eu=self._eu[: self._m][keep], ev=self._ev[: self._m][keep], ew=self._ew[: self._m][keep],
        ))

    @classmethod
    def load(cls, path, expected_key: str) -> "Roadmap":
        """Inverse of ``save``; ``StaleCacheError`` on key mismatch, ``CorruptCacheError`` on a bad file."""
        a = load_npz_checked(path, expected_key, FORMAT_KIND, FORMAT_VERSION)
        try:
            dof = int(a["dof"])
            q, apex, axis, node_ok = a["q"], a["apex"], a["axis"], a["node_ok"]
            eu, ev, ew = a["eu"], a["ev"], a["ew"]
            n = len(q)
            ok = (q.shape == (n, dof) and apex.shape == (n, 3) and axis.shape == (n, 3) and node_ok.shape == (n,)
                  and eu.shape == ev.shape
                  == ew.shape and (len(eu) == 0 or (eu.min() >= 0 and ev.min() >= 0
                  and max(eu.max(), ev.max()) < n)))
            if not ok:
                raise ValueError("inconsistent array shapes")
            # (a beam not computed yet is NaN; an infinite one, or a NaN node, is damage)
            if not (np.all(np.isfinite(q)) and not np.isinf(apex).any() and not np.isinf(axis).any()):
                raise ValueError("non-finite nodes or infinite beams")
            if not (np.all(np.isfinite(ew)) and np.all(ew >= 0) and np.all(eu != ev)):
                raise ValueError("edge weights not finite and >= 0, or self-loops")
            rm = cls(dof, a["weights"], key=str(a["key"]), capacity=max(16, n))
            rm.add_nodes(q)
            rm._apex[:n], rm._axis[:n] = apex, axis
            for i, j, w in zip(eu.tolist(), ev.tolist(), ew.tolist()):
                rm.add_edge(i, j, w)
        except (KeyError, TypeError, ValueError) as exc:
            raise CorruptCacheError(f"{path}: malformed roadmap cache ({exc})") from exc
        rm.scene_version = str(a["scene_version"])
        if not np.all(node_ok):
            rm.revalidate(node_ok, rm.scene_version)
            rm.world_version = 0  # the edges were saved checked in that scene
            rm._edge_version[: rm._m] = 0
        return rm
