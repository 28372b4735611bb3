"""Closed-form inverse kinematics of the UR arms in numba, for batches of tool poses.

Every UR (UR3 ... UR30, CB3 and e-series) is the same DH chain with its own lengths, from the URDF frame ``base``
(our ``base_link`` turned by pi about z) to ``tool0``; A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i) with

    d = (d1, 0, 0, d4, d5, d6),  a = (0, a2, a3, 0, 0, 0),  alpha = (pi/2, 0, 0, pi/2, -pi/2, 0)

(Universal Robots' published parameters; the UR5's d = (0.089159, 0, 0, 0.10915, 0.09465, 0.0823),
a = (0, -0.425, -0.39225, 0, 0, 0) are ``UR5_D``, ``UR5_A``). The lengths of a loaded arm are fitted to its URDF
by `ur_dh.py`; the kernels take them as arguments.

The solution (R. S. Andersen, "Kinematics of the UR5", Aalborg University, 2018; K. Hawkins, "Analytic inverse
kinematics for the Universal Robots UR-5/UR-10 arms", Georgia Tech, 2013), for T = T_06:

* q1 from the wrist centre P_05 = T (0, 0, -d6, 1): q1 = atan2(P_05y, P_05x) +- acos(d4 / |P_05xy|) + pi/2;
* q5 = +- acos((p_x sin q1 - p_y cos q1 - d4) / d6);
* q6 from the axes of frame 0 seen in frame 6 (T_60 = T^-1): q6 = atan2((-X_y s1 + Y_y c1) / s5,
  (X_x s1 - Y_x c1) / s5); free when sin q5 = 0 (the wrist is singular), then q6 = 0;
* the wrist point P_14 of T_14 = T_01^-1 T (T_45 T_56)^-1 lies in frame 1's x-y plane (z = d4), where links 2 and
  3 are a planar two-link arm: q3 = +- acos((|P_14xy|^2 - a2^2 - a3^2) / (2 a2 a3)),
  q2 = atan2(P_14y, P_14x) - atan2(a3 sin q3, a2 + a3 cos q3), and q4 = atan2(X_34y, X_34x) from T_34.

Up to 8 solutions (shoulder, wrist, elbow branches), angles in [-pi, pi]. A branch whose acos argument leaves
[-1, 1] by more than ``REACH_TOL`` is unreachable and dropped; within it, the argument is clipped (a pose on the
boundary of the workspace).
"""

from __future__ import annotations

import numpy as np
from numba import njit

UR5_D = np.array([0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823])
UR5_A = np.array([0.0, -0.425, -0.39225, 0.0, 0.0, 0.0])
ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])
REACH_TOL = 1e-9
SINGULAR_S5 = 1e-10


@njit(cache=True)
def _dh(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    T = np.empty((4, 4))
    T[0, 0], T[0, 1], T[0, 2], T[0, 3] = ct, -st * ca, st * sa, a * ct
    T[1, 0], T[1, 1], T[1, 2], T[1, 3] = st, ct * ca, -ct * sa, a * st
    T[2, 0], T[2, 1], T[2, 2], T[2, 3] = 0.0, sa, ca, d
    T[3, 0], T[3, 1], T[3, 2], T[3, 3] = 0.0, 0.0, 0.0, 1.0
    return T


@njit(cache=True)
def _inv(T):
    """Inverse of a rigid transform."""
    out = np.zeros((4, 4))
    for i in range(3):
        for j in range(3):
            out[i, j] = T[j, i]
        out[i, 3] = -(T[0, i] * T[0, 3] + T[1, i] * T[1, 3] + T[2, i] * T[2, 3])
    out[3, 3] = 1.0
    return out


@njit(cache=True)
def forward(q, D, A):
    """T_06 (4, 4) of the DH chain with lengths D, A (6,) for arm angles q (6,)."""
    T = np.eye(4)
    for i in range(6):
        T = T @ _dh(q[i], D[i], A[i], ALPHA[i])
    return T


@njit(cache=True)
def _acos_branch(x, reach_tol):
    """acos of x clipped to [-1, 1] when within reach_tol of it; NaN when unreachable."""
    if x > 1.0 + reach_tol or x < -1.0 - reach_tol:
        return np.nan
    return np.arccos(min(1.0, max(-1.0, x)))


@njit(cache=True)
def _wrap(x):
    return (x + np.pi) % (2.0 * np.pi) - np.pi


@njit(cache=True)
def solve(T, D, A, reach_tol, out):
    """All solutions for T_06 (4, 4) of the chain with lengths D, A into out (8, 6); returns how many. Branches
    whose acos arguments leave [-1, 1] by more than reach_tol are dropped (REACH_TOL for an exact model)."""
    d1, a2, a3, d4, d5, d6 = D[0], A[1], A[2], D[3], D[4], D[5]
    px, py = T[0, 3] - d6 * T[0, 2], T[1, 3] - d6 * T[1, 2]  # wrist centre P_05
    r = np.hypot(px, py)
    if r < d4 - reach_tol:
        return 0
    phi = _acos_branch(min(d4 / r, 1.0), reach_tol)  # r > 0 here
    if np.isnan(phi):
        return 0
    psi = np.arctan2(py, px)
    Tinv = _inv(T)
    n = 0
    for s1 in (1.0, -1.0):
        q1 = psi + s1 * phi + 0.5 * np.pi
        c1, sn1 = np.cos(q1), np.sin(q1)
        t5 = _acos_branch((T[0, 3] * sn1 - T[1, 3] * c1 - d4) / d6, reach_tol)
        if np.isnan(t5):
            continue
        for s5 in (1.0, -1.0):
            q5 = s5 * t5
            sin5 = np.sin(q5)
            if abs(sin5) < SINGULAR_S5:
                q6 = 0.0
            else:
                q6 = np.arctan2((-Tinv[1, 0] * sn1 + Tinv[1, 1] * c1) / sin5, (Tinv[0, 0] * sn1 - Tinv[0, 1] * c1) / sin5)
            T01 = _dh(q1, d1, 0.0, ALPHA[0])
            T45 = _dh(q5, d5, 0.0, ALPHA[4])
            T56 = _dh(q6, d6, 0.0, ALPHA[5])
            T14 = _inv(T01) @ T @ _inv(T45 @ T56)
            x, y = T14[0, 3], T14[1, 3]  # the wrist point in the arm plane (frame 1's x-y; z is d4)
            rxy = np.hypot(x, y)
            t3 = _acos_branch((rxy * rxy - a2 * a2 - a3 * a3) / (2.0 * a2 * a3), reach_tol)
            if np.isnan(t3):
                continue
            for s3 in (1.0, -1.0):
                q3 = s3 * t3
                q2 = np.arctan2(y, x) - np.arctan2(a3 * np.sin(q3), a2 + a3 * np.cos(q3))  # planar two-link
                T13 = _dh(q2, 0.0, a2, 0.0) @ _dh(q3, 0.0, a3, 0.0)
                T34 = _inv(T13) @ T14
                q4 = np.arctan2(T34[1, 0], T34[0, 0])
                out[n, 0], out[n, 1], out[n, 2] = _wrap(q1), _wrap(q2), _wrap(q3)
                out[n, 3], out[n, 4], out[n, 5] = _wrap(q4), _wrap(q5), _wrap(q6)
                n += 1
    return n


@njit(cache=True)
def solve_many(Ts, D, A, reach_tol, sols, counts):
    """``solve`` for each pose of Ts (N, 4, 4): sols (N, 8, 6), counts (N,)."""
    for i in range(Ts.shape[0]):
        counts[i] = solve(Ts[i], D, A, reach_tol, sols[i])
