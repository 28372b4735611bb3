"""The trajectory sent to a controller, from a verified path: blended and time-optimal when the exact checker
accepts it, else the stop-at-every-waypoint trapezoids (which stay on the verified segments).

The blended trajectory leaves the verified segments (by at most ``BlendOptions.max_deviation`` at the corners), so
it is re-verified here: its states every ``VERIFY_DT`` seconds, and the chords between them at the verifier's
resolution, on the exact meshes (the same checker and resolution as ``verify_plan``). Between two such states the
trajectory sags from the chord by at most a dt^2 / 8 (a the largest acceleration): 3.14 rad/s^2 and 20 ms give
1.6e-4 rad, far below the 5 mrad grid of the checker. When a blend collides, a blend a quarter as wide is tried,
then the trapezoids.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from vistamp_ros.planning.smooth_trajectory import (BlendOptions, blended_trajectory, controller_points,
                                                    deviation_from_polyline)
from vistamp_ros.planning.trajectory import stop_at_waypoints

VERIFY_DT = 0.02  # s between re-verified states of a blended trajectory
BLENDED = "blended"
STOP_AT_WAYPOINTS = "stop_at_waypoints"


@dataclass(frozen=True)
class ExecutableTrajectory:
    times: np.ndarray  # (K,) s from the start
    positions: np.ndarray  # (K, dof)
    velocities: np.ndarray
    accelerations: np.ndarray
    method: str  # BLENDED or STOP_AT_WAYPOINTS
    deviation: float  # largest distance (rad, joint space) of a re-verified state from the verified path
    notes: list[str] = field(default_factory=list)  # why a blend was given up

    @property
    def duration(self) -> float:
        return float(self.times[-1])


def executable_trajectory(robot, exact_checker, path: np.ndarray, velocity_scale: float, acceleration_scale: float,
                          resolution: float, options: BlendOptions = BlendOptions()) -> ExecutableTrajectory:
    """See the module docstring. ``path`` must be a verified path; ``exact_checker`` is the world's."""
    path = np.asarray(path, dtype=np.float64)
    vel, acc = robot.velocity_limits, robot.acceleration_limits
    notes: list[str] = []
    if len(path) > 2 and options.max_deviation > 0:
        for deviation in (options.max_deviation, options.max_deviation / 4):
            try:
                timed = blended_trajectory(path, vel, acc, velocity_scale, acceleration_scale,
                                           replace(options, max_deviation=deviation))
            except (RuntimeError, ValueError) as exc:
                notes.append(f"blend {deviation:g} rad: {exc}")
                continue
            n = max(1, int(np.ceil(timed.duration / VERIFY_DT)))
            states = timed.sample(np.linspace(0.0, timed.duration, n + 1))[0]
            states[0], states[-1] = path[0], path[-1]
            if not np.all(robot.within_limits(states)):
                notes.append(f"blend {deviation:g} rad leaves the joint limits")
                continue
            bad = exact_checker.first_invalid_segment(states, resolution)
            if bad >= 0:
                notes.append(f"blend {deviation:g} rad collides at t = {timed.duration * bad / n:.2f} s")
                continue
            times, q, qd, qdd = controller_points(timed, options.sample_dt, path[0], path[-1])
            return ExecutableTrajectory(times, q, qd, qdd, BLENDED, deviation_from_polyline(states, path), notes)
    times, q, qd, qdd = stop_at_waypoints(path, vel, acc, velocity_scale, acceleration_scale, options.sample_dt)
    return ExecutableTrajectory(times, q, qd, qdd, STOP_AT_WAYPOINTS, 0.0, notes)
