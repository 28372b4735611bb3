"""Certified-free tables for self-collision pairs that are close to each other by design.

Some listed self pairs (UR5: forearm - wrist_2, ~1.4 cm apart in most configurations) are closer than any
reasonable ball cover can resolve, so the ball test alone would reject most states.  Their relative pose,
``T_a^-1 T_b``, depends only on the k <= 3 revolute joints J between the two links on the chain, periodically
(2 pi) in each, so the torus [0, 2 pi)^k can be tabulated once:

* a cell C with centre theta_c and half-width delta (rad, per joint) is *certified free* iff the exact meshes
  (coal, BVH vs BVH) are farther apart than ``delta * sum_i rho_i`` at theta_c (plus 0.1 mm slack), where rho_i
  bounds the distance of any point of link b from the axis of joint i.  Rotating joint i by |dtheta_i| <= delta
  moves every point of b by at most delta rho_i relative to a; applying the joints one by one, every
  configuration of C is reached from theta_c with displacement <= delta sum rho_i, so no configuration in C
  can collide.
* rho_i: with o_i a point on axis i (the origin of joint i's child frame) and o_m that of the last joint,
  ``|p - o_i| <= sum_{k=i}^{m-1} |o_{k+1} - o_k| + |p - o_m|``; each term is configuration-independent
  (o_{k+1} is fixed in the frame that rotates about axis k through o_k, and p is fixed in the last frame).
* the test runs coarse to fine (``n0`` cells per axis, halved ``levels`` times): a free cell certifies all its
  sub-cells, the others are split; cells still uncertain at the finest level stay "maybe" (value 1).

The fast kernel skips a pair whose table cell is 0 and otherwise runs the ball test as usual (both tests are
conservative, so requiring both keeps the fast tier conservative).  Tables are cached on disk
(``$VISTAMP_CACHE_DIR`` or ``~/.cache/vistamp_ros``) keyed by the meshes, the relative kinematics and the
resolution.  Built with coal at construction time only; the kernel lookup is O(1).
"""

from __future__ import annotations

import hashlib
import itertools
from pathlib import Path

import coal
import numpy as np

from vistamp_ros.robot.collision_model import cache_root, write_cache_file

TWO_PI = 2.0 * np.pi
_REVOLUTE, _FIXED = 1, 0
_SLACK = 1e-4
_VERSION = b"pair-table-v1"


def pair_joints(robot, a: int, b: int) -> list[int] | None:
    """Chain joints moving link b relative to link a, or None if one is not revolute (or the robot exposes no
    chain arrays: ``link_frame``, ``chain_type``, ``chain_qidx``)."""
    if not all(hasattr(robot, n) for n in ("link_frame", "chain_type", "chain_qidx", "chain_origin", "chain_axis")):
        return None
    fa, fb = int(robot.link_frame[a]), int(robot.link_frame[b])
    lo, hi = min(fa, fb), max(fa, fb)
    js = [j for j in range(lo, hi) if robot.chain_type[j] != _FIXED]
    if any(robot.chain_type[j] != _REVOLUTE for j in js):
        return None
    return js


def _bvh(vertices, faces):
    m = coal.BVHModelOBBRSS()
    m.beginModel(len(faces), len(vertices))
    m.addVertices(np.ascontiguousarray(vertices, dtype=np.float64))
    m.addTriangles(np.ascontiguousarray(faces, dtype=np.int64))
    m.endModel()
    return m


def _rho(robot, fk, a: int, b: int, joints: list[int]) -> np.ndarray:
    """Per joint of ``joints`` an upper bound on the distance from any mesh point of the far link to its axis."""
    fa, fb = int(robot.link_frame[a]), int(robot.link_frame[b])
    far = b if fb >= fa else a
    from vistamp_ros.robot.kinematics import frame_poses_batch

    q = np.clip(np.zeros(robot.dof), robot.lower, robot.upper)[None]
    frames = np.array([j + 1 for j in joints] + [int(robot.link_frame[far])])
    F = frame_poses_batch(robot, q, frames)[0]
    o = F[:-1, :3, 3]
    v = np.asarray(robot.link_meshes[far][0], dtype=np.float64)
    T = F[-1]
    p = v @ T[:3, :3].T + T[:3, 3]
    tail = np.max(np.linalg.norm(p - o[-1], axis=1))
    steps = np.linalg.norm(np.diff(o, axis=0), axis=1)
    return np.array([steps[i:].sum() + tail for i in range(len(joints))])


def _cache_path(robot, a, b, joints, n0, levels) -> Path:
    h = hashlib.sha256(_VERSION)
    for lk in (a, b):
        for arr in robot.link_meshes[lk]:
            h.update(np.ascontiguousarray(arr).tobytes())
    for j in range(min(robot.link_frame[a], robot.link_frame[b]), max(robot.link_frame[a], robot.link_frame[b])):
        h.update(np.ascontiguousarray(robot.chain_origin[j]).tobytes())
        h.update(np.ascontiguousarray(robot.chain_axis[j]).tobytes())
        h.update(np.int64(robot.chain_type[j]).tobytes())
    h.update(np.array([len(joints), n0, levels], dtype=np.int64).tobytes())
    return cache_root() / f"pairtable-{h.hexdigest()[:24]}.npy"


def build_pair_table(robot, fk, a: int, b: int, n0: int = 8, levels: int | None = None) -> np.ndarray | None:
    """uint8 table of shape (n,)*k, n = n0 * 2**levels, indexed by floor((q_j mod 2 pi) n / 2 pi) for the joints
    of ``pair_joints`` in chain order; 0 = certified free, 1 = maybe.  None when the pair does not qualify."""
    joints = pair_joints(robot, a, b)
    if joints is None or not 1 <= len(joints) <= 3:
        return None
    k = len(joints)
    if levels is None:
        levels = {1: 9, 2: 6, 3: 4}[k]
    path = _cache_path(robot, a, b, joints, n0, levels)
    try:
        return np.load(path)
    except (OSError, ValueError):
        pass
    qidx = [int(robot.chain_qidx[j]) for j in joints]
    rho = _rho(robot, fk, a, b, joints)
    ga, gb = _bvh(*robot.link_meshes[a]), _bvh(*robot.link_meshes[b])
    n_fine = n0 * 2**levels
    table = np.ones((n_fine,) * k, dtype=np.uint8)
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    req.enable_contact = False
    cells = np.array(list(itertools.product(range(n0), repeat=k)), dtype=np.int64)
    q0 = np.clip(np.zeros(robot.dof), robot.lower, robot.upper)
    for level in range(levels + 1):
        n = n0 * 2**level
        h = TWO_PI / n
        req.security_margin = 0.5 * h * float(rho.sum()) + _SLACK
        Q = np.tile(q0, (len(cells), 1))
        Q[:, qidx] = (cells + 0.5) * h
        P = np.asarray(fk(robot, Q))
        free = np.zeros(len(cells), dtype=bool)
        for m in range(len(cells)):
            res.clear()
            free[m] = coal.collide(ga, _tf(P[m, a]), gb, _tf(P[m, b]), req, res) == 0
        s = 2 ** (levels - level)
        for c in cells[free]:
            table[tuple(slice(int(ci) * s, (int(ci) + 1) * s) for ci in c)] = 0
        if level == levels:
            break
        kids = np.array(list(itertools.product((0, 1), repeat=k)), dtype=np.int64)
        cells = (2 * cells[~free][:, None, :] + kids[None]).reshape(-1, k)
        if not len(cells):
            break
    write_cache_file(path, lambda tmp: np.save(tmp, table))
    return table


def _tf(T):
    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def table_arrays(robot, fk, pairs: np.ndarray, which) -> tuple:
    """Kernel arrays for the pairs indexed by ``which``: offset (P,) (-1 = no table), k (P,), n (P,),
    q index (P, 3), flat uint8 data."""
    P = len(pairs)
    off = np.full(P, -1, dtype=np.int64)
    kk = np.zeros(P, dtype=np.int64)
    nn = np.ones(P, dtype=np.int64)
    qi = np.zeros((P, 3), dtype=np.int64)
    chunks, total = [], 0
    for p in which:
        a, b = int(pairs[p, 0]), int(pairs[p, 1])
        table = build_pair_table(robot, fk, a, b)
        if table is None:
            continue
        joints = pair_joints(robot, a, b)
        off[p], kk[p], nn[p] = total, table.ndim, table.shape[0]
        qi[p, : table.ndim] = [int(robot.chain_qidx[j]) for j in joints]
        chunks.append(table.ravel())
        total += table.size
    data = np.concatenate(chunks) if chunks else np.zeros(1, dtype=np.uint8)
    return off, kk, nn, qi, np.ascontiguousarray(data)
