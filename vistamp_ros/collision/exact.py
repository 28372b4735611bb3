"""Exact collision tier: coal on the robot's real link meshes; the reference the fast tier is tested against.

Same notion of validity as ``fast.py`` (workspace box with the floor exemption of ``common.floor_exempt_links``, scene
obstacles, listed self pairs), evaluated on the real geometry and independent of the fast tier's kernels:

* every link mesh is a coal ``BVHModelOBBRSS`` in its link frame; scene boxes are ``coal.Box`` (solid),
  scene spheres ``coal.Sphere`` (solid), each scene mesh one ``BVHModelOBBRSS`` (triangles: a surface);
* broadphase = a bounding-box prefilter (a small numba loop over states, links and objects): a link's world AABB
  is ``centre = R c + t``, ``half = |R| h`` for its local AABB (c, h); only (state, link, object) triples and
  (state, self pair) pairs whose AABBs overlap and whose oriented boxes (the local AABB at the link's pose; an
  object's AABB) no separating axis splits reach ``coal.collide`` (called with explicit transforms, two
  preallocated ``Transform3s`` set per call, so no stale-AABB pitfall of ``CollisionObject.setTransform``). The
  oriented-box test drops ~80 % of the self-pair calls the AABBs let through on the UR5 (forearm vs wrist 3 and
  the flashlight: long links at an angle, whose world AABBs overlap while the links are apart);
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


@nb.njit(cache=True, inline="always")
def _obbs_apart(Ra, ca, ha, Rb, cb, hb) -> bool:
    """Separating-axis test of two oriented boxes (rotation R: columns = box axes, centre c, half extents h): True
    iff one of the 15 axes (3 + 3 face normals, 9 edge cross products) separates them. |R_ab| is padded by 1e-9 so
    that near-parallel edges (degenerate cross axes) and rounding never separate boxes that touch."""
    Rr = np.empty((3, 3))
    A = np.empty((3, 3))
    t = np.empty(3)
    for i in range(3):
        t[i] = Ra[0, i] * (cb[0] - ca[0]) + Ra[1, i] * (cb[1] - ca[1]) + Ra[2, i] * (cb[2] - ca[2])
        for j in range(3):
            Rr[i, j] = Ra[0, i] * Rb[0, j] + Ra[1, i] * Rb[1, j] + Ra[2, i] * Rb[2, j]
            A[i, j] = abs(Rr[i, j]) + 1e-9
    for i in range(3):
        if abs(t[i]) > ha[i] + hb[0] * A[i, 0] + hb[1] * A[i, 1] + hb[2] * A[i, 2] + 1e-9:
            return True
    for j in range(3):
        if (abs(t[0] * Rr[0, j] + t[1] * Rr[1, j] + t[2] * Rr[2, j])
                > ha[0] * A[0, j] + ha[1] * A[1, j] + ha[2] * A[2, j] + hb[j] + 1e-9):
            return True
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            ra = ha[i1] * A[i2, j] + ha[i2] * A[i1, j]
            rb = hb[j1] * A[i, j2] + hb[j2] * A[i, j1]
            if abs(t[i2] * Rr[i1, j] - t[i1] * Rr[i2, j]) > ra + rb + 1e-9:
                return True
    return False


@nb.njit(cache=True)
def _broadphase(lo, hi, R, c, h, ok, geom, olo, ohi, pairs, pair_on):
    """Bounding-box tests for the states still ``ok``: (k, 3) rows (state, link, object) and (k2, 2) rows (state,
    pair), both in state order. ``lo, hi (N, L, 3)`` link AABBs, ``olo, ohi (O, 3)`` object AABBs, ``pair_on (N,
    pairs)`` the self pairs to test per state. A row is kept when the world AABBs overlap and the link's oriented
    box (its mesh's local AABB at rotation ``R (N, L, 3, 3)``, centre ``c (N, L, 3)``, half extents ``h (L, 3)``)
    is not separated from the object's AABB / the other link's oriented box."""
    n_states, n_links = lo.shape[0], lo.shape[1]
    env = np.empty((max(16, 4 * n_states), 3), dtype=np.int64)
    n_env = 0
    slf = np.empty((max(16, 2 * n_states), 2), dtype=np.int64)
    n_slf = 0
    eye = np.eye(3)
    oc = 0.5 * (olo + ohi)
    oh = 0.5 * (ohi - olo)
    for n in range(n_states):
        if not ok[n]:
            continue
        for lk in range(n_links):
            if not geom[lk]:
                continue
            for o in range(olo.shape[0]):
                if (lo[n, lk, 0] <= ohi[o, 0] and hi[n, lk, 0] >= olo[o, 0] and lo[n, lk, 1] <= ohi[o, 1]
                        and hi[n, lk, 1] >= olo[o, 1] and lo[n, lk, 2] <= ohi[o, 2] and hi[n, lk, 2] >= olo[o, 2]
                        and not _obbs_apart(R[n, lk], c[n, lk], h[lk], eye, oc[o], oh[o])):
                    if n_env == env.shape[0]:
                        env = np.concatenate((env, np.empty_like(env)))
                    env[n_env, 0], env[n_env, 1], env[n_env, 2] = n, lk, o
                    n_env += 1
        for p in range(pairs.shape[0]):
            a, b = pairs[p, 0], pairs[p, 1]
            if not (pair_on[n, p] and geom[a] and geom[b]):
                continue
            if (lo[n, a, 0] <= hi[n, b, 0] and hi[n, a, 0] >= lo[n, b, 0] and lo[n, a, 1] <= hi[n, b, 1]
                    and hi[n, a, 1] >= lo[n, b, 1] and lo[n, a, 2] <= hi[n, b, 2] and hi[n, a, 2] >= lo[n, b, 2]
                    and not _obbs_apart(R[n, a], c[n, a], h[a], R[n, b], c[n, b], h[b])):
                if n_slf == slf.shape[0]:
                    slf = np.concatenate((slf, np.empty_like(slf)))
                slf[n_slf, 0], slf[n_slf, 1] = n, p
                n_slf += 1
    return env[:n_env], slf[:n_slf]


@nb.njit(cache=True)
def _boxes_in_workspace(P, lc, lh, has_geom, hull_pts, hull_start, ws_lo, ws_hi, floor_exempt):
    """World AABBs lo, hi (N, L, 3) of the links' local AABBs (centre lc, half extents lh (L, 3)) at poses P (N, L,
    4, 4), their centres (N, L, 3), (N,) ok: every link's convex hull (``hull_pts[hull_start[l]:hull_start[l +
    1]]``) inside [ws_lo, ws_hi] -- a mesh is inside a box iff its hull is; the lower z bound is skipped for
    floor-exempt links; a link whose world AABB is inside needs no vertex test --, and the box (3,), (3,) around
    the AABBs of all links with geometry in all states."""
    n_states, n_links = P.shape[0], P.shape[1]
    lo = np.empty((n_states, n_links, 3))
    hi = np.empty((n_states, n_links, 3))
    c = np.empty((n_states, n_links, 3))
    ok = np.ones(n_states, dtype=np.bool_)
    all_lo = np.full(3, np.inf)
    all_hi = np.full(3, -np.inf)
    for n in range(n_states):
        for lk in range(n_links):
            for a in range(3):
                m = P[n, lk, a, 3]
                e = 0.0
                for b in range(3):
                    m += P[n, lk, a, b] * lc[lk, b]
                    e += abs(P[n, lk, a, b]) * lh[lk, b]
                c[n, lk, a] = m
                lo[n, lk, a] = m - e
                hi[n, lk, a] = m + e
                if has_geom[lk]:
                    all_lo[a] = min(all_lo[a], m - e)
                    all_hi[a] = max(all_hi[a], m + e)
            if not ok[n] or hull_start[lk + 1] == hull_start[lk]:
                continue
            z_lo = -np.inf if floor_exempt[lk] else ws_lo[2]
            if (lo[n, lk, 0] >= ws_lo[0] and lo[n, lk, 1] >= ws_lo[1] and lo[n, lk, 2] >= z_lo
                    and hi[n, lk, 0] <= ws_hi[0] and hi[n, lk, 1] <= ws_hi[1] and hi[n, lk, 2] <= ws_hi[2]):
                continue
            for v in range(hull_start[lk], hull_start[lk + 1]):
                for a in range(3):
                    w = (P[n, lk, a, 0] * hull_pts[v, 0] + P[n, lk, a, 1] * hull_pts[v, 1]
                         + P[n, lk, a, 2] * hull_pts[v, 2] + P[n, lk, a, 3])
                    if w > ws_hi[a] or w < (z_lo if a == 2 else ws_lo[a]):
                        ok[n] = False
                if not ok[n]:
                    break
    return lo, hi, c, ok, all_lo, all_hi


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
        self._lh = np.where(self._has_geom[:, None], 0.5 * (hi - lo), 0.0)  # links without a mesh: a point
        self._hull_pts = np.ascontiguousarray(np.concatenate(hulls), dtype=np.float64).reshape(-1, 3)
        self._hull_start = np.concatenate([[0], np.cumsum([len(h) for h in hulls])]).astype(np.int64)
        self.floor_exempt = floor_exempt_links(robot, self._fk)
        self._pairs = np.asarray(getattr(robot, "self_collision_pairs", np.zeros((0, 2))), dtype=np.int64).reshape(-1, 2)
        # Clearance tables need the robot's own chain to describe the link poses: none with a custom FK.
        # Full tables come from the disk cache (filled once per robot model); clearance_precompute=False fills
        # cells lazily instead.
        self.clearance = ({} if fk is not None or clearance_cells <= 0 else
                          clearance_tables(robot, self._pairs, self.link_geoms, list(robot.link_meshes),
                                           clearance_cells, clearance_precompute))

        self.obj_geoms, self.obj_tfs, olo, ohi, self.obj_names = [], [], [], [], []
        box_names = tuple(getattr(scene, "box_names", ()) or ())
        for i, (blo, bhi) in enumerate(np.asarray(scene.boxes, dtype=np.float64).reshape(-1, 2, 3)):
            self.obj_geoms.append(coal.Box(*(bhi - blo)))
            self.obj_tfs.append(coal.Transform3s(np.eye(3), 0.5 * (blo + bhi)))
            olo.append(blo), ohi.append(bhi)
            self.obj_names.append(f"box {box_names[i] if i < len(box_names) and box_names[i] else i}")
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
        # (pairs, dof): the joints between each self pair's links on the chain (``_pairs_moving``)
        self._pair_joints = np.zeros((len(self._pairs), robot.dof), dtype=np.int64)
        if not self._custom_fk:
            frames, qidx = np.asarray(robot.link_frame), np.asarray(robot.chain_qidx)
            for p, (a, b) in enumerate(self._pairs):
                f0, f1 = sorted((int(frames[a]), int(frames[b])))
                k = qidx[f0:f1]
                self._pair_joints[p, k[k >= 0]] = 1

    @property
    def n_checks(self) -> int:
        return self.n_state_checks

    def _link_boxes(self, P: np.ndarray):
        """For poses P (N,L,4,4): the links' world AABBs lo, hi (N,L,3), the centres (N,L,3) of their local AABBs
        (the oriented boxes of ``_broadphase``), (N,) whether every link's hull lies inside the workspace, and the
        box around all those AABBs."""
        return _boxes_in_workspace(np.ascontiguousarray(P, dtype=np.float64), self._lc, self._lh, self._has_geom,
                                   self._hull_pts, self._hull_start, self._ws_lo, self._ws_hi, self.floor_exempt)

    def _valid_poses(self, P: np.ndarray, pair_on: np.ndarray | None = None,
                     Q: np.ndarray | None = None) -> np.ndarray:
        """(N,) validity of the link poses P (N, L, 4, 4) of the states Q (N, dof); ``pair_on`` (N, pairs) bool
        limits the self pairs tested per state (a pair whose relative pose is known to be already tested elsewhere).
        Without Q, no clearance table is used."""
        lo, hi, centres, ok, box_lo, box_hi = self._link_boxes(P)
        geom = self._has_geom
        # Only objects whose AABB meets the box around every link of every state can touch anything.
        objs = np.flatnonzero(np.all((self._olo <= box_hi) & (self._ohi >= box_lo), axis=1)).astype(np.int64)
        if pair_on is None:
            pair_on = np.ones((len(P), len(self._pairs)), dtype=np.bool_)
        R = np.ascontiguousarray(P[:, :, :3, :3])
        env, slf = _broadphase(lo, hi, R, centres, self._lh, ok, geom,
                               np.ascontiguousarray(self._olo[objs]).reshape(-1, 3),
                               np.ascontiguousarray(self._ohi[objs]).reshape(-1, 3), self._pairs.reshape(-1, 2),
                               np.ascontiguousarray(pair_on, dtype=np.bool_))
        # Two coal.Transform3s, set per call from C-contiguous views (4x cheaper than constructing one).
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
        if self._custom_fk:  # the robot's chain need not describe a custom FK: test every pair
            return np.ones((len(dq), len(self._pairs)), dtype=bool)
        return ((dq != 0.0).astype(np.int64) @ self._pair_joints.T) > 0

    def contacts(self, q) -> list[str]:
        """What the state ``q`` touches, for messages (the slow, exhaustive path): "link - object" and
        "link - link" pairs in contact on the meshes, and "outside the workspace" when a link's hull leaves it."""
        Q = check_state_array(self.robot, q, "q")
        P = np.asarray(self._fk(self.robot, Q), dtype=np.float64)
        lo, hi, _centres, inside, _blo, _bhi = self._link_boxes(P)
        names = list(self.robot.link_names)
        tf_a, tf_b, req, res = coal.Transform3s(), coal.Transform3s(), coal.CollisionRequest(), coal.CollisionResult()
        out = [] if inside[0] else ["a link outside the workspace bounds"]
        for lk, g in enumerate(self.link_geoms):
            if g is None:
                continue
            tf_a.setRotation(P[0, lk, :3, :3].copy())
            tf_a.setTranslation(P[0, lk, :3, 3].copy())
            near = np.all((self._olo <= hi[0, lk]) & (self._ohi >= lo[0, lk]), axis=1)
            for o in np.flatnonzero(near).tolist():
                res.clear()
                if coal.collide(g, tf_a, self.obj_geoms[o], self.obj_tfs[o], req, res):
                    out.append(f"{names[lk]} - {self.obj_names[o]}")
        for a, b in self._pairs.tolist():
            if self.link_geoms[a] is None or self.link_geoms[b] is None:
                continue
            tf_a.setRotation(P[0, a, :3, :3].copy())
            tf_a.setTranslation(P[0, a, :3, 3].copy())
            tf_b.setRotation(P[0, b, :3, :3].copy())
            tf_b.setTranslation(P[0, b, :3, 3].copy())
            res.clear()
            if coal.collide(self.link_geoms[a], tf_a, self.link_geoms[b], tf_b, req, res):
                out.append(f"{names[a]} - {names[b]}")
        return out

    def min_distance(self, q, include_self: bool = True) -> float:
        """Smallest coal distance between any link mesh and any scene object or listed self pair (<= 0 in
        contact; workspace bounds not included; +inf if there is nothing to measure).  Candidates are visited in
        order of their AABB gap (a lower bound of the distance) and the search stops once that gap exceeds the
        best distance found."""
        Q = check_state_array(self.robot, q, "q")
        P = np.asarray(self._fk(self.robot, Q), dtype=np.float64)
        lo, hi, _, _, _, _ = self._link_boxes(P)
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
