"""VisIK, the visibility inverse-kinematics solver of the paper (Sec. IV-A-2).

Input: a seed state g whose beam apex p = FK(g) has a clear line of sight to part of the target ball P_S = (c, r).
Every point x on the line through p and c, on the target's side of p, looks at c along the same line, so it keeps
p's line of sight. The cone of half-angle theta contains the ball exactly when |x - c| >= r / sin(theta) (the ball
is tangent to the cone; the authors' code used r / tan(theta), which is too close) and, for a beam of range h,
|x - c| + r <= h. So the candidate apex positions are

    x(t) = c - t v,   v = (c - p) / |c - p|,   t in [r / sin(theta), h - r],

clipped to the reachable volume of the apex. The segment is discretised (20 steps in the authors' code), each
point is lifted to flashlight poses looking at c (the roll about the beam is free, so several rolls are tried),
IK gives joint solutions, and these are tried in order of C-space distance to the seed; the first one that is
collision free and *verifiably* sees the target (exact predicate) is returned. All solutions of one position place
the same cone, so once one of them fails the visibility test the position's others are skipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.query import Query
from vistamp_ros.robot.ik import ik_flashlight


@dataclass(frozen=True)
class VisIKOptions:
    n_steps: int = 20  # discretisation of the look-at segment (authors' code: 20)
    n_roll: int = 6  # rolls about the beam axis per apex position
    n_base_samples: int = 12  # mobile base placements per apex position
    batch: int = 64  # candidates checked per batch, nearest first
    max_candidates: int = 1024


def look_at_segment(apex: np.ndarray, target: Sphere, half_angle: float, beam_range: float) -> tuple[float, float]:
    """[t_near, t_far] of distances from the target centre for apex positions that can contain the ball."""
    t_near = target.radius / np.sin(half_angle)
    t_far = beam_range - target.radius
    return t_near, t_far


def vis_ik(query: Query, seed_q: np.ndarray, options: VisIKOptions = VisIKOptions(),
           eye: np.ndarray | None = None) -> np.ndarray | None:
    """A collision-free state near ``seed_q`` whose beam sees at least alpha of the query's target, or None
    (also when the query's deadline passes).

    ``eye`` is the point with a line of sight to the target that defines the look-at line; by default the seed's
    beam apex FK(g), as in the paper.
    """
    world, target = query.world, query.target
    apex = world.beam(seed_q).apex if eye is None else np.asarray(eye, dtype=np.float64)
    to_target = target.center - apex
    dist = float(np.linalg.norm(to_target))
    if dist < 1e-9:
        return None
    v = to_target / dist
    t_near, t_far = look_at_segment(apex, target, world.fov.half_angle, world.fov.range)
    if t_near > t_far:
        return None
    ts = np.linspace(t_near, t_far, options.n_steps)
    positions = target.center - ts[:, None] * v
    positions = positions[world.reach.contains(positions)]
    if len(positions) == 0:
        return None
    solutions, source = [], []
    for i, position in enumerate(positions):
        if query.expired():
            return None
        query.counters.ik_calls += 1
        sols = ik_flashlight(world.robot, position, v, query.rng, n_base_samples=options.n_base_samples,
                             n_roll=options.n_roll, variants="one", arm_limits=query.arm_window)
        if len(sols):
            solutions.append(sols)
            source.append(np.full(len(sols), i))
    if not solutions:
        return None
    candidates, source = np.concatenate(solutions), np.concatenate(source)
    order = np.argsort(world.distance(candidates, seed_q[None, :]), kind="stable")[: options.max_candidates]
    candidates, source = candidates[order], source[order]
    # Every solution of one position places the same cone (apex there, axis v), so a position whose beam failed
    # the visibility test is not tested again through its other solutions.
    blind = np.zeros(len(positions), dtype=bool)
    for start in range(0, len(candidates), options.batch):
        if start and query.expired():
            return None
        chunk, chunk_source = candidates[start:start + options.batch], source[start:start + options.batch]
        valid = query.valid_many(chunk)
        for q, i in zip(chunk[valid], chunk_source[valid]):
            if blind[i]:
                continue
            if query.sees(q):
                return q
            blind[i] = True
    return None
