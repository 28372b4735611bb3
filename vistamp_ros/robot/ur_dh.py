"""The closed-form IK's model of a loaded arm: UR DH lengths fitted to its URDF, and refinement on the URDF itself.

Fit. Every UR is the DH chain of `ur_ik.py` with lengths L = (d1, a2, a3, d4, d5, d6). A loaded arm (any UR model's
ur_description URDF, or a calibrated one) is matched by L and joint zero offsets o (6,) (DH angle = q + o) that
minimise, over states q_k in the limits, the gap between the URDF's tool0 pose (in the DH frame ``base`` = base_link
turned pi about z) and the DH chain's. For fixed angles the DH tool position is linear in L (the rotations do not
depend on the lengths), so L starts from a linear least-squares solve with o = 0, then Levenberg-Marquardt
(scipy.optimize.least_squares) adjusts L and o together. A nominal description fits to rounding (1e-12 m: the
closed form is exact on it); a calibrated one leaves millimetres, because calibration moves joint axes in ways the
six-length chain cannot express (non-parallel shoulder and elbow axes, offsets along them).

Refinement. When the fit is not exact, every closed-form solution seeds Gauss-Newton on the URDF chain itself (the
one collision checking and the verifier use): dq = (J^T J + lambda I)^-1 J^T e with e the 6-vector of position and
rotation error of tool0 and J the geometric Jacobian (revolute joint k with world axis z_k through o_k contributes
(z_k x (p - o_k), z_k)). Seeds a few millimetres off converge in 2-4 steps (near a straight elbow ~10); a seed that does not reach the pose
within ``REFINED_TOLERANCE`` is dropped (near a singularity, where the nominal and calibrated solution sets differ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from vistamp_ros.robot import ur_ik

RZ_PI = np.diag([-1.0, -1.0, 1.0, 1.0])  # base_link -> the DH frame ``base`` (URDF joint base_link-base_fixed_joint)
EXACT_FIT = 1e-9  # m and rad: below this the closed form is exact on the loaded chain and is not refined
REFINED_TOLERANCE = 1e-10  # m and rad: a refined solution reaches the requested tool0 pose to this
DAMPING = 1e-9  # Levenberg damping of J^T J (rad^-2 scale): only matters where J is singular
MAX_STEP = 0.05  # rad per joint per step: a seed near a singular branch is not thrown to another solution
REFINE_STEPS = 30  # steps of at most MAX_STEP: a seed 1 rad off (a nominal branch near a singularity) still arrives
GIVE_UP_STEP, GIVE_UP_ERROR = 20, 1e-3  # still 1 mm / 1 mrad off after 20 steps (1 rad of travel): not converging
FIT_STATES = 48


@dataclass(frozen=True)
class UrDh:
    """The DH model of a loaded arm: d, a (6,) as in `ur_ik`, offset (6,) (DH angle = joint angle + offset), and
    the largest gap of its tool0 pose from the URDF's over the fitting states (m, rad)."""

    d: np.ndarray
    a: np.ndarray
    offset: np.ndarray
    residual_m: float
    residual_rad: float

    @property
    def exact(self) -> bool:
        return self.residual_m <= EXACT_FIT and self.residual_rad <= EXACT_FIT

    @property
    def reach(self) -> float:
        """Largest distance from the shoulder-lift axis point to tool0 (the two links plus the wrist offsets)."""
        return float(abs(self.a[1]) + abs(self.a[2]) + np.hypot(self.d[4], self.d[5]))


def _pose_gap(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """Largest position gap (m) and largest rotation-matrix entry gap (~rad) between pose stacks (N, 4, 4)."""
    return float(np.linalg.norm(A[:, :3, 3] - B[:, :3, 3], axis=1).max()), float(np.abs(A[:, :3, :3] - B[:, :3, :3]).max())


def _rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector (..., 3) of R_target R^T (the small-angle form: vee of its skew part)."""
    E = R_target @ np.swapaxes(R, -1, -2)
    return 0.5 * np.stack([E[..., 2, 1] - E[..., 1, 2], E[..., 0, 2] - E[..., 2, 0], E[..., 1, 0] - E[..., 0, 1]], -1)


def arm_frames(robot, Q_arm: np.ndarray) -> np.ndarray:
    """(N, 7, 4, 4) poses in the DH frame ``base`` of the arm joints' child frames and tool0, for arm angles (N, 6)."""
    from vistamp_ros.robot.kinematics import frame_poses_batch

    states = np.zeros((len(Q_arm), robot.dof))
    states[:, robot.n_base:] = Q_arm  # base at the origin: the mount is then the arm root's pose
    joints = [j for j in range(len(robot.chain_type)) if robot.chain_qidx[j] >= robot.n_base]
    frames = frame_poses_batch(robot, states, [j + 1 for j in joints] + [robot.tool0_frame])
    return (RZ_PI @ np.linalg.inv(robot.mount)) @ frames


def _dh_poses(Q: np.ndarray, d: np.ndarray, a: np.ndarray) -> np.ndarray:
    d, a = np.ascontiguousarray(d, dtype=np.float64), np.ascontiguousarray(a, dtype=np.float64)
    return np.stack([ur_ik.forward(np.ascontiguousarray(q), d, a) for q in Q])


def _lengths(L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.array([L[0], 0.0, 0.0, L[3], L[4], L[5]]), np.array([0.0, L[1], L[2], 0.0, 0.0, 0.0])


def fit_ur_dh(robot, n: int = FIT_STATES) -> UrDh:
    """The `UrDh` of ``robot``'s arm (6 revolute joints), fitted on ``n`` fixed states within its limits."""
    nb = robot.n_base
    Q = np.random.default_rng(0).uniform(np.maximum(robot.lower[nb:], -np.pi), np.minimum(robot.upper[nb:], np.pi),
                                         (n, 6))
    target = arm_frames(robot, Q)[:, -1]
    # the DH tool position is linear in the six lengths: column k is the position with length k alone set to 1
    basis = np.stack([_dh_poses(Q, *_lengths(np.eye(6)[k]))[:, :3, 3].ravel() for k in range(6)], axis=1)
    L0 = np.linalg.lstsq(basis, target[:, :3, 3].ravel(), rcond=None)[0]

    def residual(x):
        T = _dh_poses(Q + x[6:], *_lengths(x[:6]))
        return np.concatenate([(T[:, :3, 3] - target[:, :3, 3]).ravel(),
                               _rotation_error(target[:, :3, :3], T[:, :3, :3]).ravel()])

    x = least_squares(residual, np.concatenate([L0, np.zeros(6)]), method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15).x
    d, a = _lengths(x[:6])
    offset = (x[6:] + np.pi) % (2.0 * np.pi) - np.pi
    gap_m, gap_rad = _pose_gap(_dh_poses(Q + offset, d, a), target)
    return UrDh(d=d, a=a, offset=offset, residual_m=gap_m, residual_rad=gap_rad)


def refine(robot, T_target: np.ndarray, Q: np.ndarray, steps: int = REFINE_STEPS,
           max_step: float = MAX_STEP) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Newton on the URDF chain from seeds Q (N, 6) towards tool0 poses T_target (N, 4, 4) in the DH frame
    ``base``: (refined Q (N, 6), mask of those within REFINED_TOLERANCE). Only unconverged seeds are stepped, and a
    seed still more than GIVE_UP_ERROR off after GIVE_UP_STEP steps (a branch of the nominal chain that the
    calibrated one does not have) is abandoned."""
    Q = np.array(Q, dtype=np.float64)
    joints = [j for j in range(len(robot.chain_type)) if robot.chain_qidx[j] >= robot.n_base]
    axes = robot.chain_axis[joints]  # (6, 3) in each joint's child frame
    done = np.zeros(len(Q), dtype=bool)
    active = np.arange(len(Q))
    for step in range(steps + 1):
        F = arm_frames(robot, Q[active])
        tool, target = F[:, -1], T_target[active]
        err = np.concatenate([target[:, :3, 3] - tool[:, :3, 3], _rotation_error(target[:, :3, :3], tool[:, :3, :3])],
                             axis=1)
        worst = np.abs(err).max(axis=1)
        reached = worst <= REFINED_TOLERANCE
        done[active[reached]] = True
        keep = ~reached & ((step < max(GIVE_UP_STEP, steps // 2)) | (worst < GIVE_UP_ERROR))
        if step == steps or not keep.any():
            break
        active, F, err, tool = active[keep], F[keep], err[keep], tool[keep]
        z = np.einsum("nkij,kj->nki", F[:, :6, :3, :3], axes)  # (N, 6, 3) world joint axes
        lever = tool[:, None, :3, 3] - F[:, :6, :3, 3]
        J = np.concatenate([np.cross(z, lever), z], axis=2).transpose(0, 2, 1)  # (N, 6 rows, 6 joints)
        JT = J.transpose(0, 2, 1)
        step_q = np.linalg.solve(JT @ J + DAMPING * np.eye(6), (JT @ err[:, :, None]))[:, :, 0]
        big = np.abs(step_q).max(axis=1, keepdims=True)
        Q[active] += step_q * np.minimum(1.0, max_step / np.maximum(big, 1e-300))  # stay local near singular branches
    return Q, done
