"""Independent verification of a plan before it leaves the planner.

Nothing here shares code with the planners' fast tier: collisions are checked by the exact mesh checker (coal) at a
fine resolution on every intermediate state, and the goal's visible fraction is recomputed by a plain numpy
implementation of the segment-vs-primitive tests (slab test for boxes, quadratic for spheres, Moller-Trumbore for
triangles) on a dense fixed sample of the ball, not by the numba occluder the planners use.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.robot.kinematics import flashlight_ray
from vistamp_ros.robot.model import RobotModel
from vistamp_ros.scene.model import Scene

VERIFY_POINTS = 2048
SEGMENT_PIECES = 8  # pieces of the apex-to-centre axis whose grown boxes cull the obstacles (see below)
# Segments end a hair before the target point so a target resting on a board is not occluded by that board.
END_EPSILON = 1e-9


@dataclass(frozen=True)
class Verdict:
    ok: bool
    message: str
    visible_fraction: float
    failed_segment: int = -1  # index k of the first segment k -> k+1 that collides (-1: none / another failure)
    goal_unseen: bool = False  # the path is valid but its goal sees less than alpha of the target


# The verifier's fixed point set is its own (not the planners' dense sample): one seed, the same points always.
VERIFY_SEED = 0x5EED


@lru_cache(maxsize=4)
def verification_samples(n: int = VERIFY_POINTS) -> np.ndarray:
    """A fixed set of n points uniform in the unit ball (seeded, so every verification uses the same points; drawn
    once per n and returned read-only: drawing them took ~0.5 ms of every verification)."""
    rng = np.random.default_rng(VERIFY_SEED)
    out = np.empty((0, 3))
    while len(out) < n:
        cand = rng.uniform(-1.0, 1.0, size=(2 * n, 3))
        out = np.concatenate([out, cand[np.einsum("ij,ij->i", cand, cand) <= 1.0]])
    out = out[:n].copy()
    out.setflags(write=False)
    return out


def _blocked_by_boxes(start: np.ndarray, ends: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    if len(boxes) == 0:
        return np.zeros(len(ends), dtype=bool)
    d = ends - start  # (N,3)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (boxes[None, :, 0, :] - start) * inv[:, None, :]  # (N,B,3)
        t2 = (boxes[None, :, 1, :] - start) * inv[:, None, :]
    tmin = np.where(np.isnan(t1), -np.inf, np.minimum(t1, t2))
    tmax = np.where(np.isnan(t2), np.inf, np.maximum(t1, t2))
    # A zero direction component: inside the slab (any t) or outside (never).
    zero = d[:, None, :] == 0.0
    inside_slab = (start >= boxes[None, :, 0, :]) & (start <= boxes[None, :, 1, :])
    tmin = np.where(zero, np.where(inside_slab, -np.inf, np.inf), tmin)
    tmax = np.where(zero, np.where(inside_slab, np.inf, -np.inf), tmax)
    enter = tmin.max(axis=2)
    leave = tmax.min(axis=2)
    hit = (enter <= leave) & (leave >= 0.0) & (enter <= 1.0 - END_EPSILON)
    return hit.any(axis=1)


def _blocked_by_spheres(start: np.ndarray, ends: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    if len(spheres) == 0:
        return np.zeros(len(ends), dtype=bool)
    d = ends - start
    f = start - spheres[:, :3]  # (S,3)
    a = np.einsum("ij,ij->i", d, d)[:, None]
    b = 2.0 * d @ f.T
    c = (np.einsum("ij,ij->i", f, f) - spheres[:, 3] ** 2)[None, :]
    disc = b * b - 4 * a * c
    sq = np.sqrt(np.maximum(disc, 0.0))
    t_lo = (-b - sq) / (2 * a)
    t_hi = (-b + sq) / (2 * a)
    hit = (disc >= 0) & (t_hi >= 0.0) & (t_lo <= 1.0 - END_EPSILON)
    return hit.any(axis=1)


def _blocked_by_triangles(start: np.ndarray, ends: np.ndarray, tris: np.ndarray) -> np.ndarray:
    if len(tris) == 0:
        return np.zeros(len(ends), dtype=bool)
    blocked = np.zeros(len(ends), dtype=bool)
    d = ends - start
    for lo in range(0, len(tris), 512):
        tri = tris[lo:lo + 512]
        e1 = tri[:, 1] - tri[:, 0]
        e2 = tri[:, 2] - tri[:, 0]
        p = np.cross(d[:, None, :], e2[None, :, :])  # (N,T,3)
        det = np.einsum("ntk,tk->nt", p, e1)
        ok = np.abs(det) > 1e-15
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = start - tri[:, 0]  # (T,3)
        u = np.einsum("ntk,tk->nt", p, s) * inv
        qv = np.cross(s, e1)  # (T,3)
        v = np.einsum("nk,tk->nt", d, qv) * inv
        t = np.einsum("tk,tk->t", e2, qv)[None, :] * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1.0 - END_EPSILON)
        blocked |= hit.any(axis=1)
    return blocked


def reference_visible_fraction(apex: np.ndarray, axis: np.ndarray, fov: FieldOfView, target: Sphere,
                               scene: Scene, unit_points: np.ndarray | None = None) -> float:
    """Share of the dense ball sample inside the beam (cone within range) with a clear segment from the apex."""
    unit_points = verification_samples() if unit_points is None else unit_points
    points = target.center + target.radius * unit_points
    d = points - apex
    dist = np.linalg.norm(d, axis=1)
    in_cone = (dist <= fov.range) & (d @ axis >= np.cos(fov.half_angle) * dist)
    candidates = points[in_cone]
    if len(candidates) == 0:
        return 0.0
    # A segment from the apex a to a point p of B(c, r) stays within t r of the axis point a + t (c - a) (the two
    # points differ by t (p - c)). So the segments' part with t in [t0, t1] lies in the box around a + t0 (c - a),
    # a + t1 (c - a), grown by t1 r: only obstacles whose AABB meets one of these boxes can block a segment.
    t = np.linspace(0.0, 1.0, SEGMENT_PIECES + 1)
    axis_pts = apex + t[:, None] * (target.center - apex)
    grow = (t[1:] * target.radius)[:, None]
    piece_lo = np.minimum(axis_pts[:-1], axis_pts[1:]) - grow
    piece_hi = np.maximum(axis_pts[:-1], axis_pts[1:]) + grow

    def near(obj_lo, obj_hi):
        return np.any(np.all((obj_lo[:, None] <= piece_hi) & (obj_hi[:, None] >= piece_lo), axis=2), axis=1)

    boxes = np.asarray(scene.boxes, dtype=np.float64).reshape(-1, 2, 3)
    boxes = boxes[near(boxes[:, 0], boxes[:, 1])]
    spheres = np.asarray(scene.spheres, dtype=np.float64).reshape(-1, 4)
    spheres = spheres[near(spheres[:, :3] - spheres[:, 3:], spheres[:, :3] + spheres[:, 3:])]
    tris = np.asarray(scene.all_triangles(), dtype=np.float64).reshape(-1, 3, 3)
    tris = tris[near(tris.min(axis=1), tris.max(axis=1))]
    blocked = _blocked_by_boxes(apex, candidates, boxes)
    blocked |= _blocked_by_spheres(apex, candidates, spheres)
    blocked |= _blocked_by_triangles(apex, candidates, tris)
    return float(np.count_nonzero(~blocked)) / len(points)


def verify_plan(robot: RobotModel, scene: Scene, exact_checker, path: np.ndarray, target: Sphere, alpha: float,
                fov: FieldOfView, resolution: float = 0.005) -> Verdict:
    """Check joint limits, every intermediate state on the meshes (``exact_checker``, the world's), and the goal's
    visibility ray-cast against ``scene`` (the world's scene, less the target's own objects); say what failed."""
    path = np.asarray(path, dtype=np.float64)
    if path.ndim != 2 or len(path) == 0 or path.shape[1] != robot.dof:
        return Verdict(False, f"plan has shape {path.shape}, expected (K>=1, {robot.dof})", 0.0)
    if not np.all(np.isfinite(path)):
        return Verdict(False, "plan contains non-finite joint values", 0.0)
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    outside = (path < lower - 1e-9) | (path > upper + 1e-9)
    if outside.any():
        k, j = np.argwhere(outside)[0]
        return Verdict(False, f"waypoint {k} puts joint {robot.joint_names[j]} at {path[k, j]:.4f}, outside "
                              f"[{lower[j]:.4f}, {upper[j]:.4f}]", 0.0)
    # The segment check covers every grid state, both ends of the path included; only when it fails are the end
    # states checked on their own, to say which part collides.
    k = exact_checker.first_invalid_segment(path, resolution) if len(path) > 1 else -1
    if (k >= 0 or len(path) == 1) and not exact_checker.state_valid(path[0]):
        return Verdict(False, "the start state collides on the exact meshes", 0.0)
    if k >= 0 and not exact_checker.state_valid(path[-1]):
        return Verdict(False, "the goal state collides on the exact meshes", 0.0)
    if k >= 0:
        return Verdict(False, f"segment {k}->{k + 1} collides on the exact meshes", 0.0, k)
    apex, axis = flashlight_ray(robot, path[-1])
    fraction = reference_visible_fraction(apex, axis, fov, target, scene)
    if fraction < alpha:
        return Verdict(False, f"the goal sees {fraction:.3f} of the target, less than alpha = {alpha:.3f}", fraction,
                       goal_unseen=True)
    return Verdict(True, "verified: limits, exact-mesh collisions and goal visibility", fraction)
