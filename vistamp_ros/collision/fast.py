"""Fast, conservative collision tier: the robot's sphere cover vs the scene, in numba (see ``kernels.py``).

A state is valid iff every robot ball (radius + ``margin``)

* lies inside the workspace box ``[scene.workspace_lo, scene.workspace_hi]`` -- except that balls of
  *base-fixed* links (links whose pose does not depend on the arm joints: the mobile base box and the UR
  base_link, or the mounted base of the fixed arm) are not checked against the lower z bound: the base stands
  on the floor z = workspace_lo[2] and its cover necessarily pokes below it, and no motion can change its
  height.  Every other link going below the floor is a collision;
* touches no scene box (solid), sphere (solid) or mesh triangle (surface);
* touches no ball of the other link of each pair in ``robot.self_collision_pairs``.

Conservativeness: the cover contains each link's real mesh (robot/collision_model.py guarantees and tests it)
and the primitive tests are exact, so any contact of the real meshes with an obstacle / bound / listed link is
a contact of the covering balls: the fast tier never reports free where the exact tier (exact.py) reports a
collision.  Radii are grown by 1e-9 m so that rounding differences against coal cannot break that.

Joint limits are not checked (sample within ``robot.lower/upper``; the straight edge between two such states
stays inside them).
"""

from __future__ import annotations

import numpy as np

from vistamp_ros.collision import kernels
from vistamp_ros.collision.common import base_fixed_links, bisection_order, check_state_array, edge_steps, interpolate

_EPS_RADIUS = 1e-9


def _default_fk():
    from vistamp_ros.robot.kinematics import link_poses_batch

    return link_poses_batch


def _bounding_ball(balls: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, float]:
    """A ball (centre, radius) containing the balls (K,4) and points (M,3): centred on their joint AABB."""
    if not len(balls) and not len(points):
        return np.zeros(3), 0.0
    lo = np.concatenate([balls[:, :3] - balls[:, 3:], points]).min(0)
    hi = np.concatenate([balls[:, :3] + balls[:, 3:], points]).max(0)
    c = 0.5 * (lo + hi)
    r = max(np.max(np.linalg.norm(balls[:, :3] - c, axis=1) + balls[:, 3], initial=0.0),
            np.max(np.linalg.norm(points - c, axis=1), initial=0.0))
    return c, float(r)


class FastChecker:
    """Conservative numba checker; see the module docstring for what "valid" means.

    ``fk(robot, Q (N,dof)) -> (N,L,4,4)`` defaults to ``robot.kinematics.link_poses_batch``.
    Links listed in ``robot.link_boxes`` (exact boxes, e.g. the mobile base) are tested as oriented boxes instead
    of their ball cover when ``use_link_boxes`` (tighter: a ball cover must overshoot a box's faces).
    ``cell_size`` of the broadphase grid defaults to twice the median ball radius, clipped to [0.05, 0.5] m.
    Batches of at least ``parallel_threshold`` states / edges run on all cores.
    """

    def __init__(self, robot, scene, margin: float = 0.0, cell_size: float | None = None, fk=None,
                 parallel_threshold: int = 256, use_link_boxes: bool = True):
        if not (margin >= 0.0 and np.isfinite(margin)):
            raise ValueError(f"FastChecker: margin must be >= 0, got {margin}")
        self.robot = robot
        self.scene = scene
        self.margin = float(margin)
        self._fk = fk if fk is not None else _default_fk()
        self.parallel_threshold = int(parallel_threshold)
        self.n_state_checks = 0

        link = np.asarray(robot.spheres_link, dtype=np.int64)
        local = np.asarray(robot.spheres_local, dtype=np.float64).reshape(-1, 3)
        radius = np.asarray(robot.spheres_radius, dtype=np.float64)
        if not (len(link) == len(local) == len(radius)) or len(link) == 0:
            raise ValueError(f"FastChecker: robot {robot.name!r} has an empty or inconsistent sphere cover")
        n_links = np.asarray(self._fk(robot, np.clip(np.zeros((1, robot.dof)), robot.lower, robot.upper))).shape[1]
        if link.min() < 0 or link.max() >= n_links:
            raise ValueError(f"FastChecker: spheres_link refers to links outside 0..{n_links - 1}")
        link_boxes = dict(getattr(robot, "link_boxes", {}) or {}) if use_link_boxes else {}
        self.base_fixed = base_fixed_links(robot, self._fk)
        pad = self.margin + _EPS_RADIUS

        keep = ~np.isin(link, list(link_boxes))
        order = np.argsort(link[keep], kind="stable")
        sl = link[keep][order]
        self._sph = np.ascontiguousarray(np.c_[local[keep][order], radius[keep][order] + pad])
        self._floor = np.ascontiguousarray(~self.base_fixed[sl])
        self._link_start = np.searchsorted(sl, np.arange(n_links + 1)).astype(np.int64)
        bl = np.array(sorted(link_boxes), dtype=np.int64)
        self._rbox_c = np.array([link_boxes[k][0] for k in bl], dtype=np.float64).reshape(-1, 3)
        self._rbox_h = np.array([link_boxes[k][1] for k in bl], dtype=np.float64).reshape(-1, 3) + pad
        self._rbox_floor = np.ascontiguousarray(~self.base_fixed[bl]) if len(bl) else np.zeros(0, dtype=np.bool_)
        self._box_start = np.searchsorted(bl, np.arange(n_links + 1)).astype(np.int64)

        self._link_bc = np.zeros((n_links, 3))
        self._link_br = np.zeros(n_links)
        for lk in range(n_links):
            balls = self._sph[self._link_start[lk]:self._link_start[lk + 1]]
            corners = [c + h * (2 * np.array(sg) - 1) for c, h in zip(self._rbox_c[bl == lk], self._rbox_h[bl == lk])
                       for sg in np.ndindex(2, 2, 2)]
            self._link_bc[lk], self._link_br[lk] = _bounding_ball(balls, np.array(corners).reshape(-1, 3))
        pairs = np.asarray(getattr(robot, "self_collision_pairs", np.zeros((0, 2))), dtype=np.int64).reshape(-1, 2)
        if len(pairs) and (pairs.min() < 0 or pairs.max() >= n_links):
            raise ValueError("FastChecker: self_collision_pairs refer to unknown links")
        self._pairs = np.ascontiguousarray(pairs)

        self._ws_lo = np.asarray(scene.workspace_lo, dtype=np.float64).reshape(3).copy()
        self._ws_hi = np.asarray(scene.workspace_hi, dtype=np.float64).reshape(3).copy()
        if cell_size is None:
            cell_size = float(np.clip(2.0 * np.median(radius), 0.05, 0.5))
        self.grid = kernels.SceneGrid(scene.boxes, scene.spheres, scene.all_triangles(),
                                      self._ws_lo, self._ws_hi, cell_size)
        self._robot_args = (self._sph, self._floor, self._link_start, self._rbox_c, self._rbox_h, self._rbox_floor,
                            self._box_start, self._link_bc, self._link_br, self._pairs, self._ws_lo, self._ws_hi)
        self._seg1 = np.array([0, 1], dtype=np.int64)
        self._out1 = np.zeros(1, dtype=np.bool_)

    @property
    def n_checks(self) -> int:
        """Alias of ``n_state_checks`` (the architecture's name)."""
        return self.n_state_checks

    # -- core --------------------------------------------------------------------------------------------
    def _run(self, Q: np.ndarray, seg_start: np.ndarray, out: np.ndarray) -> np.ndarray:
        poses = np.ascontiguousarray(self._fk(self.robot, Q), dtype=np.float64)
        kern = kernels.check_segments_parallel if len(out) >= self.parallel_threshold else kernels.check_segments
        self.n_state_checks += int(kern(poses, seg_start, *self._robot_args, *self.grid.args(), out))
        return out

    def state_valid(self, q) -> bool:
        Q = check_state_array(self.robot, q, "q")
        if len(Q) != 1:
            raise ValueError(f"q: expected one state of shape ({self.robot.dof},), got {np.shape(q)}")
        return bool(self._run(Q, self._seg1, self._out1)[0])

    def states_valid(self, Q) -> np.ndarray:
        Q = check_state_array(self.robot, Q)
        out = np.zeros(len(Q), dtype=np.bool_)
        if len(Q):
            self._run(Q, np.arange(len(Q) + 1, dtype=np.int64), out)
        return out

    def edge_states(self, q0, q1, max_step: float = 0.01) -> np.ndarray:
        """The states ``edge_valid`` checks, in its (bisection) order."""
        q0 = check_state_array(self.robot, q0, "q0")[0]
        q1 = check_state_array(self.robot, q1, "q1")[0]
        n = int(edge_steps(self.robot, q0[None], q1[None], max_step)[0])
        return interpolate(q0, q1, bisection_order(n), n)

    def edge_valid(self, q0, q1, max_step: float = 0.01) -> bool:
        """Straight joint-space edge, states at the ``common.edge_steps`` spacing, end state first, then
        start, then midpoints in van der Corput order; early exit on the first invalid state."""
        Q = self.edge_states(q0, q1, max_step)
        out = np.zeros(1, dtype=np.bool_)
        return bool(self._run(Q, np.array([0, len(Q)], dtype=np.int64), out)[0])

    def edges_valid(self, Q0, Q1, max_step: float = 0.01) -> np.ndarray:
        """(E,) ``edge_valid`` of each edge (one FK batch and one kernel call for all of them)."""
        Q0 = check_state_array(self.robot, Q0, "Q0")
        Q1 = check_state_array(self.robot, Q1, "Q1")
        if Q0.shape != Q1.shape:
            raise ValueError(f"edges_valid: Q0 {Q0.shape} and Q1 {Q1.shape} differ")
        out = np.zeros(len(Q0), dtype=np.bool_)
        if not len(Q0):
            return out
        steps = edge_steps(self.robot, Q0, Q1, max_step)
        Q = np.concatenate([interpolate(a, b, bisection_order(n), n) for a, b, n in zip(Q0, Q1, steps)])
        seg = np.concatenate([[0], np.cumsum(steps + 1)]).astype(np.int64)
        return self._run(Q, seg, out)
