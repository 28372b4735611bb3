"""Occlusion queries: which straight segments does the scene leave clear?

Semantics (the contract every caller relies on):

* Obstacles are closed sets: boxes ``[lo, hi]``, balls, and closed triangles. A segment that only *touches*
  an obstacle in its interior part (grazes a face, runs along a box face, passes through an edge) is blocked.
* The segment from ``s`` to ``e`` is tested on ``t in [start_margin, 1 - end_margin]`` of ``s + t (e - s)``,
  defaults ``start_margin = 0`` and ``end_margin = 1e-9``: the start is closed, and the last ``1e-9 * |e - s|``
  (3 nm on a 3 m beam) before the end point is ignored. Reason: a target point lying on an obstacle surface
  (an object resting on a shelf board, a sample on the face of a box) must not count as hidden by the very
  surface it sits on; rounding of such points (~1e-16 relative) is far below the margin, while a point
  genuinely inside an obstacle (deeper than the margin along the segment) stays blocked. The start (the beam
  apex) is kept closed, which is conservative (an apex touching a surface is blocked there) and matches
  ``planning/verify.py``'s reference test; pass ``start_margin=end_margin`` for a symmetric, open-ended test
  (e.g. between two points that both lie on surfaces).
* A zero-length segment is the point ``s``: blocked iff ``s`` lies in an obstacle.

Precision: float64 throughout, exact per-primitive predicates (see ``segment_tests.py``); the only slack is the
1e-12 relative tolerance on triangle barycentrics (closing gaps between mesh triangles) and the padding of the
BVH boxes, which can only add candidates, never remove hits.

Broadphase: one BVH (``bvh.py``) over the AABBs of all boxes, balls and triangles of the scene.
"""

from __future__ import annotations

import numpy as np

from ..scene.model import Scene
from . import kernels as K
from .bvh import BVH, build_bvh

DEFAULT_END_MARGIN = 1e-9
PARALLEL_MIN_SEGMENTS = 4096  # below this the serial kernel wins (thread start-up)


def _as_points(a, name: str) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim == 1 and arr.size == 3:
        arr = arr.reshape(1, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {np.shape(a)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


class Occluder:
    """Segment occlusion against all obstacles of a ``Scene`` (boxes, spheres, mesh triangles)."""

    def __init__(self, scene: Scene, end_margin: float = DEFAULT_END_MARGIN, start_margin: float = 0.0,
                 max_leaf: int = 4):
        for name, m in (("end_margin", end_margin), ("start_margin", start_margin)):
            if not 0.0 <= m < 0.5:
                raise ValueError(f"{name} must be in [0, 0.5), got {m}")
        self.end_margin = float(end_margin)
        self.start_margin = float(start_margin)
        boxes = np.ascontiguousarray(scene.boxes, dtype=np.float64).reshape(-1, 2, 3)
        spheres = np.ascontiguousarray(scene.spheres, dtype=np.float64).reshape(-1, 4)
        tris = np.ascontiguousarray(scene.all_triangles(), dtype=np.float64).reshape(-1, 3, 3)
        _validate(scene, boxes, spheres, tris)
        e1 = tris[:, 1] - tris[:, 0]
        e2 = tris[:, 2] - tris[:, 0]
        normal = np.cross(e1, e2)
        keep = np.linalg.norm(normal, axis=1) > 0.0  # zero-area triangles have no interior: measure zero
        tris, e1, e2, normal = tris[keep], e1[keep], e2[keep], normal[keep]
        self.n_boxes, self.n_spheres, self.n_triangles = len(boxes), len(spheres), len(tris)

        prim_lo = np.concatenate([boxes[:, 0], spheres[:, :3] - spheres[:, 3:], tris.min(axis=1)])
        prim_hi = np.concatenate([boxes[:, 1], spheres[:, :3] + spheres[:, 3:], tris.max(axis=1)])
        kind = np.concatenate([np.full(len(boxes), K.KIND_BOX), np.full(len(spheres), K.KIND_SPHERE),
                               np.full(len(tris), K.KIND_TRIANGLE)]).astype(np.int64)
        ref = np.concatenate([np.arange(len(boxes)), np.arange(len(spheres)), np.arange(len(tris))]).astype(np.int64)
        # Pad the broadphase boxes so that rounding in the node test can never hide a primitive hit.
        scale = 1.0 + (float(np.max(np.abs(prim_lo))) if len(prim_lo) else 0.0)
        scale = max(scale, 1.0 + (float(np.max(np.abs(prim_hi))) if len(prim_hi) else 0.0))
        pad = 1e-9 * scale
        self.bvh: BVH = build_bvh(prim_lo - pad, prim_hi + pad, max_leaf=max_leaf)
        if self.bvh.depth >= K.STACK_SIZE - 2:
            raise ValueError(f"BVH too deep ({self.bvh.depth}) for the traversal stack")
        order = self.bvh.order
        c = np.ascontiguousarray
        self._geom = (
            c(self.bvh.lo), c(self.bvh.hi), c(self.bvh.left), c(self.bvh.start), c(self.bvh.count),
            c(kind[order]), c(ref[order]),
            c(boxes[:, 0]), c(boxes[:, 1]), c(spheres),
            c(tris[:, 0]), c(e1), c(e2), c(normal),
        )

    @property
    def geom(self) -> tuple:
        """The flat arrays consumed by the numba kernels (see ``kernels.segment_blocked``)."""
        return self._geom

    @property
    def t0(self) -> float:
        """First segment parameter tested (``start_margin``)."""
        return self.start_margin

    @property
    def t1(self) -> float:
        """Last segment parameter tested (``1 - end_margin``)."""
        return 1.0 - self.end_margin

    @property
    def n_primitives(self) -> int:
        return self.n_boxes + self.n_spheres + self.n_triangles

    def segments_clear(self, starts, ends, parallel: bool | None = None) -> np.ndarray:
        """(N,) bool, True where nothing blocks the segment ``starts[i] -> ends[i]`` (see module docstring).

        ``parallel``: use the multi-threaded kernel (numba prange); ``None`` picks it for large batches.
        """
        s = _as_points(starts, "starts")
        e = _as_points(ends, "ends")
        if s.shape != e.shape:
            if len(s) == 1:
                s = np.ascontiguousarray(np.broadcast_to(s, e.shape))
            else:
                raise ValueError(f"starts {s.shape} and ends {e.shape} differ in shape")
        out = np.empty(len(e), dtype=np.bool_)
        if len(e) == 0:
            return out
        if parallel is None:
            parallel = len(e) >= PARALLEL_MIN_SEGMENTS
        kernel = K.segments_clear_parallel if parallel else K.segments_clear_serial
        kernel(self._geom, s, e, self.t0, self.t1, out)
        return out

    def clear_matrix(self, starts, ends, parallel: bool | None = None) -> np.ndarray:
        """(S, E) bool: ``segments_clear`` of ``starts[i] -> ends[j]`` for every pair (one candidate list per end
        point, ``kernels.clear_matrix_serial``)."""
        s = _as_points(starts, "starts")
        e = _as_points(ends, "ends")
        out = np.empty((len(s), len(e)), dtype=np.bool_)
        if out.size == 0:
            return out
        if parallel is None:
            parallel = out.size >= PARALLEL_MIN_SEGMENTS
        kernel = K.clear_matrix_parallel if parallel else K.clear_matrix_serial
        kernel(self._geom, s, e, self.t0, self.t1, out)
        return out

    def clear_pairs_packed(self, points, pad, reach: float) -> tuple[np.ndarray, int, int]:
        """(symmetric bit-packed (n, ceil(n/8)) uint8 matrix, clear pairs i < j, pairs tested): bit j of row i is set
        when |p_i - p_j| <= reach + pad_i + pad_j and nothing blocks the segment p_i -> p_j (``segments_clear``,
        tested once per unordered pair, from the lower index). ``reach = inf`` tests every pair."""
        p = _as_points(points, "points")
        pad = np.ascontiguousarray(pad, dtype=np.float64).reshape(-1)
        if len(pad) != len(p):
            raise ValueError(f"pad has {len(pad)} entries for {len(p)} points")
        n = len(p)
        packed = np.zeros((n, (n + 7) // 8), dtype=np.uint8)
        if n < 2:
            return packed, 0, 0
        tested, clear = K.clear_pairs_packed(self._geom, p, pad, float(reach), self.t0, self.t1, packed)
        bits = np.unpackbits(packed, axis=1, count=n).astype(bool)
        return np.packbits(bits | bits.T, axis=1), int(clear), int(tested)

    def first_seeing(self, points, ends, max_range: float, need: int) -> int:
        """Index of the first of ``points`` from which at least ``need`` of ``ends`` lie within ``max_range`` with a
        clear segment (``segments_clear``), -1 if none (``kernels.first_point_seeing``, early exit per point)."""
        p = _as_points(points, "points")
        e = _as_points(ends, "ends")
        return int(K.first_point_seeing(self._geom, p, e, float(max_range), int(need), self.t0, self.t1))

    def segments_clear_from(self, apex, ends, parallel: bool | None = None) -> np.ndarray:
        """(N,) bool: ``segments_clear`` for segments from one point ``apex`` (3,) to each row of ``ends``."""
        a = _as_points(apex, "apex")
        if len(a) != 1:
            raise ValueError("apex must be a single point (3,)")
        return self.segments_clear(a, ends, parallel=parallel)

    def segment_clear(self, start, end) -> bool:
        return bool(self.segments_clear(start, end, parallel=False)[0])


def _validate(scene: Scene, boxes: np.ndarray, spheres: np.ndarray, tris: np.ndarray) -> None:
    where = f" in scene {scene.name!r}" + (f" ({scene.source})" if scene.source else "")
    for i, (lo, hi) in enumerate(boxes):
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
            name = scene.box_names[i] if i < len(scene.box_names) else ""
            raise ValueError(f"boxes[{i}] {name!r}{where}: need finite lo <= hi, got lo={lo}, hi={hi}")
    for i, sph in enumerate(spheres):
        if not (np.all(np.isfinite(sph)) and sph[3] >= 0.0):
            name = scene.sphere_names[i] if i < len(scene.sphere_names) else ""
            raise ValueError(f"spheres[{i}] {name!r}{where}: need a finite centre and radius >= 0, got {sph}")
    if not np.all(np.isfinite(tris)):
        raise ValueError(f"mesh triangles{where} contain non-finite coordinates")
