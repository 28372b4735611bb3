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
3. **Standoff** (``TARGET_OUT_OF_REACH``). A narrow beam holds alpha of a ball only from afar: from an apex at
   distance d, the share of the ball inside a cone is largest when the cone is aimed at the centre (on every
   sphere about the apex the ball and the cone cut two caps, and the overlap of two caps of fixed sizes is largest
   when they are centred on each other), and that share grows with d. So no beam lights ``threshold`` of the ball
   from closer than ``d_lo`` of `visibility.fov.aimed_distance_bounds` (computed on the verifier's sample, 0.01
   below the threshold because the discrete sample is not exactly rotation-invariant). When even the farthest
   apex of the reach bound above is closer than ``d_lo``, the request is impossible (a 10 deg beam needs ~9 r for 0.77:
   a ball of r = 0.15 m from 1.35 m, beyond a UR3e's reach round a target near its base).

Not done here (it would be a heuristic): "no VI-tree region sees alpha of it" (the tree's visibility is sampled).
Nor occlusion by the arm's own surroundings: a target that every reachable, collision-free apex sees only partly
(ur5_cell, seed 7373, trial 3: the best beam found lit 0.72 of 0.77) is not refused; the search runs to its
limit and its message gives the best fraction found.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.robot.kinematics import PRISMATIC
from vistamp_ros.planning.status import Status
from vistamp_ros.visibility.fov import aimed_distance_bounds, exact_samples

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

    def max_distance(self, point: np.ndarray) -> float:
        """An upper bound of the distance from ``point`` to every reachable apex."""
        p = np.asarray(point, dtype=np.float64)
        corners = np.array([[x, y] for x in (self.xy_lo[0], self.xy_hi[0]) for y in (self.xy_lo[1], self.xy_hi[1])])
        horizontal = float(np.max(np.linalg.norm(corners - p[:2], axis=1))) + self.radius
        return float(np.hypot(horizontal, p[2] - self.z)) + self.length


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
        d_lo, _ = aimed_distance_bounds(target.radius, fov, threshold)
        far = reach.max_distance(target.center)
        if far < d_lo:
            return Infeasible(Status.TARGET_OUT_OF_REACH,
                              f"every beam apex the robot can reach is within {far:.2f} m of the target's centre, "
                              f"and a {np.degrees(2 * fov.half_angle):g} deg beam lights {threshold:.2f} of a ball of radius "
                              f"{target.radius:.3f} m only from {d_lo:.2f} m or farther")
    return None
