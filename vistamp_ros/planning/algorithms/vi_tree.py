"""The Visibility-Integrity tree (paper Sec. IV-A.1, Algorithms 1-3) with the reference implementation's defects fixed.

Construction (Alg. 2). The root is the workspace AABB. For a node with box ``b`` we draw ``S_in`` uniformly in ``b``
and ``S_out`` uniformly in the part of the workspace outside ``b`` but within beam range of it, and compute the
*outward VI*

    VI(S_in) = |{x in S_out : every p in S_in sees x}| / |{x in S_out : some p in S_in sees x}|

with one ray per (p, x) pair (``occluder.segments_clear``). The node is a leaf when ``VI > tau`` or when its
longest side is below ``min_side``; otherwise it is split at the midpoint of its longest axis. The recursion is
run level by level: the nodes of one depth are independent, and one compiled call classifies all of them
(``vi_tree_kernels.classify_nodes``, threads over nodes, each node with its own sample stream seeded from the
injected generator, so the tree does not depend on the thread count).

Deviations from the paper, all of them documented improvements:

* in-samples that fall inside an obstacle are dropped (a sensor cannot be there, and a point inside a box would
  see nothing, driving every box that touches a wall down to ``min_side``); out-samples inside obstacles are dropped
  too (no ray reaches them, so they never count - dropping them only saves rays);
* a box contained in one obstacle box/sphere, or whose in-samples are all inside obstacles (64 samples for a box
  already below ``min_side``), becomes a *solid* leaf with an empty visibility list and is never split; a free
  pocket smaller than ~1/n_inside of such a box is ignored;
* the VI is evaluated with early termination: ``|seen by all|`` only shrinks and ``|seen by any|`` only grows as
  in-samples are added, so the running ratio is an upper bound of the final one and the node is split as soon as it
  drops to ``tau``. The decision is identical to the full computation; the stored score of a split node is that
  upper bound. Out-samples already seen by some but not all in-samples are settled and receive no more rays;
* two exact geometric tests settle out-samples before any ray is cast (``hull_free``: the hull of the point and
  the in-samples' AABB meets no obstacle, so all rays are clear; ``shadow_blocked``: one obstacle box cuts every
  such segment, so all are blocked). On the test scenes they remove 80-95 % of the rays and the tree is identical
  with them switched off (tested). The remaining rays run as one ``Occluder.clear_matrix`` per chunk (in-samples x
  out-samples, each out-sample's segments tested against the few primitives near its hull with the in-samples);
* leaf-to-leaf visibility (Alg. 1) uses one ray between the leaves' *representative points*: the box centre, or,
  when the centre is inside an obstacle, the free in-sample nearest to it. It is computed once per unordered pair
  and stored SYMMETRIC (the reference filled one triangle only). Pairs farther apart than
  ``beam_range + half-diagonals`` are skipped (optional, on by default): no point of one leaf is within beam range
  of any point of the other, so such a pair can never produce a goal.

Visibility lists (Alg. 1, post-order intersection + insertion). Unrolling the recursion of Alg. 1 gives a closed
form: for nodes ``a`` and ``b`` that are not ancestor/descendant of one another, ``b`` ends up in ``a``'s list iff
every leaf under ``a`` sees every leaf under ``b`` (induction over the post-order: when ``a`` is processed, the lists
of its children contain exactly the already-processed nodes all of whose leaves are seen by all of their leaves,
and the insertion step makes the relation symmetric); no node is ever in its own or an ancestor's list. We store
only the symmetric leaf matrix (bit-packed, m x m bits) and evaluate a node's list on demand from it in
O(|leaves(a)| m / 8 + n) (leaves are numbered in DFS order, so every subtree owns a contiguous leaf range). The
property "list(v) == list(left) & list(right)" holds for every internal ``v`` and is tested against a literal
set-based transcription of Alg. 1.

Query (Alg. 3). Fractions are ``vol(box & ball) / vol(ball)`` - normalised, never raw m^3 - computed by quadrature
over a fixed grid of vertical columns of the ball, exact along z: see ``BallQuadrature``.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms import vi_tree_kernels as VK
from vistamp_ros.planning.cache_io import CorruptCacheError, cache_key, load_npz_checked, save_npz_atomic
from vistamp_ros.scene.model import Scene
from vistamp_ros.scene.solids import SolidTester

VI_TREE_FORMAT = 2  # 2: per-node splitmix64 sample streams (the same options give another tree than format 1)


# --------------------------------------------------------------------------------------------------------------
# Box-ball intersection volume
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BallQuadrature:
    """A fixed midpoint grid of vertical columns through the unit ball.

    Column k sits at (u_k, v_k) on an ``n x n`` grid of the square [-1,1]^2 with u^2+v^2 < 1 and spans
    z in [-h_k, h_k], h_k = sqrt(1 - u^2 - v^2). For a ball (c, r) and a box, the column lies in the box's x-y
    rectangle (half-open, [lo, hi)) or not, and its z-overlap with [lo_z, hi_z] is computed exactly, so

        vol(box & ball) ~= r^3 * A * sum_k [ (c_xy + r uv_k) in rect ] * overlap_k / r,   A = (2/n)^2.

    Normalising by the same quadrature of the whole ball (sum_k 2 h_k) makes the fractions of the leaves of any
    axis-aligned partition sum to exactly 1 (up to rounding) for a ball inside the partitioned box; the
    quadrature's own error vs the true volume is about 1e-3 relative for n = 128.
    """

    n: int = 128

    def columns(self) -> tuple[np.ndarray, np.ndarray]:
        g = (np.arange(self.n) + 0.5) / self.n * 2.0 - 1.0
        u, v = np.meshgrid(g, g, indexing="ij")
        u, v = u.ravel(), v.ravel()
        keep = u * u + v * v < 1.0
        uv = np.stack([u[keep], v[keep]], axis=1)
        return uv, np.sqrt(1.0 - np.einsum("ij,ij->i", uv, uv))


def _obstacle_aabbs(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(lo (B,3), hi (B,3)): boxes, ball AABBs and whole-mesh AABBs (each contains its obstacle)."""
    boxes = np.asarray(scene.boxes, dtype=np.float64).reshape(-1, 2, 3)
    sph = np.asarray(scene.spheres, dtype=np.float64).reshape(-1, 4)
    meshes = np.array([m.bounds for m in scene.meshes], dtype=np.float64).reshape(-1, 2, 3)
    lo = np.concatenate([boxes[:, 0], sph[:, :3] - sph[:, 3:], meshes[:, 0]])
    hi = np.concatenate([boxes[:, 1], sph[:, :3] + sph[:, 3:], meshes[:, 1]])
    return np.ascontiguousarray(lo), np.ascontiguousarray(hi)


# --------------------------------------------------------------------------------------------------------------
# The tree
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class VITreeOptions:
    """Parameters of the VI-tree. Defaults follow the paper / the authors' implementation.

    * ``n_samples = 600`` per node (the reference drew ~1200 on a GPU; 600 gives the same leaf count within ~4 %,
      measured), split into ``inside_fraction * n_samples`` in-samples and the rest outside-within-beam-range
      samples. (The paper's Alg. 2 draws n_samples of each; the in-set only gates "seen by all" and the out-set
      sets the resolution of the ratio, so 150 x 450 rays per node instead of 600 x 600.)
    * ``tau = 0.7``: the paper's leaf criterion (score > tau). ``min_side = 0.2`` m, where the paper and the
      authors' code use 0.1 m (double room: ~28k leaves and 19x the leaf pairs, ~530 s to build; 0.2 m gives
      ~6.4k leaves in ~5 s). A declared deviation.
    * ``beam_range = 3.0`` m: the flashlight range h (Sec. V); out-samples lie within it of the node's box.
    * ``pair_rays = 1``: rays per leaf pair (1 = the paper's centre-to-centre ray; k > 1 adds k - 1 rays between
      random points of the two boxes and takes the majority). ``prune_pairs_beyond_range``: see the module docstring.
    * ``max_depth``: a safety net only (min_side ends the recursion). ``seed``: used when no rng is injected.
    * Not part of the cache key, since they do not change the tree: ``first_chunk_rays`` / ``rays_per_chunk``
      (the VI matrix is cast in chunks that start at the first size and double: early-termination granularity vs.
      per-call overhead), ``geometric_shortcuts`` / ``hull_slices`` (the exact ``hull_free`` / ``shadow_blocked``
      tests that settle out-samples without rays).

    Measured cost with the defaults (2 cores, otherwise idle): ``config/scenes/double_room`` (90 boxes) -> 6405
    leaves, 2.7e7 VI rays + 1.4e7 leaf-pair rays (2.8e8 more settled by the geometric tests), 5.4e6 visible leaf
    pairs, 4.8 s (2.8 s structure, 2.0 s leaf pairs; 8.5 s on one thread); ``ur5_cell`` -> 1144 leaves, 0.65 s.
    (Paper's min_side = 0.1 m on the double room, measured with an older ray kernel: 27.7k leaves, 4.8e8 rays,
    ~530 s.)
    """

    n_samples: int = 600
    inside_fraction: float = 0.25
    tau: float = 0.7
    min_side: float = 0.2
    beam_range: float = 3.0
    pair_rays: int = 1
    prune_pairs_beyond_range: bool = True
    max_depth: int = 48
    rays_per_chunk: int = 1 << 18
    first_chunk_rays: int = 1 << 11
    geometric_shortcuts: bool = True
    hull_slices: int = 8
    seed: int = 0

    def __post_init__(self) -> None:
        if self.n_samples < 4 or not (0.0 < self.inside_fraction < 1.0):
            raise ValueError("VITreeOptions: need n_samples >= 4 and 0 < inside_fraction < 1")
        if not (0.0 <= self.tau <= 1.0) or self.min_side <= 0 or self.beam_range <= 0 or self.pair_rays < 1:
            raise ValueError("VITreeOptions: need 0 <= tau <= 1, min_side > 0, beam_range > 0, pair_rays >= 1")
        if self.hull_slices < 1 or self.first_chunk_rays < 1 or self.rays_per_chunk < 1:
            raise ValueError("VITreeOptions: hull_slices, first_chunk_rays and rays_per_chunk must be >= 1")

    @property
    def n_inside(self) -> int:
        return max(1, int(round(self.n_samples * self.inside_fraction)))

    @property
    def n_outside(self) -> int:
        return max(1, self.n_samples - self.n_inside)


_NOT_IN_KEY = ("rays_per_chunk", "first_chunk_rays", "geometric_shortcuts", "hull_slices")


def vi_tree_key(scene: Scene, options: VITreeOptions) -> str:
    """Cache key: sha of the scene geometry hash and every option that affects the tree (including the seed;
    not the ray chunk sizes)."""
    opts = {k: v for k, v in asdict(options).items() if k not in _NOT_IN_KEY}
    return cache_key("vi_tree", VI_TREE_FORMAT, scene.content_hash(), opts)


@dataclass
class VITree:
    """A built VI-tree. Node ids are in DFS pre-order (a subtree with root v owns ids [v, v + size)); leaves are
    numbered 0..m-1 in DFS order, so node v's leaves are leaf indices [leaf_lo[v], leaf_hi[v]).

    Arrays: ``boxes (n,2,3)``, ``children (n,2)`` (-1 for leaves), ``parent (n,)`` (-1 for the root),
    ``split_axis (n,)`` (-1 for leaves), ``is_leaf``, ``is_solid (n,)`` bool, ``score (n,)`` (NaN if not computed),
    ``leaf_nodes (m,)`` node id of each leaf, ``node_leaf (n,)`` leaf index of a leaf node (-1 otherwise),
    ``leaf_points (m,3)`` representative points, ``leaf_vis_packed (m, ceil(m/8))`` the symmetric leaf visibility
    matrix (``np.packbits`` rows).
    """

    boxes: np.ndarray
    children: np.ndarray
    parent: np.ndarray
    split_axis: np.ndarray
    is_leaf: np.ndarray
    is_solid: np.ndarray
    score: np.ndarray
    leaf_nodes: np.ndarray
    node_leaf: np.ndarray
    leaf_lo: np.ndarray
    leaf_hi: np.ndarray
    leaf_points: np.ndarray
    leaf_vis_packed: np.ndarray
    key: str
    options: VITreeOptions
    stats: dict = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return len(self.boxes)

    @property
    def n_leaves(self) -> int:
        return len(self.leaf_nodes)



def build_vi_tree(scene: Scene, occluder, options: VITreeOptions | None = None,
                  rng: np.random.Generator | None = None) -> VITree:
    """Algorithm 1 (with Alg. 2 for the recursion): build the tree and its leaf visibility.

    ``occluder`` is anything with ``segments_clear(starts (N,3), ends (N,3)) -> bool (N,)``. ``rng`` defaults to
    ``np.random.default_rng(options.seed)`` so that a cached tree is reproducible from its key.
    """
    options = options or VITreeOptions()
    rng = rng if rng is not None else np.random.default_rng(options.seed)
    t0 = time.perf_counter()
    builder = _Builder(scene, occluder, options, rng)
    builder.build_structure()
    t1 = time.perf_counter()
    leaf_vis_packed = builder.leaf_pair_visibility()
    t2 = time.perf_counter()
    tree = builder.finish(leaf_vis_packed, vi_tree_key(scene, options))
    tree.stats.update(time_structure=t1 - t0, time_leaf_visibility=t2 - t1, time_total=t2 - t0)
    return tree


class _Builder:
    def __init__(self, scene, occluder, options: VITreeOptions, rng):
        self.scene, self.occluder, self.opt, self.rng = scene, occluder, options, rng
        self.solid = SolidTester(scene)
        obst_lo, obst_hi = _obstacle_aabbs(scene)
        self.obstacles = (self.solid.boxes_lo, self.solid.boxes_hi, self.solid.spheres, obst_lo, obst_hi)
        self.ws_lo = np.asarray(scene.workspace_lo, dtype=np.float64)
        self.ws_hi = np.asarray(scene.workspace_hi, dtype=np.float64)
        self.boxes, self.children, self.parent, self.axis = [], [], [], []
        self.is_leaf, self.is_solid, self.score, self.depth = [], [], [], []
        self.leaf_nodes, self.leaf_points = [], []
        self.rays = 0
        self.rays_saved = 0

    # ---- Alg. 2 ------------------------------------------------------------------------------------------------
    def build_structure(self) -> None:
        """Alg. 2 level by level: every node of a level is classified in one ``vi_tree_kernels.classify_nodes``
        call (its own sample stream, seeded from ``rng``), then the nodes that did not become leaves are split at
        the midpoint of their longest axis."""
        level = [self._new_node(np.stack([self.ws_lo, self.ws_hi]), -1, 0)]
        while level:
            boxes = np.asarray([self.boxes[v] for v in level])
            depth = np.asarray([self.depth[v] for v in level], dtype=np.int64)
            seeds = self.rng.integers(0, np.iinfo(np.uint64).max, size=len(level), dtype=np.uint64,
                                      endpoint=True)
            leaf, solid, score, rep, counters = self.classify(boxes, depth, seeds)
            self.rays += int(counters[:, 0].sum())
            self.rays_saved += int(counters[:, 1].sum())
            next_level = []
            for q, v in enumerate(level):
                self.score[v] = float(score[q])
                if leaf[q]:
                    self.is_leaf[v], self.is_solid[v] = True, bool(solid[q])
                    self.leaf_nodes.append(v)
                    self.leaf_points.append(rep[q])
                    continue
                lo, hi = boxes[q]
                ax = int(np.argmax(hi - lo))
                mid = 0.5 * (lo[ax] + hi[ax])
                left_hi, right_lo = hi.copy(), lo.copy()
                left_hi[ax], right_lo[ax] = mid, mid
                self.axis[v] = ax
                left = self._new_node(np.stack([lo, left_hi]), v, self.depth[v] + 1)
                right = self._new_node(np.stack([right_lo, hi]), v, self.depth[v] + 1)
                self.children[v] = [left, right]  # ids are renumbered to DFS pre-order in _renumber()
                next_level += [left, right]
            level = next_level

    def classify(self, boxes: np.ndarray, depth: np.ndarray, seeds: np.ndarray) -> tuple:
        """``vi_tree_kernels.classify_nodes`` for boxes (k, 2, 3) at the given depths, with per-node stream seeds:
        (is_leaf, is_solid, score, representative points (k, 3), counters (k, 2) = rays cast / saved)."""
        o = self.opt
        params = np.array([o.n_inside, o.n_outside, o.max_depth, o.hull_slices, o.first_chunk_rays, o.rays_per_chunk,
                           o.min_side, o.tau, o.beam_range], dtype=np.float64)
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 2, 3)
        return VK.classify_nodes(np.ascontiguousarray(boxes[:, 0]), np.ascontiguousarray(boxes[:, 1]),
                                 np.asarray(depth, dtype=np.int64), np.asarray(seeds, dtype=np.uint64), self.ws_lo,
                                 self.ws_hi, params, o.geometric_shortcuts, self.obstacles, self.solid.mesh_arrays,
                                 self.occluder.geom, self.occluder.t0, self.occluder.t1)

    def _new_node(self, box, parent, depth) -> int:
        self.boxes.append(box)
        self.children.append([-1, -1])
        self.parent.append(parent)
        self.axis.append(-1)
        self.is_leaf.append(False)
        self.is_solid.append(False)
        self.score.append(np.nan)
        self.depth.append(depth)
        return len(self.boxes) - 1

    # ---- Alg. 1, leaf part -------------------------------------------------------------------------------------
    def leaf_pair_visibility(self) -> np.ndarray:
        """(m, ceil(m/8)) uint8, the bit-packed symmetric leaf matrix: one (or ``pair_rays``) ray(s) per unordered
        pair of non-solid leaves, both bits set when clear."""
        self._renumber()
        m = len(self.leaf_nodes_arr)
        packed = np.zeros((m, (m + 7) // 8), dtype=np.uint8)
        live = np.flatnonzero(~self.is_solid_arr[self.leaf_nodes_arr])
        pts = self.leaf_points_arr
        boxes = self.boxes_arr[self.leaf_nodes_arr]
        half_diag = 0.5 * np.linalg.norm(boxes[:, 1] - boxes[:, 0], axis=1)
        R = self.opt.beam_range
        if self.opt.pair_rays == 1:  # the paper's one centre-to-centre ray per pair: one kernel call
            reach = R if self.opt.prune_pairs_beyond_range else np.inf
            live_packed, self.n_visible_pairs, tested = self.occluder.clear_pairs_packed(pts[live], half_diag[live],
                                                                                          reach)
            self.rays += tested
            bits = np.zeros((m, m), dtype=bool)
            bits[np.ix_(live, live)] = np.unpackbits(live_packed, axis=1, count=len(live)).astype(bool)
            return np.packbits(bits, axis=1)
        block = max(1, (1 << 22) // max(1, len(live)))
        self.n_visible_pairs = 0
        for s in range(0, len(live), block):
            rows = live[s : s + block]
            ii, jj = np.nonzero(live[None, :] > rows[:, None])
            i, j = rows[ii], live[jj]
            if self.opt.prune_pairs_beyond_range and len(i):
                near = np.linalg.norm(pts[i] - pts[j], axis=1) <= R + half_diag[i] + half_diag[j]
                i, j = i[near], j[near]
            if len(i) == 0:
                continue
            clear = self._pair_clear(i, j, pts, boxes)
            i, j = i[clear], j[clear]
            self.n_visible_pairs += len(i)
            for a, b in ((i, j), (j, i)):
                np.bitwise_or.at(packed, (a, b >> 3), (0x80 >> (b & 7)).astype(np.uint8))
        return packed

    def _pair_clear(self, i, j, pts, boxes) -> np.ndarray:
        votes = np.zeros(len(i), dtype=np.int64)
        for k in range(self.opt.pair_rays):
            if k == 0:
                a, b = pts[i], pts[j]
            else:
                a = boxes[i, 0] + self.rng.random((len(i), 3)) * (boxes[i, 1] - boxes[i, 0])
                b = boxes[j, 0] + self.rng.random((len(j), 3)) * (boxes[j, 1] - boxes[j, 0])
            step = self.opt.rays_per_chunk
            for s in range(0, len(i), step):
                votes[s : s + step] += np.asarray(self.occluder.segments_clear(a[s : s + step], b[s : s + step]), bool)
            self.rays += len(i)
        return 2 * votes > self.opt.pair_rays

    def _renumber(self) -> None:
        """Map creation ids to DFS pre-order ids (left subtree first)."""
        n = len(self.boxes)
        children = np.asarray(self.children, dtype=np.int64)
        order = []
        stack = [0]
        while stack:
            v = stack.pop()
            order.append(v)
            if children[v, 0] >= 0:
                stack.extend([children[v, 1], children[v, 0]])
        order = np.asarray(order, dtype=np.int64)
        new_id = np.empty(n, dtype=np.int64)
        new_id[order] = np.arange(n)
        self.boxes_arr = np.asarray(self.boxes)[order]
        ch = children[order]
        self.children_arr = np.where(ch >= 0, new_id[np.maximum(ch, 0)], -1)
        par = np.asarray(self.parent, dtype=np.int64)[order]
        self.parent_arr = np.where(par >= 0, new_id[np.maximum(par, 0)], -1)
        self.axis_arr = np.asarray(self.axis, dtype=np.int64)[order]
        self.is_leaf_arr = np.asarray(self.is_leaf, dtype=bool)[order]
        self.is_solid_arr = np.asarray(self.is_solid, dtype=bool)[order]
        self.score_arr = np.asarray(self.score, dtype=np.float64)[order]
        leaf_new = new_id[np.asarray(self.leaf_nodes, dtype=np.int64)]
        perm = np.argsort(leaf_new)
        self.leaf_nodes_arr = leaf_new[perm]
        self.leaf_points_arr = np.asarray(self.leaf_points, dtype=np.float64).reshape(-1, 3)[perm]

    def finish(self, leaf_vis_packed: np.ndarray, key: str) -> VITree:
        n, m = len(self.boxes_arr), len(self.leaf_nodes_arr)
        node_leaf = np.full(n, -1, dtype=np.int64)
        node_leaf[self.leaf_nodes_arr] = np.arange(m)
        leaf_lo, leaf_hi = _leaf_ranges(self.children_arr, node_leaf)
        stats = dict(n_nodes=n, n_leaves=m, n_solid_leaves=int(self.is_solid_arr.sum()), rays=self.rays,
                     rays_saved_by_geometry=self.rays_saved, max_depth=int(np.max(self.depth)),
                     n_visible_leaf_pairs=int(self.n_visible_pairs))
        return VITree(boxes=self.boxes_arr, children=self.children_arr, parent=self.parent_arr,
                      split_axis=self.axis_arr, is_leaf=self.is_leaf_arr, is_solid=self.is_solid_arr,
                      score=self.score_arr, leaf_nodes=self.leaf_nodes_arr, node_leaf=node_leaf, leaf_lo=leaf_lo,
                      leaf_hi=leaf_hi, leaf_points=self.leaf_points_arr,
                      leaf_vis_packed=leaf_vis_packed, key=key, options=self.opt, stats=stats)


def _leaf_ranges(children: np.ndarray, node_leaf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Contiguous leaf-index range of every subtree (ids are DFS pre-order, so children have larger ids)."""
    n = len(children)
    lo = np.empty(n, dtype=np.int64)
    hi = np.empty(n, dtype=np.int64)
    for v in range(n - 1, -1, -1):
        if children[v, 0] < 0:
            lo[v], hi[v] = node_leaf[v], node_leaf[v] + 1
        else:
            lo[v], hi[v] = lo[children[v, 0]], hi[children[v, 1]]
    return lo, hi


# --------------------------------------------------------------------------------------------------------------
# Visibility lists and query (Alg. 3)
# --------------------------------------------------------------------------------------------------------------


def query_arrays(tree: VITree, sphere: Sphere, n_grid: int = 128) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 3 as arrays: (node ids (k,) ascending, fractions (k,) > 0). See ``query``; compiled in
    ``vi_tree_kernels.query_nodes``; ``vi_tree_reference`` holds the plain transcriptions it is tested against)."""
    acc = VK.query_nodes(tree.boxes, tree.children, tree.is_leaf, tree.is_solid, tree.leaf_lo, tree.leaf_hi,
                         tree.leaf_vis_packed, np.ascontiguousarray(sphere.center, dtype=np.float64),
                         float(sphere.radius), int(n_grid))
    ids = np.flatnonzero(acc > 0.0)
    return ids, acc[ids]


def query(tree: VITree, sphere: Sphere, n_grid: int = 128) -> dict[int, float]:
    """Algorithm 3: {node id: estimated fraction of the target's volume seen from that node's box}.

    Recurse from the root into children meeting the ball; at a leaf, or at a node whose box lies inside the ball,
    add vol(box & ball) / vol(ball) to every node of its visibility list. The visited base-case boxes are disjoint,
    so every value is <= 1, and the values contributed by the leaves covering the ball sum to 1.
    """
    ids, fracs = query_arrays(tree, sphere, n_grid)
    return dict(zip(ids.tolist(), fracs.tolist()))


def sample_goal_positions(tree: VITree, sphere: Sphere, n: int, rng: np.random.Generator, fov_range: float,
                          *, solids: SolidTester, z_range: tuple[float, float] | None = None,
                          min_distance: float | None = None, result: dict[int, float] | None = None,
                          max_rounds: int = 20, max_distance: float | None = None) -> np.ndarray:
    """Up to ``n`` candidate beam apex positions (k,3), k <= n, from the regions that see the target.

    A node is drawn with probability proportional to its query fraction, then a point uniformly in its box; the point
    is kept if ``min_distance <= |p - c| <= max_distance`` (``max_distance`` defaults to fov_range - r, so the whole
    ball is within range; ``min_distance`` to r; `visibility.fov.aimed_distance_bounds` gives the distances from
    which an aimed beam can light alpha of the ball), if its z lies in ``z_range``
    (e.g. the robot's reachable band) and if it is not inside an obstacle (``solids``, the scene's tester).
    Returns fewer than n points when rejection keeps failing for ``max_rounds`` rounds, (0,3) if nothing sees the
    target.
    """
    res = result if result is not None else query(tree, sphere)
    if not res or n <= 0:
        return np.zeros((0, 3))
    ids = np.fromiter(res.keys(), dtype=np.int64, count=len(res))
    w = np.fromiter(res.values(), dtype=np.float64, count=len(res))
    p = w / w.sum()
    c, r = sphere.center, sphere.radius
    d_min = r if min_distance is None else float(min_distance)
    d_max = float(fov_range) - r if max_distance is None else float(max_distance)
    if d_max < d_min:
        return np.zeros((0, 3))
    out, total = [], 0
    for _ in range(max_rounds):
        k = 2 * (n - total) + 8
        pick = ids[rng.choice(len(ids), size=k, p=p)]
        lo, hi = tree.boxes[pick, 0], tree.boxes[pick, 1]
        pts = lo + rng.random((k, 3)) * (hi - lo)
        dist = np.linalg.norm(pts - c, axis=1)
        keep = (dist >= d_min) & (dist <= d_max)
        if z_range is not None:
            keep &= (pts[:, 2] >= z_range[0]) & (pts[:, 2] <= z_range[1])
        pts = pts[keep]
        pts = pts[~solids.contains(pts)]
        out.append(pts[: n - total])
        total += len(out[-1])
        if total >= n:
            break
    return np.concatenate(out) if out else np.zeros((0, 3))


# --------------------------------------------------------------------------------------------------------------
# Persistence
# --------------------------------------------------------------------------------------------------------------

_ARRAYS = ("boxes", "children", "parent", "split_axis", "is_leaf", "is_solid", "score", "leaf_nodes", "node_leaf",
           "leaf_lo", "leaf_hi", "leaf_points", "leaf_vis_packed")


def save_vi_tree(tree: VITree, path) -> str | None:
    """Atomically write the tree (npz) with its key, options and stats (returns as ``save_npz_atomic``)."""
    arrays = {name: getattr(tree, name) for name in _ARRAYS}
    arrays.update(kind=np.str_("vi_tree"), format_version=np.int64(VI_TREE_FORMAT), key=np.str_(tree.key),
                  options=np.str_(json.dumps(asdict(tree.options))),
                  stats=np.str_(json.dumps(tree.stats, default=float)))
    return save_npz_atomic(path, arrays)


def load_vi_tree(path, expected_key: str) -> VITree:
    """Load a tree saved by ``save_vi_tree``; ``StaleCacheError`` on key mismatch, ``CorruptCacheError`` otherwise.

    ``expected_key`` is ``vi_tree_key(scene, options)``.
    """
    a = load_npz_checked(path, expected_key, "vi_tree", VI_TREE_FORMAT)
    try:
        options = VITreeOptions(**json.loads(str(a["options"])))
        tree = VITree(**{name: a[name] for name in _ARRAYS}, key=str(a["key"]), options=options,
                      stats=json.loads(str(a["stats"])))
    except (KeyError, TypeError, ValueError) as exc:
        raise CorruptCacheError(f"{path}: malformed vi_tree cache ({exc})") from exc
    _check_consistent(tree, path)
    return tree


def _check_consistent(tree: VITree, path) -> None:
    n, m = tree.n_nodes, tree.n_leaves
    ok = (tree.boxes.shape == (n, 2, 3) and tree.children.shape == (n, 2) and n >= 1
          and all(getattr(tree, k).shape == (n,) for k in ("parent", "split_axis", "is_leaf", "is_solid", "score",
                                                           "node_leaf", "leaf_lo", "leaf_hi"))
          and tree.leaf_points.shape == (m, 3) and tree.leaf_vis_packed.shape == (m, (m + 7) // 8)
          and m == int(tree.is_leaf.sum()) and np.all(tree.children[~tree.is_leaf] < n))
    if not ok:
        raise CorruptCacheError(f"{path}: inconsistent vi_tree arrays")
    # the contents too: a crafted or damaged file must not steer the sampler silently
    boxes, children, internal = tree.boxes, tree.children, ~tree.is_leaf
    if not (np.all(np.isfinite(boxes)) and np.all(boxes[:, 0] <= boxes[:, 1])
            and np.all(np.isfinite(tree.leaf_points))):
        raise CorruptCacheError(f"{path}: vi_tree boxes or leaf points are not finite, ordered boxes")
    if not (np.all(children[internal] > np.arange(n)[internal, None]) and np.all(children[tree.is_leaf] == -1)
            and np.all(tree.leaf_lo <= tree.leaf_hi) and np.all(tree.leaf_hi <= m) and np.all(tree.leaf_lo >= 0)):
        raise CorruptCacheError(f"{path}: vi_tree structure is not a DFS-ordered binary tree")
