"""FOV-RRT (Algorithm 5 of the paper).

An RRT from the start with the usual Voronoi bias (uniform samples, nearest node, bounded extension). After every
extension that adds c', the beam apex p = FK(c') is computed and rays are shot from p to the target's sample points;
when at least ``n_visibility`` of them are clear ("is close"), VisIK turns c' into a nearby state t that verifiably
sees the target, and the tree is extended directly to t. Success when that edge is free.

Extensions beyond the paper, each an option (``FOVRRTOptions``; the RRT baseline declares its own):

* ``glance``: the oracle also tries a few *glance points* that the arm of c' can reach without moving the base
  (above the arm's mount, and leaning towards the target), because a flashlight held low behind a container wall
  has no line of sight although the same base pose could look over it. VisIK then starts its look-at line there.
  None: the paper's oracle at FK(c') alone.
* ``greedy``: RRT-Connect's CONNECT extension (``rrt_loop``) instead of one bounded step per sample.
* ``start_arm_share``: a mobile robot samples this share of its states with the arm at the start's arm joints
  (base motions in the 3-D slice of the start's arm pose). 0: plain uniform sampling.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.planning.algorithms.vis_ik import VisIKOptions, vis_ik
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.rrt_loop import grow_until_goal
from vistamp_ros.planning.tree import SearchTree


@dataclass(frozen=True)
class GlancePoints:
    # Heights above the arm mount and horizontal leans towards the target of the extra glance points (m).
    heights: tuple = (0.45, 0.85)
    leans: tuple = (0.35, 0.65)


@dataclass(frozen=True)
class FOVRRTOptions:
    # Bounded extension in the robot's weighted C-space metric (the authors used 3.0 in theirs).
    max_extension: float = 1.5
    # "is close": share of the 100 target points with a clear, in-range line of sight from the apex. The authors
    # used the same 0.75 as the goal test.
    n_visibility: float = 0.75
    vis_ik: VisIKOptions = VisIKOptions()
    glance: GlancePoints | None = field(default_factory=GlancePoints)
    greedy: bool = True
    start_arm_share: float = 0.25


def plan_fov_rrt(query: Query, options: FOVRRTOptions = FOVRRTOptions()) -> SearchOutcome:
    vis_ik_calls = 0

    def on_new_node(tree: SearchTree, i: int) -> int | None:
        nonlocal vis_ik_calls
        c = tree.node(i)
        if i == 0 and query.sees(c):
            return 0
        eye = first_glance(query, c, options)  # p <- FK(c'); is_close(p, P_S)
        if eye is None:
            return None
        vis_ik_calls += 1
        t = vis_ik(query, c, options.vis_ik, eye=eye)  # t <- VisIK(c', P_S)
        if t is None or not query.edge_valid(c, t):  # extend(c', t)
            return None
        return tree.add(t, i)

    t0 = time.perf_counter()
    tree, goal, timed_out = grow_until_goal(query, start_arm_sampler(query, options.start_arm_share),
                                            options.max_extension, on_new_node, options.greedy)
    stats = {"tree_nodes": tree.size, "vis_ik_calls": vis_ik_calls, "time_search": time.perf_counter() - t0}
    if goal is None:
        return SearchOutcome.timed_out(
            f"FOV-RRT found no state that sees the target in time ({tree.size} tree nodes, "
            f"{vis_ik_calls} VisIK calls)", **stats)
    return SearchOutcome.found(tree.path_to(goal), **stats)


def start_arm_sampler(query: Query, share: float):
    """``sample(n)`` of the RRTs: uniform, with a share of a mobile robot's states at the start's arm joints."""
    world, rng = query.world, query.rng
    arm = np.array(query.start[world.robot.n_base:], dtype=np.float64) if world.robot.n_base else None
    return lambda n: world.sample(rng, n, arm, share)


def glance_points(query: Query, q: np.ndarray, options: GlancePoints | None) -> np.ndarray:
    """The beam apex FK(q), then (with ``options``) points above the arm mount and leaning towards the target
    (reachable by the arm)."""
    world, target = query.world, query.target
    apex, mount = world.apex_and_mount(q)
    points = [apex]
    if options is None:
        return np.asarray(points)
    towards = target.center[:2] - mount[:2]
    norm = float(np.linalg.norm(towards))
    if norm > world.fov.range + 1.0:  # nothing the arm can reach from this base is within beam range
        return np.asarray(points)
    direction = np.zeros(3)
    if norm > 1e-9:
        direction[:2] = towards / norm
    for h in options.heights:
        up = mount + np.array([0.0, 0.0, h])
        points.append(up)
        points += [up + lean * direction for lean in options.leans if lean < norm]
    points = np.asarray(points)
    # The arm gets there only if nothing stands between its mount and the point (e.g. not inside a container).
    reachable = world.occluder.segments_clear_from(mount, points[1:])
    return np.concatenate([points[:1], points[1:][reachable]])


def first_glance(query: Query, q: np.ndarray, options: FOVRRTOptions):
    """The first glance point whose line of sight to the target passes the "is close" share, or None."""
    points = glance_points(query, q, options.glance)
    k = query.goal.first_with_line_of_sight(points, options.n_visibility)
    return points[k] if k >= 0 else None
