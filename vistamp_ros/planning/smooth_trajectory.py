"""A trajectory that does not stop at every waypoint: corner blends, then a time-optimal parameterisation (TOPP-RA).

The verified path is a polyline q_0 .. q_{K-1}. Stopping at each waypoint (trajectory.stop_at_waypoints) follows it
exactly but brakes to rest at every corner. Here each inner corner q_i is replaced by a quadratic Bezier arc

    b(u) = (1 - u)^2 (q_i - r u_1) + 2 u (1 - u) q_i + u^2 (q_i + r u_2),   u in [0, 1],

with u_1, u_2 the unit directions of the segments in and out and r the distance along each segment where the arc
starts and ends. The arc is tangent to both segments (the path is C^1) and lies in the triangle of its three
control points, so it stays inside the joint box; its farthest point from the corner is b(1/2), at distance
r |u_2 - u_1| / 4, so r = min(4 delta / |u_2 - u_1|, L_in / 2, L_out / 2) keeps every state within ``delta`` of the
corner (in joint space, radians) and two arcs never overlap. MoveIt's TOTG blends corners the same way, with circular
arcs and a path tolerance (default 0.1 rad).

The blended curve is sampled densely, parameterised by its chord length and handed to toppra (Pham & Pham, "A New
Approach to Time-Optimal Path Parameterization Based on Reachability Analysis", T-RO 2018) with per-joint velocity
and acceleration limits; the ``ParametrizeConstAccel`` output keeps every sample within both limits. The arcs leave
the verified segments, so the result must be re-verified by the exact checker (PlanningSession.trajectory does, on
states spaced at the verifier's resolution) before it is sent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.planning.trajectory import scaled_limits


@dataclass(frozen=True)
class BlendOptions:
    # MoveIt's TOTG path_tolerance default is 0.1 rad; half of it keeps the arcs close to the verified segments.
    max_deviation: float = 0.05
    # Spacing of the dense samples of the blended curve handed to the spline (rad, Euclidean in joint space).
    curve_step: float = 0.01
    # TOPP-RA grid: one point per this much chord length (at least 100). The limits hold at grid points only; with
    # a grid a fifth of curve_step the sampled accelerations stayed within 1.000 of the limit on random 6-joint
    # paths, with a grid as coarse as curve_step they reached 2x (measured: test/planning/test_smooth_trajectory.py).
    grid_step: float = 0.002
    # toppra gets the limits times this; a trajectory still above a limit anywhere is recomputed with lower ones.
    limit_margin: float = 0.98
    # Seconds between the points sent to the controller; joint_trajectory_controller interpolates quintic between
    # points that carry positions, velocities and accelerations.
    sample_dt: float = 0.05


def _corner_radii(path: np.ndarray, max_deviation: float) -> np.ndarray:
    """r_i of every waypoint (0 at the ends and where the path goes straight on)."""
    seg = np.diff(path, axis=0)
    length = np.linalg.norm(seg, axis=1)
    radii = np.zeros(len(path))
    for i in range(1, len(path) - 1):
        if length[i - 1] <= 0 or length[i] <= 0:
            continue
        turn = np.linalg.norm(seg[i] / length[i] - seg[i - 1] / length[i - 1])
        if turn < 1e-9:
            continue
        radii[i] = min(4.0 * max_deviation / turn, 0.5 * length[i - 1], 0.5 * length[i])
    return radii


def blended_curve(path: np.ndarray, max_deviation: float, step: float) -> np.ndarray:
    """Dense samples (N, dof) of the polyline with its corners blended; first and last samples are the path's
    ends, consecutive samples at most ``step`` apart."""
    path = np.asarray(path, dtype=np.float64)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-12])
    path = path[keep]
    if len(path) < 2:
        return path.copy()
    radii = _corner_radii(path, max_deviation) if max_deviation > 0 else np.zeros(len(path))
    pieces = [path[:1]]
    for i in range(len(path) - 1):
        q0, q1 = path[i], path[i + 1]
        d = q1 - q0
        length = float(np.linalg.norm(d))
        u = d / length
        a, b = q0 + radii[i] * u, q1 - radii[i + 1] * u  # the straight part between the two arcs
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pieces.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
        if i + 1 < len(path) - 1 and radii[i + 1] > 0:
            u_out = (path[i + 2] - q1) / np.linalg.norm(path[i + 2] - q1)
            p0, p1, p2 = b, q1, q1 + radii[i + 1] * u_out
            n = max(2, int(np.ceil(2.0 * radii[i + 1] / step)))
            s = np.linspace(0.0, 1.0, n + 1)[1:, None]
            pieces.append((1 - s) ** 2 * p0 + 2 * s * (1 - s) * p1 + s**2 * p2)
    curve = np.concatenate(pieces)
    curve[-1] = path[-1]
    # an arc may end where the next one starts (no straight part between them): drop the repeated sample
    keep = np.concatenate([[True], np.linalg.norm(np.diff(curve, axis=0), axis=1) > 1e-12])
    keep[-1] = True
    curve = curve[keep]
    if len(curve) > 2 and np.linalg.norm(curve[-1] - curve[-2]) <= 1e-12:
        curve = np.delete(curve, -2, axis=0)
    return curve


def deviation_from_polyline(points: np.ndarray, path: np.ndarray) -> float:
    """Largest distance of any of ``points`` from the polyline ``path`` (joint space, Euclidean)."""
    path = np.asarray(path, dtype=np.float64)
    if len(path) == 1:
        return float(np.linalg.norm(points - path[0], axis=1).max())
    a, b = path[:-1], path[1:]
    d = b - a
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    rel = points[:, None, :] - a[None, :, :]
    s = np.clip(np.einsum("nkj,kj->nk", rel, d) / dd, 0.0, 1.0)
    nearest = a[None] + s[..., None] * d[None]
    return float(np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1).max())


@dataclass(frozen=True)
class TimedCurve:
    """A time-parameterised curve: evaluate positions, velocities and accelerations at any times in
    [0, duration]."""

    duration: float
    _trajectory: object

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.clip(np.asarray(times, dtype=np.float64), 0.0, self.duration)
        traj = self._trajectory
        return np.atleast_2d(traj(t)), np.atleast_2d(traj(t, 1)), np.atleast_2d(traj(t, 2))


def time_optimal(curve: np.ndarray, velocity_limits: np.ndarray, acceleration_limits: np.ndarray,
                 grid_step: float) -> TimedCurve:
    """TOPP-RA along the dense curve (rest to rest). Raises RuntimeError when toppra finds no parameterisation."""
    import toppra
    import toppra.algorithm
    import toppra.constraint

    seg = np.linalg.norm(np.diff(curve, axis=0), axis=1)
    ss = np.concatenate([[0.0], np.cumsum(seg)])
    path = toppra.SplineInterpolator(ss, curve, bc_type="clamped")
    vlim = np.stack([-velocity_limits, velocity_limits], axis=1)
    alim = np.stack([-acceleration_limits, acceleration_limits], axis=1)
    n_grid = int(np.clip(np.ceil(ss[-1] / grid_step), 100, 20000)) + 1
    instance = toppra.algorithm.TOPPRA(
        [toppra.constraint.JointVelocityConstraint(vlim), toppra.constraint.JointAccelerationConstraint(alim)],
        path, gridpoints=np.linspace(0.0, ss[-1], n_grid), parametrizer="ParametrizeConstAccel")
    trajectory = instance.compute_trajectory(0.0, 0.0)
    if trajectory is None:
        raise RuntimeError("TOPP-RA found no feasible parameterisation of the blended path")
    return TimedCurve(float(trajectory.duration), trajectory)


def blended_trajectory(path: np.ndarray, velocity_limits, acceleration_limits, velocity_scale: float = 1.0,
                       acceleration_scale: float = 1.0, options: BlendOptions = BlendOptions()) -> TimedCurve:
    """The blended curve of ``path`` (options.max_deviation), time-optimal within the scaled limits."""
    vel, acc = scaled_limits(velocity_limits, acceleration_limits, velocity_scale, acceleration_scale)
    curve = blended_curve(path, options.max_deviation, options.curve_step)
    if len(curve) < 2:
        raise ValueError("the path does not move")
    shrink = options.limit_margin
    for _ in range(3):
        timed = time_optimal(curve, shrink * vel, shrink * acc, options.grid_step)
        excess = limit_excess(timed, vel, acc)
        if excess <= 1.0:
            return timed
        shrink *= options.limit_margin / excess
    raise RuntimeError(f"TOPP-RA's trajectory exceeds a joint limit {excess:.3f}-fold after lowering the limits")


def limit_excess(timed: "TimedCurve", velocity_limits: np.ndarray, acceleration_limits: np.ndarray,
                 dt: float = 0.0005) -> float:
    """Largest |velocity| / limit or |acceleration| / limit of the trajectory, sampled every ``dt`` s."""
    n = max(2, int(np.ceil(timed.duration / dt)))
    _q, qd, qdd = timed.sample(np.linspace(0.0, timed.duration, n + 1))
    return float(max(np.max(np.abs(qd) / velocity_limits), np.max(np.abs(qdd) / acceleration_limits)))


def controller_points(timed: TimedCurve, sample_dt: float, start: np.ndarray, goal: np.ndarray):
    """(times, positions, velocities, accelerations) every ~sample_dt s; the first point is ``start`` and the last
    ``goal``, both at rest."""
    n = max(1, int(np.ceil(timed.duration / sample_dt)))
    times = np.linspace(0.0, timed.duration, n + 1)
    q, qd, qdd = timed.sample(times)
    q[0], q[-1] = start, goal
    qd[0], qd[-1], qdd[-1] = 0.0, 0.0, 0.0
    return times, q, qd, qdd
