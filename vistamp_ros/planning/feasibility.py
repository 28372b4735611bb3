"""Necessary conditions checked before any search: a request failing one is impossible, and is told so at once.

Both checks are proofs, not heuristics: each bounds what *any* configuration could achieve under the definitions
the planners and the verifier share (``goal_test.py``: a goal lights at least ``threshold`` = alpha + 0.02 of the
dense fixed sample ``visibility.fov.exact_samples`` of the ball; a point is lit when it is in the cone, within
range, and the segment from the apex is clear), so a request they refuse has no solution, whatever the time limit.

1. **Free fraction** (``TARGET_NOT_VISIBLE``). A sample point inside an obstacle (a solid box, ball or closed
   mesh of the scene the target is seen in, i.e. without the target's own objects) is hidden from every apex
   outside that obstacle: the segment to it enters the obstacle. So no beam lights more than the share of points
   outside the obstacles. ``free_slack`` (0.005, ~20 of 4096 points) covers points lying exactly on an obstacle
   surface, which the solid test counts as inside while the ray test, by design, does not hide them.
2. **Reach** (``TARGET_OUT_OF_REACH``). Every apex the robot can place lies within ``L`` of the first arm joint's
   origin, ``L`` the sum of the lengths of the chain's fixed translations after it (triangle inequality; the
   joint's rotation keeps its own origin), and that origin is fixed (fixed arm) or moves with the base inside its
   x / y limits at a fixed height and distance from the base axis (mobile). When even the nearest such apex is
   farther than ``range + r`` from the target's centre, no point of the ball is in range.

Not done here (they would be heuristics): "no VI-tree region sees alpha of it" (the tree's visibility is sampled),
and a lower bound on the apex distance (the cone must be wide enough to hold alpha of the ball).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.robot.kinematics import PRISMATIC
from vistamp_ros.planning.status import Status
from vistamp_ros.visibility.fov import exact_samples

EXACT_POINTS = 4096  # the dense sample of the goal test and the verifier (visibility.fov.visible_fraction_exact)


@dataclass(frozen=True)
class Infeasible:
    status: Status
    message: str


@dataclass(frozen=True)
class ApexReach:
    """Where the beam apex can be: within ``length`` of a pivot that sits at height ``z`` and horizontal distance
    ``radius`` from a base point ranging over the box ``[xy_lo, xy_hi]`` (a fixed arm: a one-point box, radius 0)."""

    xy_lo: np.ndarray
    xy_hi: np.ndarray
    z: float
    radius: float
    length: float

    def min_distance(self, point: np.ndarray) -> float:
        """A lower bound of the distance from ``point`` to every reachable apex (0 when it may be reachable)."""
        p = np.asarray(point, dtype=np.float64)
        horizontal = float(np.linalg.norm(np.clip(p[:2], self.xy_lo, self.xy_hi) - p[:2]))
        horizontal = max(0.0, horizontal - self.radius)
        pivot = float(np.hypot(horizontal, p[2] - self.z))
        return max(0.0, pivot - self.length)


def apex_reach(robot) -> ApexReach | None:
    """The reach bound of ``robot``'s beam apex (see the module docstring); None when the chain has a prismatic
    arm joint or a joint before the first arm joint that moves (no bound is computed then)."""
    jtype, qidx, origin = robot.chain_type, robot.chain_qidx, robot.chain_origin
    n_base = robot.n_base
    arm = [j for j in range(len(jtype)) if qidx[j] >= n_base]
    if not arm or any(jtype[j] == PRISMATIC for j in arm):
        return None
    first = arm[0]
    pivot = np.eye(4)
    for j in range(n_base, first + 1):  # after the base joints: fixed frames up to the first arm joint's origin
        if j != first and qidx[j] >= 0:
            return None
        pivot = pivot @ origin[j]
    length = float(sum(np.linalg.norm(origin[j][:3, 3]) for j in range(first + 1, len(jtype))))
    if robot.is_mobile:
        lo, hi = np.asarray(robot.lower[:2], dtype=np.float64), np.asarray(robot.upper[:2], dtype=np.float64)
        return ApexReach(lo, hi, float(pivot[2, 3]), float(np.hypot(pivot[0, 3], pivot[1, 3])), length)
    xy = pivot[:2, 3].astype(np.float64)
    return ApexReach(xy, xy, float(pivot[2, 3]), 0.0, length)


def free_fraction(target: Sphere, solids) -> float:
    """Share of the dense ball sample outside every solid obstacle (``solids.contains``)."""
    points = target.center + target.radius * exact_samples(EXACT_POINTS)
    return 1.0 - float(np.count_nonzero(solids.contains(points))) / EXACT_POINTS


def check_feasible(robot, target: Sphere, alpha: float, threshold: float, fov: FieldOfView, solids,
                   free_slack: float = 0.005) -> Infeasible | None:
    """The first necessary condition ``target`` fails (None: both hold). ``threshold``: the share a goal must
    light (``GoalTest.threshold``)."""
    free = free_fraction(target, solids)
    if free + free_slack < threshold:
        return Infeasible(Status.TARGET_NOT_VISIBLE,
                          f"only {free:.2f} of the target lies outside obstacles: no view can see alpha = {alpha:g} "
                          f"of it (views are accepted at {threshold:.2f} of the target)")
    reach = apex_reach(robot)
    if reach is not None:
        gap = reach.min_distance(target.center) - target.radius
        if gap > fov.range:
            return Infeasible(Status.TARGET_OUT_OF_REACH,
                              f"the target's nearest point is at least {gap:.2f} m from every beam apex the robot can reach (arm "
                              f"reach {reach.length:.2f} m from its first joint); the beam's range is "
                              f"{fov.range:g} m")
    return None
