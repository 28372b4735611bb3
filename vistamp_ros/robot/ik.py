"""Inverse kinematics: analytic UR arm IK (``ur_ik``, compiled) and flashlight-pose IK for both robots.

Frames. ``ur_ik`` (like ur-analytic-ik, its test reference) solves the UR DH chain from the URDF frame `base` to
`tool0`; `base` is our arm root `base_link` turned by pi about z (URDF joint ``base_link-base_fixed_joint``, rpy
(0, 0, -pi)). So for a target ``T_armbase_tool0`` (tool0 in base_link coordinates) we solve
``Rz(pi) @ T_armbase_tool0`` with the lengths `ur_dh.py` fitted to the loaded arm (joint angle = DH angle -
offset), and, when the arm is not exactly a DH chain (a calibrated description), refine each solution on the URDF;
an arm no UR chain fits is solved numerically (`numeric_ik.py`). The solver returns up to 8 solutions, angles in
[-pi, pi]; each joint with
limits wider than 2 pi has further equivalent values theta + 2 pi k, and `variants="all"` returns every in-limit
combination (a UR5 with +-2 pi limits has up to 2^5 per solution; the elbow is +-pi), `variants="one"` only the
representative closest to the middle of each joint's range.

Flashlight IK. The beam apex pose is ``T_apex = T_tool0 @ flashlight_offset`` (beam = apex +z), so a wanted apex
pose gives ``T_tool0 = T_apex @ inv(flashlight_offset)``. The roll about the beam is free and sampled. For the
mobile robot the base (x, y, yaw) is sampled so that the shoulder is within reach of tool0 (see
`_sample_bases`), then the arm is solved in the mount frame of each base sample.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vistamp_ros.robot import ur_ik
from vistamp_ros.robot.ur_dh import RZ_PI, refine

SEED_REACH_TOL = 0.05  # acos-argument slack for seeds of a model that is refined (dropped unless refinement reaches)
REACH_SLACK = 0.01  # m added to the arm's reach when discarding hopeless base samples (IK decides)


@njit(cache=True)
def _wrap_variants(sol, lower, upper, one):
    """2 pi shifts of the rows of sol (k,6) that fall within [lower, upper]: all combinations, or (one=True) per
    joint only the in-limit value closest to the middle of the range. Values within 1e-9 of a limit are clipped
    onto it (e.g. the solver's pi for an elbow limited to +-pi); a row with a joint that has no in-limit value
    is dropped. Returns (rows (m, 6), index of the source row of each (m,))."""
    tau, eps = 2.0 * np.pi, 1e-9
    k = sol.shape[0]
    vals = np.empty((k, 6, 8))
    cnt = np.zeros((k, 6), dtype=np.int64)
    total = 0
    for i in range(k):
        prod = 1
        for j in range(6):
            lo, hi = lower[j], upper[j]
            kmin = np.ceil((lo - sol[i, j]) / tau - eps)
            kmax = np.floor((hi - sol[i, j]) / tau + eps)
            best, bestd = 0.0, np.inf
            c = 0
            m = kmin
            while m <= kmax and c < 8:
                v = min(max(sol[i, j] + m * tau, lo), hi)
                if one:
                    d = abs(v - 0.5 * (lo + hi))
                    if d < bestd:
                        best, bestd = v, d
                else:
                    vals[i, j, c] = v
                c += 1
                m += 1.0
            if one and c > 0:
                vals[i, j, 0] = best
                c = 1
            cnt[i, j] = c
            prod *= c
        total += prod
    out = np.empty((total, 6))
    src = np.empty(total, dtype=np.int64)
    r = 0
    idx = np.zeros(6, dtype=np.int64)
    for i in range(k):
        ok = True
        for j in range(6):
            if cnt[i, j] == 0:
                ok = False
        if not ok:
            continue
        idx[:] = 0
        while True:
            for j in range(6):
                out[r, j] = vals[i, j, idx[j]]
            src[r] = i
            r += 1
            j = 0
            while j < 6:  # mixed-radix increment
                idx[j] += 1
                if idx[j] < cnt[i, j]:
                    break
                idx[j] = 0
                j += 1
            if j == 6:
                break
    return out[:r], src[:r]


def _solve_poses(robot, T_armbase_tool0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All solutions of tool0 poses (N, 4, 4) in base_link coordinates: rows (k, 6) and each row's pose index."""
    T = np.ascontiguousarray(RZ_PI @ T_armbase_tool0)  # base_link -> the DH frame ``base``
    if robot.numeric_ik is not None:  # not a UR: seeded Gauss-Newton (numeric_ik.py)
        return robot.numeric_ik.solve(robot, T)
    dh = robot.ur_dh
    sols = np.empty((len(T), 8, 6))
    counts = np.empty(len(T), dtype=np.int64)
    # a model that is not exact may miss poses near the workspace boundary by its fit residual: seed from there
    ur_ik.solve_many(T, dh.d, dh.a, ur_ik.REACH_TOL if dh.exact else SEED_REACH_TOL, sols, counts)
    keep = np.arange(8)[None, :] < counts[:, None]
    rows, pose = sols[keep] - dh.offset, np.nonzero(keep)[0]
    if dh.exact or not len(rows):
        return rows, pose
    rows, reached = refine(robot, T[pose], rows)
    return rows[reached], pose[reached]


def arm_ik(robot, T_armbase_tool0: np.ndarray, variants: str = "all", arm_limits=None) -> np.ndarray:
    """All analytic UR solutions (k, 6) for tool0 at `T_armbase_tool0` (4,4, in the arm's base_link frame).

    Solutions are wrapped into the arm joint limits, or into ``arm_limits`` = (lower, upper) (6,) if given (see
    module docstring for `variants`); k may be 0.
    """
    rows, _ = _arm_ik_many(robot, np.asarray(T_armbase_tool0, dtype=np.float64).reshape(1, 4, 4), variants,
                           arm_limits)
    return rows


def _arm_ik_many(robot, T_armbase_tool0: np.ndarray, variants: str, arm_limits) -> tuple[np.ndarray, np.ndarray]:
    """``arm_ik`` of poses (N, 4, 4) in one compiled call: (solutions (k, 6), pose index of each (k,))."""
    if variants not in ("all", "one"):
        raise ValueError(f"variants must be 'all' or 'one', got {variants!r}")
    sols, pose = _solve_poses(robot, T_armbase_tool0)
    if not len(sols):
        return np.zeros((0, 6)), np.zeros(0, dtype=np.int64)
    nb = robot.n_base
    lo, hi = (robot.lower[nb:], robot.upper[nb:]) if arm_limits is None else arm_limits
    rows, src = _wrap_variants(sols, np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64),
                               variants == "one")
    return rows, pose[src]


def beam_rotations(axis: np.ndarray, rolls: np.ndarray) -> np.ndarray:
    """(n,3,3) rotations whose z column is the unit `axis`, turned about it by each roll angle."""
    z = np.asarray(axis, dtype=np.float64).reshape(3)
    n = np.linalg.norm(z)
    if not n > 0 or not np.isfinite(n):
        raise ValueError(f"beam axis must be a finite non-zero vector, got {axis!r}")
    z = z / n
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x0 = ref - z * (ref @ z)
    x0 /= np.linalg.norm(x0)
    y0 = np.cross(z, x0)
    c, s = np.cos(rolls)[:, None], np.sin(rolls)[:, None]
    x = c * x0 + s * y0
    y = -s * x0 + c * y0
    return np.stack([x, y, np.broadcast_to(z, x.shape)], axis=2)


def look_at_poses(apex, target, n_roll: int, roll0: float = 0.0) -> np.ndarray:
    """(n_roll, 4, 4) beam poses at `apex` with z towards `target`, rolls roll0 + 2 pi k / n_roll."""
    apex = np.asarray(apex, dtype=np.float64).reshape(3)
    axis = np.asarray(target, dtype=np.float64).reshape(3) - apex
    rolls = roll0 + 2.0 * np.pi * np.arange(n_roll) / n_roll
    T = np.tile(np.eye(4), (n_roll, 1, 1))
    T[:, :3, :3] = beam_rotations(axis, rolls)
    T[:, :3, 3] = apex
    return T


def _base_pose(x, y, yaw) -> np.ndarray:
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T


def _sample_bases(robot, tool_pos: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    """Base states (m <= n, 3) whose shoulder (lift-axis point) is within the arm's reach of `tool_pos`.

    The shoulder lift point S sits at a fixed place s_b in the base frame (mount, then z up d1 and the shoulder
    offset ignored, folded into the reach bound), so S_world = (x, y, 0) + Rz(yaw) s_b. We draw yaw
    uniformly in its limits and S's horizontal offset from tool_pos uniformly over the disc of radius
    sqrt(R^2 - dz^2), then solve for (x, y); samples outside the base limits are dropped.
    """
    s_b = (np.asarray(robot.mount) @ np.array([0.0, 0.0, robot.ur_dh.d[0], 1.0]))[:3]
    dz = tool_pos[2] - s_b[2]
    reach = robot.ur_dh.reach + REACH_SLACK
    if abs(dz) >= reach:
        return np.zeros((0, 3))
    rho_max = np.sqrt(reach**2 - dz**2)
    yaw = rng.uniform(robot.lower[2], robot.upper[2], n)
    rho = rho_max * np.sqrt(rng.uniform(0.0, 1.0, n))
    phi = rng.uniform(-np.pi, np.pi, n)
    sx = tool_pos[0] + rho * np.cos(phi)
    sy = tool_pos[1] + rho * np.sin(phi)
    c, s = np.cos(yaw), np.sin(yaw)
    x = sx - (c * s_b[0] - s * s_b[1])
    y = sy - (s * s_b[0] + c * s_b[1])
    B = np.stack([x, y, yaw], axis=1)
    ok = np.all((B >= robot.lower[:3]) & (B <= robot.upper[:3]), axis=1)
    return B[ok]


def ik_flashlight(
    robot,
    apex,
    axis,
    rng: np.random.Generator,
    n_base_samples: int = 32,
    n_roll: int = 8,
    variants: str = "all",
    base_filter=None,
    arm_limits=None,
) -> np.ndarray:
    """All in-limit joint states (k, dof) with the beam apex at `apex` looking along `axis` (not collision-checked).

    Rolls about the beam: n_roll evenly spaced angles with a random phase. Mobile robot: n_base_samples base
    placements from `_sample_bases`, kept where ``base_filter`` (a mask over (m, 3) bases, if given) allows.
    ``arm_limits``: the window the arm angles are wrapped into (default: the joint limits). k may be 0.
    """
    apex = np.asarray(apex, dtype=np.float64).reshape(3)
    phase = rng.uniform(0.0, 2.0 * np.pi)
    rolls = phase + 2.0 * np.pi * np.arange(n_roll) / n_roll
    T_apex = np.tile(np.eye(4), (n_roll, 1, 1))
    T_apex[:, :3, :3] = beam_rotations(axis, rolls)
    T_apex[:, :3, 3] = apex
    T_tool = T_apex @ np.linalg.inv(robot.flashlight_offset)  # (n_roll, 4, 4) world poses of tool0
    if robot.n_base == 0:
        rows, _ = _arm_ik_many(robot, np.linalg.inv(robot.mount) @ T_tool, variants, arm_limits)
        return rows
    bases = _sample_bases(robot, T_tool[0, :3, 3], rng, n_base_samples)
    if base_filter is not None and len(bases):
        bases = bases[base_filter(bases)]
    if not len(bases):
        return np.zeros((0, robot.dof))
    inv_armbase = np.linalg.inv(np.stack([_base_pose(*b) for b in bases]) @ robot.mount)  # (B, 4, 4)
    local = (inv_armbase[:, None] @ T_tool[None, :]).reshape(-1, 4, 4)  # base-major, roll-minor
    rows, pose = _arm_ik_many(robot, local, variants, arm_limits)
    return np.concatenate([bases[pose // len(T_tool)], rows], axis=1)


IK_MODEL_TOLERANCE = 1e-6  # m and rad: the IK must reproduce the loaded chain's tool0 to this


def ik_model_mismatch(robot, n: int = 20) -> tuple[float, float]:
    """(largest position error m, largest rotation error rad) of the IK on the loaded chain: for ``n`` fixed states
    within the arm's limits, tool0's pose by the chain's FK, solved by `arm_ik`, and the nearest solution's FK
    compared with it (inf when a pose gets no solution). ~1e-12 for every ur_description arm (the closed form is
    exact), ~1e-11 for a calibrated one (refined); the closed form gets no or wrong solutions for an arm the UR DH
    model does not fit (the model then falls back to `numeric_ik`)."""
    from vistamp_ros.robot.ur_dh import arm_frames

    nb = robot.n_base
    Q = np.random.default_rng(0).uniform(np.maximum(robot.lower[nb:], -np.pi), np.minimum(robot.upper[nb:], np.pi),
                                         (n, robot.dof - nb))
    targets = np.linalg.inv(RZ_PI) @ arm_frames(robot, Q)[:, -1]  # tool0 in base_link coordinates
    worst_p = worst_r = 0.0
    wide = (np.full(6, -4.0 * np.pi), np.full(6, 4.0 * np.pi))  # every solution: the check is of the model, not limits
    for T in targets:
        sols = arm_ik(robot, T, variants="one", arm_limits=wide)
        if not len(sols):
            return np.inf, np.inf
        reached = np.linalg.inv(RZ_PI) @ arm_frames(robot, sols)[:, -1]
        gap_p = np.linalg.norm(reached[:, :3, 3] - T[:3, 3], axis=1)
        gap_r = np.abs(reached[:, :3, :3] - T[:3, :3]).max(axis=(1, 2))
        best = int(np.argmin(gap_p + gap_r))
        worst_p, worst_r = max(worst_p, float(gap_p[best])), max(worst_r, float(gap_r[best]))
    return worst_p, worst_r
