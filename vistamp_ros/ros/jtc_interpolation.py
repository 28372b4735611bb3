"""Sampling a JointTrajectory the way ros2_controllers' joint_trajectory_controller does (pure, no rclpy).

joint_trajectory_controller (Jazzy, `trajectory.cpp`, interpolation_method "splines") samples between two points with
the polynomial their fields allow: quintic when both carry positions, velocities and accelerations, cubic with
positions and velocities, linear with positions only. Before the first point it interpolates from the state the
controller was in when the trajectory arrived (at the trajectory's start time) to the first point; after the last
point it holds the last point. Times are relative to the trajectory start (header stamp, or "now" when zero).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrajectoryPoints:
    """A trajectory as arrays: times (K,) strictly increasing and > 0 or the first == 0, positions (K, n);
    velocities / accelerations (K, n) or None when the points do not carry them."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None
    accelerations: np.ndarray | None

    @property
    def duration(self) -> float:
        return float(self.times[-1])


def _hermite(t: float, T: float, p0, v0, a0, p1, v1, a1):
    """Position, velocity, acceleration at t in [0, T] of the polynomial matching the given end states: quintic if
    both accelerations are given, cubic if velocities, else linear."""
    if T <= 0:
        return p1.copy(), np.zeros_like(p1) if v1 is None else v1.copy(), np.zeros_like(p1)
    if v0 is None or v1 is None:
        v = (p1 - p0) / T
        return p0 + v * t, v, np.zeros_like(p0)
    if a0 is None or a1 is None:  # cubic: c0 + c1 t + c2 t^2 + c3 t^3
        c2 = (3 * (p1 - p0) - (2 * v0 + v1) * T) / T**2
        c3 = (2 * (p0 - p1) + (v0 + v1) * T) / T**3
        return (p0 + v0 * t + c2 * t**2 + c3 * t**3, v0 + 2 * c2 * t + 3 * c3 * t**2, 2 * c2 + 6 * c3 * t)
    h = p1 - p0 - v0 * T - 0.5 * a0 * T**2  # what the quintic terms must add to reach p1, v1, a1
    dv = v1 - v0 - a0 * T
    da = a1 - a0
    c3 = (10 * h - 4 * dv * T + 0.5 * da * T**2) / T**3
    c4 = (-15 * h + 7 * dv * T - da * T**2) / T**4
    c5 = (6 * h - 3 * dv * T + 0.5 * da * T**2) / T**5
    pos = p0 + v0 * t + 0.5 * a0 * t**2 + c3 * t**3 + c4 * t**4 + c5 * t**5
    vel = v0 + a0 * t + 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
    acc = a0 + 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3
    return pos, vel, acc


def sample(points: TrajectoryPoints, start_state: tuple[np.ndarray, np.ndarray], t: float):
    """(position, velocity, acceleration) at ``t`` s after the trajectory start; ``start_state`` = (position,
    velocity) of the controller when the trajectory arrived."""
    times, P = points.times, points.positions
    V, A = points.velocities, points.accelerations

    def at(k):
        return P[k], None if V is None else V[k], None if A is None else A[k]

    if t >= times[-1]:
        p, v, _a = at(len(times) - 1)
        return p.copy(), np.zeros_like(p) if v is None else v.copy(), np.zeros_like(p)
    if t < times[0]:
        p1, v1, a1 = at(0)
        p0, v0 = start_state
        return _hermite(t, times[0], p0, None if v1 is None else v0, None if a1 is None else np.zeros_like(p0),
                        p1, v1, a1)
    k = int(np.searchsorted(times, t, side="right")) - 1
    p0, v0, a0 = at(k)
    p1, v1, a1 = at(k + 1)
    return _hermite(t - times[k], times[k + 1] - times[k], p0, v0, a0, p1, v1, a1)
