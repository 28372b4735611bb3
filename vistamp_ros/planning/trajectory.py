"""Time parameterisation of a joint-space polyline within velocity and acceleration limits.

The planners return a piecewise-linear path whose straight segments were verified. To execute *exactly* that path
we stop at every waypoint and move along each segment with a synchronised trapezoidal profile: the joint with the
longest duration sets the time, and every joint follows the same normalised profile s(t) in [0, 1], so the
configuration stays on the segment q(s) = q0 + s (q1 - q0).

For one segment with per-joint distance d_i, limits v_i and a_i, the normalised profile must satisfy
|d_i| * s'(t) <= v_i and |d_i| * s''(t) <= a_i for all i, i.e. s' <= V = min_i v_i / |d_i| and
s'' <= A = min_i a_i / |d_i|. The time-optimal trapezoid for a unit distance is triangular when V^2 / A >= 1
(peak speed sqrt(A)), else it accelerates to V, cruises, and decelerates.
"""

from __future__ import annotations

import numpy as np


def _segment_profile(delta: np.ndarray, vel: np.ndarray, acc: np.ndarray) -> tuple[float, float, float]:
    """Return (duration, peak normalised speed, normalised acceleration) of one rest-to-rest segment."""
    moving = np.abs(delta) > 1e-12
    if not np.any(moving):
        return 0.0, 0.0, 0.0
    v_max = float(np.min(vel[moving] / np.abs(delta[moving])))
    a_max = float(np.min(acc[moving] / np.abs(delta[moving])))
    if v_max * v_max / a_max >= 1.0:  # triangular: never reaches v_max
        t_acc = np.sqrt(1.0 / a_max)
        return 2.0 * t_acc, a_max * t_acc, a_max
    t_acc = v_max / a_max
    t_cruise = (1.0 - v_max * t_acc) / v_max
    return 2.0 * t_acc + t_cruise, v_max, a_max


def _profile(t: np.ndarray, duration: float, v_peak: float, acc: float) -> tuple[np.ndarray, np.ndarray,
                                                                                  np.ndarray]:
    """Normalised position s(t), speed s'(t) and acceleration s''(t) of the trapezoid (rest to rest over
    [0, duration]). At a phase boundary the acceleration is the one of the phase that starts there."""
    t_acc = v_peak / acc
    s, sd, sdd = np.empty_like(t), np.empty_like(t), np.zeros_like(t)
    rising = t < t_acc
    falling = t >= duration - t_acc
    cruise = ~(rising | falling)
    s[rising] = 0.5 * acc * t[rising] ** 2
    sd[rising] = acc * t[rising]
    sdd[rising] = acc
    s[cruise] = 0.5 * acc * t_acc**2 + v_peak * (t[cruise] - t_acc)
    sd[cruise] = v_peak
    tr = np.maximum(duration - t[falling], 0.0)
    s[falling] = 1.0 - 0.5 * acc * tr**2
    sd[falling] = acc * tr
    sdd[falling] = -acc
    return np.clip(s, 0.0, 1.0), sd, sdd


def scaled_limits(velocity_limits, acceleration_limits, velocity_scale: float, acceleration_scale: float):
    """The limits times their scales, checked: scales in (0, 1], limits positive."""
    if not (0.0 < velocity_scale <= 1.0 and 0.0 < acceleration_scale <= 1.0):
        raise ValueError("velocity and acceleration scales must be in (0, 1]")
    vel = np.asarray(velocity_limits, dtype=np.float64) * velocity_scale
    acc = np.asarray(acceleration_limits, dtype=np.float64) * acceleration_scale
    if np.any(vel <= 0) or np.any(acc <= 0):
        raise ValueError("velocity and acceleration limits must be positive")
    return vel, acc


def stop_at_waypoints(
    path: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
    sample_dt: float = 0.1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(times, positions, velocities, accelerations) of the synchronised trapezoids, one per segment, rest to
    rest: every state is on a verified segment. Velocities are continuous (zero at each waypoint); accelerations
    jump where a phase changes."""
    path = np.asarray(path, dtype=np.float64)
    if path.ndim != 2 or len(path) < 1:
        raise ValueError("path must be a (K, dof) array with K >= 1")
    vel, acc = scaled_limits(velocity_limits, acceleration_limits, velocity_scale, acceleration_scale)
    dof = path.shape[1]
    times, points, speeds, accels = [0.0], [path[0]], [np.zeros(dof)], [np.zeros(dof)]
    t0 = 0.0
    for q0, q1 in zip(path[:-1], path[1:]):
        delta = q1 - q0
        duration, v_peak, a = _segment_profile(delta, vel, acc)
        if duration <= 0.0:
            continue
        n = max(1, int(np.ceil(duration / sample_dt)))
        local = np.linspace(0.0, duration, n + 1)[1:]
        s, sd, sdd = _profile(local, duration, v_peak, a)
        s[-1], sd[-1], sdd[-1] = 1.0, 0.0, 0.0
        accels[-1] = a * delta  # the previous point (a waypoint at rest) starts this segment's acceleration
        for tl, sl, sdl, sddl in zip(local, s, sd, sdd):
            times.append(t0 + tl)
            points.append(q0 + sl * delta)
            speeds.append(sdl * delta)
            accels.append(sddl * delta)
        points[-1] = q1.copy()
        t0 += duration
    accels[-1] = np.zeros(dof)
    return np.asarray(times), np.asarray(points), np.asarray(speeds), np.asarray(accels)
