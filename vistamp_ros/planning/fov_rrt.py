"""FOV-RRT (Algorithm 5 of the paper).

An RRT from the start with the usual Voronoi bias (uniform samples, nearest node, bounded extension). After every
extension that adds c', the beam apex p = FK(c') is computed and rays are shot from p to the target's sample points;
when at least ``n_visibility`` of them are clear ("is close"), VisIK turns c' into a nearby state t that verifiably
sees the target, and the tree is extended directly to t. Success when that edge is free.

Beyond the paper: the oracle also tries a few *glance points* that the arm of c' can reach without moving the base
(above the arm's mount, and leaning towards the target), because a flashlight held low behind a container wall
has no line of sight although the same base pose could look over it. VisIK then starts its look-at line there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.rrt_loop import grow_until_goal
from vistamp_ros.planning.tree import SearchTree
from vistamp_ros.planning.vis_ik import VisIKOptions, vis_ik


@dataclass(frozen=True)
class FOVRRTOptions:
    # Bounded extension in the robot's weighted C-space metric (the authors used 3.0 in theirs).
    max_extension: float = 1.5
    # "is close": share of the 100 target points with a clear, in-range line of sight from the apex. The authors
    # used the same 0.75 as the goal test.
    n_visibility: float = 0.75
    # Heights above the arm mount and horizontal leans towards the target of the extra glance points (m).
    glance_heights: tuple = (0.45, 0.85)
    glance_leans: tuple = (0.35, 0.65)
    vis_ik: VisIKOptions = VisIKOptions()


def plan_fov_rrt(ctx: PlanningContext, start: np.ndarray, target: Sphere, alpha: float,
                 rng: np.random.Generator, deadline: float, options: FOVRRTOptions = FOVRRTOptions()
                 ) -> SearchOutcome:
    vis_ik_calls = 0

    def on_new_node(tree: SearchTree, i: int) -> int | None:
        nonlocal vis_ik_calls
        c = tree.node(i)
        if i == 0 and ctx.sees(c, target, alpha):
            return 0
        eye = first_glance(ctx, c, target, options)
        if eye is None:
            return None
        vis_ik_calls += 1
        t = vis_ik(ctx, c, target, alpha, rng, options.vis_ik, eye=eye)
        if t is None or not ctx.edge_valid(c, t):
            return None
        return tree.add(t, i)

    t0 = time.perf_counter()
    tree, goal, timed_out = grow_until_goal(ctx, start, rng, deadline, options.max_extension, on_new_node)
    stats = {"tree_nodes": tree.size, "vis_ik_calls": vis_ik_calls, "time_search": time.perf_counter() - t0}
    if goal is None:
        return SearchOutcome.timed_out(
            f"FOV-RRT found no state that sees the target in time ({tree.size} tree nodes, "
            f"{vis_ik_calls} VisIK calls)", **stats)
    return SearchOutcome.found(tree.path_to(goal), **stats)


def glance_points(ctx: PlanningContext, q: np.ndarray, target: Sphere, options: FOVRRTOptions) -> np.ndarray:
    """The beam apex FK(q), then points above the arm mount and leaning towards the target (reachable by the arm)."""
    apex, mount = ctx.apex_and_mount(q)
    points = [apex]
    towards = target.center[:2] - mount[:2]
    norm = float(np.linalg.norm(towards))
    if norm > ctx.fov.range + 1.0:  # nothing the arm can reach from this base is within beam range
        return np.asarray(points)
    direction = np.zeros(3)
    if norm > 1e-9:
        direction[:2] = towards / norm
    for h in options.glance_heights:
        up = mount + np.array([0.0, 0.0, h])
        points.append(up)
        points += [up + lean * direction for lean in options.glance_leans if lean < norm]
    points = np.asarray(points)
    # The arm gets there only if nothing stands between its mount and the point (e.g. not inside a container).
    reachable = ctx.occluder.segments_clear_from(mount, points[1:])
    return np.concatenate([points[:1], points[1:][reachable]])


def first_glance(ctx: PlanningContext, q: np.ndarray, target: Sphere, options: FOVRRTOptions):
    """The first glance point whose line of sight to the target passes the "is close" share, or None."""
    points = glance_points(ctx, q, target, options)
    k = ctx.first_with_line_of_sight(points, target, options.n_visibility)
    return points[k] if k >= 0 else None
