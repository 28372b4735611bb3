"""Fast, conservative collision tier: the robot's sphere cover vs the scene, in numba (see ``kernels.py``).

A state is valid iff every robot primitive (cover ball grown by ``margin``; links that are boxes -- the mobile
base -- as oriented boxes grown by ``margin``)

* lies inside the workspace box ``[scene.workspace_lo, scene.workspace_hi]`` -- except that *floor-exempt* links
  (``common.floor_exempt_links``: links whose height profile no joint can change -- the mobile base box and the
  UR base_link, and the shoulder_link that only turns about a vertical axis) are not checked against the lower z
  bound: the base stands on the floor z = workspace_lo[2] and its cover pokes below it; any other link below the
  floor is a collision;
* touches no scene box (solid), sphere (solid) or mesh triangle (surface);
* for each pair in ``robot.self_collision_pairs``: unless the pair's table certifies the joint configuration free
  (``pair_tables.py``, for pairs such as forearm - wrist_2 that sit ~1 cm apart by design), no primitive of one
  link touches one of the other.

Conservativeness: the cover contains each link's real mesh (robot/collision_model.py guarantees and tests it),
the primitive tests are exact and the pair tables only certify cells proven free with coal, so any contact of the
real meshes with an obstacle / bound / listed link is a contact of the covering primitives: the fast tier never
reports free where the exact tier (exact.py) reports a collision.  Sizes are grown by 1e-9 m so that rounding
differences against coal cannot break that.

Joint limits are not checked (sample within ``robot.lower/upper``; the straight edge between two such states
stays inside them).
"""

from __future__ import annotations

import math

import numpy as np

from vistamp_ros.collision import kernels
from vistamp_ros.collision import pair_tables as _tables_mod
from vistamp_ros.collision.common import (bisection_order, check_state_array, edge_steps, edge_steps_one,
                                         floor_exempt_links, interpolate)
from vistamp_ros.collision.robot_pack import pack_robot

_EPS_RADIUS = 1e-9
# Which self pairs get a pair table is decided on random states from this seed: a property of the robot model.
TABLE_PAIR_SEED = 12345


def _default_fk():
    from vistamp_ros.robot.kinematics import link_poses_batch

    return link_poses_batch


class FastChecker:
    """Conservative numba checker; see the module docstring for what "valid" means.

    ``fk(robot, Q (N,dof)) -> (N,L,4,4)`` defaults to ``robot.kinematics.link_poses_batch``.
    ``use_link_boxes``: test ``robot.link_boxes`` links as oriented boxes instead of their ball cover (tighter).
    ``pair_tables``: build certified-free tables (cached on disk) for self pairs moved by at most
    ``table_max_joints`` revolute joints whose covers overlap in more than ``table_min_overlap`` of random states.
    ``self_collision=False`` skips the self pairs (diagnostics only).
    ``cell_size`` of the broadphase grid defaults to 4x the median ball radius, clipped to [0.1, 0.5] m.
    ``parallel_threshold``: batches of at least that many states / edges run on all cores (numba prange); None
    (default) keeps everything on one core -- on a shared 2-core machine the threads only add contention.
    """

    def __init__(self, robot, scene, margin: float = 0.0, cell_size: float | None = None, fk=None,
                 parallel_threshold: int | None = None, use_link_boxes: bool = True, pair_tables: bool = True,
                 table_max_joints: int = 2, table_min_overlap: float = 0.05, self_collision: bool = True):
        if not (margin >= 0.0 and np.isfinite(margin)):
            raise ValueError(f"FastChecker: margin must be >= 0, got {margin}")
        self.robot = robot
        self.scene = scene
        self.margin = float(margin)
        self._fk = fk if fk is not None else _default_fk()
        self._fused = fk is None  # single edges run FK inside the kernel (kernels.check_edge)
        self.parallel_threshold = parallel_threshold
        self.n_state_checks = 0
        self.floor_exempt = floor_exempt_links(robot, self._fk)
        self._robot = pack_robot(robot, self._fk, self.floor_exempt, self.margin + _EPS_RADIUS, use_link_boxes)
        self._pairs = self._robot["pairs"] if self_collision else np.zeros((0, 2), dtype=np.int64)

        self._ws_lo = np.asarray(scene.workspace_lo, dtype=np.float64).reshape(3).copy()
        self._ws_hi = np.asarray(scene.workspace_hi, dtype=np.float64).reshape(3).copy()
        if cell_size is None:
            cell_size = float(np.clip(4.0 * np.median(robot.spheres_radius), 0.1, 0.5))
        self.grid = kernels.SceneGrid(scene.boxes, scene.spheres, scene.all_triangles(),
                                      self._ws_lo, self._ws_hi, cell_size)
        self._tables = self._no_tables()
        self.table_pairs: list[tuple[int, int]] = []
        if pair_tables and len(self._pairs):
            which = self._pairs_needing_tables(table_max_joints, table_min_overlap)
            self._tables = _tables_mod.table_arrays(robot, self._fk, self._pairs, which)
            self.table_pairs = [tuple(int(x) for x in self._pairs[p]) for p in np.flatnonzero(self._tables[0] >= 0)]
        self._argv = self._args()
        self._chain = (robot.chain_type, robot.chain_qidx, robot.chain_origin, robot.chain_axis,
                       np.ascontiguousarray(robot.link_frame, dtype=np.int64)) if self._fused else None
        self._seg1 = np.array([0, 1], dtype=np.int64)
        self._out1 = np.zeros(1, dtype=np.bool_)

    @property
    def n_checks(self) -> int:
        """Alias of ``n_state_checks`` (the architecture's name)."""
        return self.n_state_checks

    # -- core --------------------------------------------------------------------------------------------
    def _no_tables(self, P: int | None = None):
        P = len(self._pairs) if P is None else P
        return (np.full(P, -1, np.int64), np.zeros(P, np.int64), np.ones(P, np.int64), np.zeros((P, 3), np.int64),
                np.zeros(1, np.uint8))

    def _args(self, pairs=None, tables=None, ws=None, grid=None) -> tuple:
        r = self._robot
        pairs = self._pairs if pairs is None else pairs
        ws = (self._ws_lo, self._ws_hi) if ws is None else ws
        return (r["sph"], r["floor"], r["link_start"], r["rbox_c"], r["rbox_h"], r["rbox_floor"], r["box_start"],
                r["link_bc"], r["link_br"], pairs, *(self._tables if tables is None else tables), *ws,
                *(self.grid if grid is None else grid).args())

    def _run(self, Q: np.ndarray, seg_start: np.ndarray, out: np.ndarray, args=None) -> np.ndarray:
        poses = np.ascontiguousarray(self._fk(self.robot, Q), dtype=np.float64)
        par = self.parallel_threshold is not None and len(out) >= self.parallel_threshold
        kern = kernels.check_segments_parallel if par else kernels.check_segments
        self.n_state_checks += int(kern(Q, poses, seg_start, *(self._argv if args is None else args), out))
        return out

    def _pairs_needing_tables(self, max_joints: int, min_overlap: float, n: int = 1000) -> list[int]:
        """Pair indices that qualify for a table and whose primitives overlap in > min_overlap of random states."""
        rng = np.random.default_rng(TABLE_PAIR_SEED)
        Q = rng.uniform(self.robot.lower, self.robot.upper, (n, self.robot.dof))
        empty = kernels.SceneGrid(np.zeros((0, 2, 3)), np.zeros((0, 4)), np.zeros((0, 3, 3)), -np.ones(3), np.ones(3), 1.0)
        big = (np.full(3, -1e9), np.full(3, 1e9))
        seg = np.arange(n + 1, dtype=np.int64)
        out = []
        for p, (a, b) in enumerate(self._pairs):
            js = _tables_mod.pair_joints(self.robot, int(a), int(b))
            if js is None or not 1 <= len(js) <= max_joints:
                continue
            one = np.ascontiguousarray(self._pairs[p:p + 1])
            tabs = self._no_tables(1)
            ok = np.zeros(n, dtype=np.bool_)
            kernels.check_segments(Q, np.ascontiguousarray(self._fk(self.robot, Q)), seg,
                                   *self._args(pairs=one, tables=tabs, ws=big, grid=empty), ok)
            if np.mean(~ok) > min_overlap:
                out.append(p)
        return out

    # -- public ------------------------------------------------------------------------------------------
    def _one_state(self, q, what: str) -> np.ndarray:
        """``q`` as a float64 (dof,) C-contiguous finite array: a plain check for what the planners pass (cheap,
        as it runs per state in the RRT loops), else ``check_state_array``'s full one."""
        if (type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (self.robot.dof,)
                and q.flags.c_contiguous and math.isfinite(q.sum())):
            return q
        Q = check_state_array(self.robot, q, what)
        if len(Q) != 1:
            raise ValueError(f"{what}: expected one state of shape ({self.robot.dof},), got {np.shape(q)}")
        return Q[0]

    def state_valid(self, q) -> bool:
        q = self._one_state(q, "q")
        if self._fused:
            checked = kernels.check_edge(q, q, 0, *self._chain, *self._argv)
            self.n_state_checks += 1
            return checked > 0
        Q = q[None]
        out = self._out1
        self.n_state_checks += int(kernels.check_segments(Q, self._fk(self.robot, Q), self._seg1, *self._argv, out))
        return bool(out[0])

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
        """Straight joint-space edge, states at the ``common.edge_steps`` spacing, end state first, then start,
        then midpoints in van der Corput order; early exit on the first invalid state."""
        if not self._fused:
            Q = self.edge_states(q0, q1, max_step)
            out = np.zeros(1, dtype=np.bool_)
            return bool(self._run(Q, np.array([0, len(Q)], dtype=np.int64), out)[0])
        q0 = self._one_state(q0, "q0")
        q1 = self._one_state(q1, "q1")
        n = edge_steps_one(self.robot, q0, q1, max_step)
        checked = kernels.check_edge(q0, q1, n, *self._chain, *self._argv)
        self.n_state_checks += abs(int(checked))
        return checked > 0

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
