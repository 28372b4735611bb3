"""Forward kinematics: numba kernels over the flat chain arrays built by `model.RobotModel`.

The chain is serial. Frame 0 is the world; chain joint j maps frame p = j to its child frame j + 1 by

    T_{j+1} = T_j @ O_j @ M_j(q),   M_j = Rot(a_j, q[k_j]) (revolute), Trans(q[k_j] a_j) (prismatic), I (fixed),

with O_j the joint's URDF origin and a_j its unit axis. Rot is Rodrigues' formula
``R = I + sin(q) [a]x + (1 - cos(q)) [a]x^2``. Poses are kept as 3x4 (rotation | translation) in the loops and
returned as 4x4. Kernels are compiled once (`cache=True`) without fastmath, so results are IEEE double exact
up to rounding (they match pinocchio to ~1e-15 m).
"""

from __future__ import annotations

import numpy as np
from numba import njit

FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


@njit(cache=True)
def _chain_frames(q, jtype, qidx, origin, axis, F):
    """Fill F (J+1, 3, 4) with every chain frame's world pose for the state q."""
    J = jtype.shape[0]
    for r in range(3):
        for c in range(4):
            F[0, r, c] = 1.0 if r == c else 0.0
    A = np.empty((3, 4))  # O_j @ M_j
    for j in range(J):
        O = origin[j]
        t = jtype[j]
        if t == REVOLUTE:
            th = q[qidx[j]]
            ax, ay, az = axis[j, 0], axis[j, 1], axis[j, 2]
            s, c = np.sin(th), np.cos(th)
            v = 1.0 - c
            R00, R01, R02 = c + ax * ax * v, ax * ay * v - az * s, ax * az * v + ay * s
            R10, R11, R12 = ay * ax * v + az * s, c + ay * ay * v, ay * az * v - ax * s
            R20, R21, R22 = az * ax * v - ay * s, az * ay * v + ax * s, c + az * az * v
            for r in range(3):
                o0, o1, o2 = O[r, 0], O[r, 1], O[r, 2]
                A[r, 0] = o0 * R00 + o1 * R10 + o2 * R20
                A[r, 1] = o0 * R01 + o1 * R11 + o2 * R21
                A[r, 2] = o0 * R02 + o1 * R12 + o2 * R22
                A[r, 3] = O[r, 3]
        elif t == PRISMATIC:
            d = q[qidx[j]]
            for r in range(3):
                A[r, 0], A[r, 1], A[r, 2] = O[r, 0], O[r, 1], O[r, 2]
                A[r, 3] = O[r, 3] + d * (O[r, 0] * axis[j, 0] + O[r, 1] * axis[j, 1] + O[r, 2] * axis[j, 2])
        else:
            for r in range(3):
                for c in range(4):
                    A[r, c] = O[r, c]
        P = F[j]
        for r in range(3):
            p0, p1, p2 = P[r, 0], P[r, 1], P[r, 2]
            for c in range(3):
                F[j + 1, r, c] = p0 * A[0, c] + p1 * A[1, c] + p2 * A[2, c]
            F[j + 1, r, 3] = p0 * A[0, 3] + p1 * A[1, 3] + p2 * A[2, 3] + P[r, 3]


@njit(cache=True)
def _select_batch(Q, jtype, qidx, origin, axis, frames, out):
    """out (N, K, 4, 4): the world poses of chain frames `frames` (K,) for every state of Q (N, dof)."""
    F = np.empty((jtype.shape[0] + 1, 3, 4))
    for n in range(Q.shape[0]):
        _chain_frames(Q[n], jtype, qidx, origin, axis, F)
        for k in range(frames.shape[0]):
            f = frames[k]
            for r in range(3):
                for c in range(4):
                    out[n, k, r, c] = F[f, r, c]
            out[n, k, 3, 0] = 0.0
            out[n, k, 3, 1] = 0.0
            out[n, k, 3, 2] = 0.0
            out[n, k, 3, 3] = 1.0


@njit(cache=True)
def _rays_batch(Q, jtype, qidx, origin, axis, apex_frame, apex, direction):
    F = np.empty((jtype.shape[0] + 1, 3, 4))
    for n in range(Q.shape[0]):
        _chain_frames(Q[n], jtype, qidx, origin, axis, F)
        for r in range(3):
            apex[n, r] = F[apex_frame, r, 3]
            direction[n, r] = F[apex_frame, r, 2]


@njit(cache=True)
def _spheres_batch(Q, jtype, qidx, origin, axis, sphere_frame, local, out):
    """out (N, S, 3): world centres of spheres given in their frames' coordinates."""
    F = np.empty((jtype.shape[0] + 1, 3, 4))
    for n in range(Q.shape[0]):
        _chain_frames(Q[n], jtype, qidx, origin, axis, F)
        for s in range(local.shape[0]):
            f = sphere_frame[s]
            x, y, z = local[s, 0], local[s, 1], local[s, 2]
            for r in range(3):
                out[n, s, r] = F[f, r, 0] * x + F[f, r, 1] * y + F[f, r, 2] * z + F[f, r, 3]


def _as_batch(robot, Q) -> tuple[np.ndarray, bool]:
    Q = np.asarray(Q, dtype=np.float64)
    single = Q.ndim == 1
    Q2 = np.ascontiguousarray(Q.reshape(1, -1) if single else Q)
    if Q2.ndim != 2 or Q2.shape[1] != robot.dof:
        raise ValueError(f"{robot.name}: expected states of shape ({robot.dof},) or (N, {robot.dof}), got {Q.shape}")
    return Q2, single


def _args(robot):
    return robot.chain_type, robot.chain_qidx, robot.chain_origin, robot.chain_axis


def frame_poses_batch(robot, Q, frames) -> np.ndarray:
    """(N, K, 4, 4) world poses of chain frames `frames` (indices, see model.py) for Q (N, dof)."""
    Q2, _ = _as_batch(robot, Q)
    frames = np.ascontiguousarray(frames, dtype=np.int64)
    out = np.empty((Q2.shape[0], frames.shape[0], 4, 4))
    _select_batch(Q2, *_args(robot), frames, out)
    return out


def link_poses_batch(robot, Q) -> np.ndarray:
    """(N, L, 4, 4) world poses of the collision links (order: `robot.link_names`)."""
    return frame_poses_batch(robot, Q, robot.link_frame)


def link_poses(robot, q) -> np.ndarray:
    """(L, 4, 4) world poses of the collision links for one state q (dof,)."""
    return link_poses_batch(robot, np.asarray(q, dtype=np.float64).reshape(1, -1))[0]


def tool0_pose(robot, q) -> np.ndarray:
    """(4, 4) world pose of tool0 (the flange) for q (dof,)."""
    return frame_poses_batch(robot, np.asarray(q, dtype=np.float64).reshape(1, -1), [robot.tool0_frame])[0, 0]


def flashlight_rays(robot, Q) -> tuple[np.ndarray, np.ndarray]:
    """Beam apex (N, 3) and unit beam axis (N, 3) (apex frame +z) for Q (N, dof)."""
    Q2, _ = _as_batch(robot, Q)
    apex = np.empty((Q2.shape[0], 3))
    axis = np.empty((Q2.shape[0], 3))
    _rays_batch(Q2, *_args(robot), robot.apex_frame, apex, axis)
    return apex, axis


def flashlight_ray(robot, q) -> tuple[np.ndarray, np.ndarray]:
    """Beam apex (3,) and unit axis (3,) for one state q (dof,)."""
    apex, axis = flashlight_rays(robot, np.asarray(q, dtype=np.float64).reshape(1, -1))
    return apex[0], axis[0]


def sphere_centers_batch(robot, Q) -> np.ndarray:
    """(N, S, 3) world centres of the collision spheres (radii: `robot.spheres_radius`)."""
    Q2, _ = _as_batch(robot, Q)
    out = np.empty((Q2.shape[0], robot.spheres_local.shape[0], 3))
    _spheres_batch(Q2, *_args(robot), robot.spheres_frame, robot.spheres_local, out)
    return out
