"""Exact collision tier: coal on the robot's real link meshes; the reference the fast tier is tested against.

Same notion of validity as ``fast.py`` (workspace box with the floor exemption of ``common.floor_exempt_links``, scene
obstacles, listed self pairs), evaluated on the real geometry and independent of the fast tier's kernels:

* every link mesh is a coal ``BVHModelOBBRSS`` in its link frame; scene boxes are ``coal.Box`` (solid),
  scene spheres ``coal.Sphere`` (solid), each scene mesh one ``BVHModelOBBRSS`` (triangles: a surface);
* broadphase = an AABB prefilter (a small numba loop over states, links and objects): a link's world AABB is
  ``centre = R c + t``, ``half = |R| h`` for its local AABB (c, h); only (state, link, object) triples and
  (state, self pair) pairs whose AABBs overlap reach ``coal.collide`` (called with explicit transforms, two
  preallocated ``Transform3s`` set per call, so no stale-AABB pitfall of ``CollisionObject.setTransform``);
* workspace: the convex-hull vertices of each link mesh in the world must lie inside the workspace box (a
  mesh is inside a box iff its hull is), lower z skipped for floor-exempt links;
* self: ``coal.collide`` of the two link meshes for each pair in ``robot.self_collision_pairs``, except where a
  clearance table (``clearance.py``: one exact mesh distance per cell of the pair's two joints, and a bound on how
  far the links can move within a cell) proves the pair apart; e.g. the UR5's forearm and wrist 2 are 3-15 mm
  apart in almost every state, so their AABBs always overlap, and the table answers ~97 % of those tests.
"""

from __future__ import annotations

import coal
import numba as nb
import numpy as np
import trimesh

from vistamp_ros.collision.clearance import clearance_tables
from vistamp_ros.collision.common import floor_exempt_links, check_state_array, edge_steps


def _default_fk():
    from vistamp_ros.robot.kinematics import link_poses_batch

    return link_poses_batch


def _bvh(vertices: np.ndarray, faces: np.ndarray) -> coal.BVHModelOBBRSS:
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(faces), len(vertices))
    model.addVertices(np.ascontiguousarray(vertices, dtype=np.float64))
    model.addTriangles(np.ascontiguousarray(faces, dtype=np.int64))
    model.endModel()
    return model


@nb.njit(cache=True)
def _broadphase(lo, hi, ok, geom, olo, ohi, pairs, pair_on):
    """AABB overlap tests for the states still ``ok``: (k, 3) rows (state, link, object) and (k2, 2) rows (state,
    pair), both in state order. ``lo, hi (N, L, 3)`` link AABBs, ``olo, ohi (O, 3)`` object AABBs, ``pair_on (N,
    pairs)`` the self pairs to test per state."""
    n_states, n_links = lo.shape[0], lo.shape[1]
    env = np.empty((max(16, 4 * n_states), 3), dtype=np.int64)
    n_env = 0
    slf = np.empty((max(16, 2 * n_states), 2), dtype=np.int64)
    n_slf = 0
    for n in range(n_states):
        if not ok[n]:
            continue
        for lk in range(n_links):
            if not geom[lk]:
                continue
            for o in range(olo.shape[0]):
                if (lo[n, lk, 0] <= ohi[o, 0] and hi[n, lk, 0] >= olo[o, 0] and lo[n, lk, 1] <= ohi[o, 1]
                        and hi[n, lk, 1] >= olo[o, 1] and lo[n, lk, 2] <= ohi[o, 2] and hi[n, lk, 2] >= olo[o, 2]):
                    if n_env == env.shape[0]:
                        env = np.concatenate((env, np.empty_like(env)))
                    env[n_env, 0], env[n_env, 1], env[n_env, 2] = n, lk, o
                    n_env += 1
        for p in range(pairs.shape[0]):
            a, b = pairs[p, 0], pairs[p, 1]
            if not (pair_on[n, p] and geom[a] and geom[b]):
                continue
            if (lo[n, a, 0] <= hi[n, b, 0] and hi[n, a, 0] >= lo[n, b, 0] and lo[n, a, 1] <= hi[n, b, 1]
                    and hi[n, a, 1] >= lo[n, b, 1] and lo[n, a, 2] <= hi[n, b, 2] and hi[n, a, 2] >= lo[n, b, 2]):
                if n_slf == slf.shape[0]:
                    slf = np.concatenate((slf, np.empty_like(slf)))
                slf[n_slf, 0], slf[n_slf, 1] = n, p
                n_slf += 1
    return env[:n_env], slf[:n_slf]


def _tf(T: np.ndarray) -> coal.Transform3s:
    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


class ExactChecker:
    """coal on real meshes; ``state_valid``, ``states_valid``, ``edge_valid``, ``edges_valid``, ``min_distance``."""

    def __init__(self, robot, scene, fk=None, chunk: int = 2048, clearance_cells: int = 128,
                 clearance_precompute: bool = True):
        self.robot = robot
        self.scene = scene
        self._fk = fk if fk is not None else _default_fk()
        self._custom_fk = fk is not None
        self.chunk = int(chunk)
        self.n_state_checks = 0
        self._req = coal.CollisionRequest()
        self._req.enable_contact = False
        self._req.num_max_contacts = 1
        self._res = coal.CollisionResult()
        self._tf_a, self._tf_b = coal.Transform3s(), coal.Transform3s()

        self.link_geoms: list = []
        lo, hi, hulls = [], [], []
        for lk, mesh in enumerate(robot.link_meshes):
            if mesh is None or len(mesh[1]) == 0:
                self.link_geoms.append(None)
                lo.append(np.full(3, np.inf)), hi.append(np.full(3, -np.inf)), hulls.append(np.zeros((0, 3)))
                continue
            v, f = np.asarray(mesh[0], dtype=np.float64), np.asarray(mesh[1], dtype=np.int64)
            self.link_geoms.append(_bvh(v, f))
            lo.append(v.min(0)), hi.append(v.max(0))
            try:
                hulls.append(np.asarray(trimesh.convex.convex_hull(v).vertices, dtype=np.float64))
            except Exception:  # degenerate (flat) mesh: all its vertices
                hulls.append(v)
        self._has_geom = np.array([g is not None for g in self.link_geoms])
        lo, hi = np.array(lo), np.array(hi)
        self._lc = np.where(self._has_geom[:, None], 0.5 * (lo + hi), 0.0)
        self._lh = np.where(self._has_geom[:, None], 0.5 * (hi - lo), -np.inf)
        self._hulls = hulls
        self.floor_exempt = floor_exempt_links(robot, self._fk)
        self._pairs = np.asarray(getattr(robot, "self_collision_pairs", np.zeros((0, 2))), dtype=np.int64).reshape(-1, 2)
        # Clearance tables need the robot's own chain to describe the link poses: none with a custom FK.
        # Full tables come from the disk cache (filled once per robot model); clearance_precompute=False fills
        # cells lazily instead.
        self.clearance = ({} if fk is not None or clearance_cells <= 0 else
                          clearance_tables(robot, self._pairs, self.link_geoms, list(robot.link_meshes),
                                           clearance_cells, clearance_precompute))

        self.obj_geoms, self.obj_tfs, olo, ohi, self.obj_names = [], [], [], [], []
        for i, (blo, bhi) in enumerate(np.asarray(scene.boxes, dtype=np.float64).reshape(-1, 2, 3)):
            self.obj_geoms.append(coal.Box(*(bhi - blo)))
            self.obj_tfs.append(coal.Transform3s(np.eye(3), 0.5 * (blo + bhi)))
            olo.append(blo), ohi.append(bhi), self.obj_names.append(f"box {i}")
        for i, s in enumerate(np.asarray(scene.spheres, dtype=np.float64).reshape(-1, 4)):
            self.obj_geoms.append(coal.Sphere(s[3]))
            self.obj_tfs.append(coal.Transform3s(np.eye(3), s[:3].copy()))
            olo.append(s[:3] - s[3]), ohi.append(s[:3] + s[3]), self.obj_names.append(f"sphere {i}")
        for m in scene.meshes:
            if len(m.faces) == 0:
                continue
            self.obj_geoms.append(_bvh(m.vertices, m.faces))
            self.obj_tfs.append(coal.Transform3s())
            olo.append(m.bounds[0]), ohi.append(m.bounds[1]), self.obj_names.append(f"mesh {m.name}")
        self._olo = np.array(olo).reshape(-1, 3)
        self._ohi = np.array(ohi).reshape(-1, 3)
        self._ws_lo = np.asarray(scene.workspace_lo, dtype=np.float64).reshape(3)
        self._ws_hi = np.asarray(scene.workspace_hi, dtype=np.float64).reshape(3)

    @property
    def n_checks(self) -> int:
        return self.n_state_checks

    def _link_aabbs(self, P: np.ndarray):
        """World AABBs (N,L,3) lo, hi of the link meshes for poses P (N,L,4,4)."""
        R = P[:, :, :3, :3]
        c = np.matmul(R, self._lc[None, :, :, None])[..., 0] + P[:, :, :3, 3]
        h = np.matmul(np.abs(R), np.where(np.isfinite(self._lh), self._lh, 0.0)[None, :, :, None])[..., 0]
        return c - h, c + h

    def _in_workspace(self, P: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Every link's hull inside the workspace box; links whose world AABB (lo, hi) is inside need no more."""
        ok = np.ones(len(P), dtype=bool)
        for lk, hull in enumerate(self._hulls):
            if not len(hull):
                continue
            wlo = self._ws_lo.copy()
            if self.floor_exempt[lk]:
                wlo[2] = -np.inf
            todo = np.flatnonzero(ok & ~(np.all(lo[:, lk] >= wlo, axis=1) & np.all(hi[:, lk] <= self._ws_hi, axis=1)))
            if not len(todo):
                continue
            # world coordinate k of hull vertex v = R[k] . v + t[k]: one GEMM (3n, 3) @ (3, V)
            w = (np.ascontiguousarray(P[todo, lk, :3, :3]).reshape(-1, 3) @ hull.T).reshape(len(todo), 3, -1)
            t = P[todo, lk, :3, 3]
            ok[todo] = np.all(w.min(axis=2) + t >= wlo, axis=1) & np.all(w.max(axis=2) + t <= self._ws_hi, axis=1)
        return ok

    def _valid_poses(self, P: np.ndarray, pair_on: np.ndarray | None = None,
                     Q: np.ndarray | None = None) -> np.ndarray:
        """(N,) validity of the link poses P (N, L, 4, 4) of the states Q (N, dof); ``pair_on`` (N, pairs) bool
        limits the self pairs tested per state (a pair whose relative pose is known to be already tested elsewhere).
        Without Q, no clearance table is used."""
        lo, hi = self._link_aabbs(P)
        ok = self._in_workspace(P, lo, hi)
        geom = self._has_geom
        # Only objects whose AABB meets the box around every link of every state can touch anything.
        box_lo = lo[:, geom].min(axis=(0, 1)) if geom.any() else np.full(3, np.inf)
        box_hi = hi[:, geom].max(axis=(0, 1)) if geom.any() else np.full(3, -np.inf)
        objs = np.flatnonzero(np.all((self._olo <= box_hi) & (self._ohi >= box_lo), axis=1)).astype(np.int64)
        if pair_on is None:
            pair_on = np.ones((len(P), len(self._pairs)), dtype=np.bool_)
        env, slf = _broadphase(lo, hi, ok, geom, np.ascontiguousarray(self._olo[objs]).reshape(-1, 3),
                               np.ascontiguousarray(self._ohi[objs]).reshape(-1, 3), self._pairs.reshape(-1, 2),
                               np.ascontiguousarray(pair_on, dtype=np.bool_))
        # Two coal.Transform3s, set per call from C-contiguous views (4x cheaper than constructing one).
        R = np.ascontiguousarray(P[:, :, :3, :3])
        t = np.ascontiguousarray(P[:, :, :3, 3])
        tf_a, tf_b = self._tf_a, self._tf_b
        collide, req, res, geoms = coal.collide, self._req, self._res, self.link_geoms
        obj_geoms = [self.obj_geoms[o] for o in objs.tolist()]
        obj_tfs = [self.obj_tfs[o] for o in objs.tolist()]
        for n, lk, o in env.tolist():
            if ok[n]:
                tf_a.setRotation(R[n, lk])
                tf_a.setTranslation(t[n, lk])
                res.clear()
                if collide(geoms[lk], tf_a, obj_geoms[o], obj_tfs[o], req, res):
                    ok[n] = False
        slf = slf[ok[slf[:, 0]]]  # states an obstacle already rejected need no self test (nor table cells)
        if Q is not None and len(slf) and self.clearance:
            keep = np.ones(len(slf), dtype=bool)
            for p, table in self.clearance.items():
                rows = np.flatnonzero(slf[:, 1] == p)
                if len(rows):
                    keep[rows] = ~table.certified(Q[slf[rows, 0]])
            slf = slf[keep]
        la, lb = self._pairs[:, 0].tolist(), self._pairs[:, 1].tolist()
        for n, p in slf.tolist():
            if ok[n]:
                i, j = la[p], lb[p]
                tf_a.setRotation(R[n, i])
                tf_a.setTranslation(t[n, i])
                tf_b.setRotation(R[n, j])
                tf_b.setTranslation(t[n, j])
                res.clear()
                if collide(geoms[i], tf_a, geoms[j], tf_b, req, res):
                    ok[n] = False
        return ok

    def states_valid(self, Q) -> np.ndarray:
        Q = check_state_array(self.robot, Q)
        out = np.zeros(len(Q), dtype=bool)
        for s in range(0, len(Q), self.chunk):
            P = np.asarray(self._fk(self.robot, Q[s:s + self.chunk]), dtype=np.float64)
            out[s:s + self.chunk] = self._valid_poses(P, None, Q[s:s + self.chunk])
        self.n_state_checks += len(Q)
        return out

    def state_valid(self, q) -> bool:
        Q = check_state_array(self.robot, q, "q")
        if len(Q) != 1:
            raise ValueError(f"q: expected one state of shape ({self.robot.dof},), got {np.shape(q)}")
        return bool(self.states_valid(Q)[0])

    def edge_valid(self, q0, q1, max_step: float = 0.005, batch: int = 32) -> bool:
        """Every state q0 + (i/n)(q1 - q0), i = 0..n (``common.edge_steps``) is valid: ``first_invalid_segment``
        of the one-segment path, checked from q0 on in batches of ``batch``."""
        q0 = check_state_array(self.robot, q0, "q0")[0]
        q1 = check_state_array(self.robot, q1, "q1")[0]
        return self.first_invalid_segment(np.stack([q0, q1]), max_step, batch) < 0

    def edges_valid(self, Q0, Q1, max_step: float = 0.005) -> np.ndarray:
        Q0 = check_state_array(self.robot, Q0, "Q0")
        Q1 = check_state_array(self.robot, Q1, "Q1")
        return np.array([self.edge_valid(a, b, max_step) for a, b in zip(Q0, Q1)], dtype=bool)

    def first_invalid_segment(self, path, max_step: float = 0.005, batch: int = 512) -> int:
        """Index k of the first segment path[k] -> path[k+1] holding an invalid ``edge_valid`` grid state (the
        segment's end states included), -1 if there is none. The grid states of the whole path are checked in
        order, ``batch`` at a time, so a long path costs a few large batches rather than one per edge. A self pair
        whose joints in between do not move on a segment keeps its relative pose along it, so it is tested at the
        segment's first state only (e.g. every arm pair on a base-only segment)."""
        path = check_state_array(self.robot, path, "path")
        if len(path) < 2:
            return -1 if len(path) == 0 or self.state_valid(path[0]) else 0
        n = edge_steps(self.robot, path[:-1], path[1:], max_step)
        owner = np.repeat(np.arange(len(n)), n + 1)
        index = np.concatenate([np.arange(k + 1) for k in n])
        moving = self._pairs_moving(np.diff(path, axis=0))  # (segments, pairs)
        for s in range(0, len(owner), batch):
            seg, idx = owner[s:s + batch], index[s:s + batch]
            Q = path[seg] + (idx / n[seg])[:, None] * (path[seg + 1] - path[seg])
            Q[idx == n[seg]] = path[seg[idx == n[seg]] + 1]  # end states exactly, as ``common.interpolate`` does
            P = np.asarray(self._fk(self.robot, Q), dtype=np.float64)
            bad = np.flatnonzero(~self._valid_poses(P, moving[seg] | (idx == 0)[:, None], Q))
            self.n_state_checks += len(Q)
            if len(bad):
                return int(seg[bad[0]])
        return -1

    def _pairs_moving(self, dq: np.ndarray) -> np.ndarray:
        """(E, pairs) bool: on an edge with joint steps dq (E, dof), some joint between the pair's links moves."""
        out = np.ones((len(dq), len(self._pairs)), dtype=bool)
        if self._custom_fk:  # the robot's chain need not describe a custom FK: test every pair
            return out
        frames, qidx = np.asarray(self.robot.link_frame), np.asarray(self.robot.chain_qidx)
        for p, (a, b) in enumerate(self._pairs):
            f0, f1 = sorted((int(frames[a]), int(frames[b])))
            k = qidx[f0:f1]
            out[:, p] = np.any(dq[:, k[k >= 0]] != 0.0, axis=1)
        return out

    def min_distance(self, q, include_self: bool = True) -> float:
        """Smallest coal distance between any link mesh and any scene object or listed self pair (<= 0 in
        contact; workspace bounds not included; +inf if there is nothing to measure).  Candidates are visited in
        order of their AABB gap (a lower bound of the distance) and the search stops once that gap exceeds the
        best distance found."""
        Q = check_state_array(self.robot, q, "q")
        P = np.asarray(self._fk(self.robot, Q), dtype=np.float64)
        lo, hi = self._link_aabbs(P)
        lo, hi, P = lo[0], hi[0], P[0]
        cands = []  # (AABB gap, link, other geometry, its transform)
        for lk, g in enumerate(self.link_geoms):
            if g is None:
                continue
            gaps = np.linalg.norm(np.maximum(0.0, np.maximum(self._olo - hi[lk], lo[lk] - self._ohi)), axis=1)
            cands += [(gaps[o], lk, self.obj_geoms[o], self.obj_tfs[o]) for o in range(len(self.obj_geoms))]
        for a, b in self._pairs if include_self else ():
            if self.link_geoms[a] is not None and self.link_geoms[b] is not None:
                gap = np.linalg.norm(np.maximum(0.0, np.maximum(lo[b] - hi[a], lo[a] - hi[b])))
                cands.append((gap, a, self.link_geoms[b], _tf(P[b])))
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        best = np.inf
        for gap, lk, g2, tf2 in sorted(cands, key=lambda c: c[0]):
            if gap > best:
                break
            res.clear()
            best = min(best, coal.distance(self.link_geoms[lk], _tf(P[lk]), g2, tf2, req, res))
        return float(best)
