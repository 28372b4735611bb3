"""A planning session: one robot in one scene, with everything that persists across queries.

It owns the planning context (fast checker, occluder), the exact checker used for verification, the VI-tree and
VIR clusters (built on first use or loaded from ``cache_dir`` when their keys match), and one aggregated roadmap per
multi-query planner. ``plan`` never raises on bad input: it returns a ``PlanResult`` with a specific status.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.fov_prm import FOVPRMOptions, plan_fov_prm
from vistamp_ros.planning.fov_rrt import FOVRRTOptions, plan_fov_rrt
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.prm import PRMOptions, plan_prm
from vistamp_ros.planning.problem import DEFAULT_ALPHA, PlanResult, Problem, validate_problem, validate_start
from vistamp_ros.planning.roadmap import JointBox, Roadmap, roadmap_key
from vistamp_ros.planning.rrt import RRTOptions, plan_rrt
from vistamp_ros.planning.shortcut import path_length, shortcut
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import verify_plan
from vistamp_ros.planning.vi_tree import (CacheError, VITree, VITreeOptions, build_vi_tree, load_vi_tree,
                                          save_vi_tree, vi_tree_key)
from vistamp_ros.planning.vir import VIRPlannerOptions, plan_vir
from vistamp_ros.planning.vir_clusters import VIRClusters, build_vir_clusters
from vistamp_ros.robot.model import RobotModel
from vistamp_ros.scene.model import Scene

log = logging.getLogger(__name__)

PLANNERS = ("fov_prm", "fov_rrt", "prm", "rrt", "vir")
ROADMAP_PLANNERS = ("fov_prm", "prm", "vir")


@dataclass
class SessionOptions:
    default_planner: str = "fov_prm"
    default_alpha: float = DEFAULT_ALPHA
    default_time_limit: float = 12.0  # s; the paper capped trials at 120 s, we aim at a tenth
    max_time_limit: float = 600.0
    shortcut_iters: int = 40  # random attempts (20 sim queries: path length within noise of 100's, 40 % less time)
    shortcut_idle: int = 10  # stop shortcutting after this many attempts in a row that gained nothing
    # Skip random shortcuts gaining under this share of the path length (recorded FOV-PRM paths: shortcut time
    # -1/3 in the cell, -15 % in the sim, for 0.3 % / 0.8 % longer paths)
    shortcut_min_gain: float = 0.001
    verify_resolution: float = 0.005  # exact-mesh check of every intermediate state (rad / m)
    fov_prm: FOVPRMOptions = field(default_factory=FOVPRMOptions)
    fov_rrt: FOVRRTOptions = field(default_factory=FOVRRTOptions)
    prm: PRMOptions = field(default_factory=PRMOptions)
    rrt: RRTOptions = field(default_factory=RRTOptions)
    vir: VIRPlannerOptions = field(default_factory=VIRPlannerOptions)
    vi_tree: VITreeOptions = field(default_factory=VITreeOptions)


class PlanningSession:
    def __init__(self, robot: RobotModel, scene: Scene, fov: FieldOfView | None = None,
                 cache_dir: str | Path | None = None, options: SessionOptions | None = None) -> None:
        self.robot = robot
        self.scene = scene
        self.fov = fov if fov is not None else robot.fov
        self.options = options or SessionOptions()
        self.cache_dir = Path(cache_dir) if cache_dir else None
        self.ctx = PlanningContext(robot, scene, self.fov)
        self.exact = ExactChecker(robot, scene)
        self._vi_tree: VITree | None = None
        self._vir: VIRClusters | None = None
        self.roadmaps: dict[str, Roadmap] = {}
        self.events: list[str] = []  # what was loaded, rebuilt or discarded, for the node's log
        self.build_times: dict[str, float] = {}

    # ----- persistent structures ---------------------------------------------------------------------------------
    def _cache_path(self, name: str) -> Path | None:
        return self.cache_dir / f"{name}.npz" if self.cache_dir else None

    def vi_tree(self) -> VITree:
        if self._vi_tree is None:
            key = vi_tree_key(self.scene, self.options.vi_tree)
            path = self._cache_path("vi_tree")
            if path is not None and path.exists():
                try:
                    self._vi_tree = load_vi_tree(path, key, self.scene)
                    self.events.append(f"loaded VI-tree from {path}")
                except CacheError as exc:
                    self.events.append(f"discarded VI-tree cache: {exc}")
            if self._vi_tree is None:
                t0 = time.perf_counter()
                self._vi_tree = build_vi_tree(self.scene, self.ctx.occluder, self.options.vi_tree)
                self.build_times["vi_tree"] = time.perf_counter() - t0
                self.events.append(f"built VI-tree in {self.build_times['vi_tree']:.2f} s")
        return self._vi_tree

    def vir_clusters(self) -> VIRClusters:
        if self._vir is None:
            t0 = time.perf_counter()
            self._vir = build_vir_clusters(self.scene, self.ctx.occluder, self.options.vir.clusters,
                                           np.random.default_rng(0))
            self.build_times["vir"] = time.perf_counter() - t0
            self.events.append(f"built VIR clusters in {self.build_times['vir']:.2f} s")
        return self._vir

    def roadmap(self, planner: str) -> Roadmap:
        if planner not in self.roadmaps:
            key = roadmap_key(self.scene, self.robot, f"{planner}|{self.ctx.edge_resolution}")
            path = self._cache_path(f"roadmap_{planner}")
            if path is not None and path.exists():
                try:
                    self.roadmaps[planner] = Roadmap.load(path, key)
                    self.events.append(f"loaded {planner} roadmap ({self.roadmaps[planner].n_nodes} nodes) "
                                       f"from {path}")
                except CacheError as exc:
                    self.events.append(f"discarded {planner} roadmap cache: {exc}")
            if planner not in self.roadmaps:
                self.roadmaps[planner] = Roadmap(self.robot.dof, self.robot.joint_weights, key=key)
        return self.roadmaps[planner]

    def save(self, cache_dir: str | Path | None = None) -> list[Path]:
        """Write the VI-tree and roadmaps atomically; returns the files written."""
        target_dir = Path(cache_dir) if cache_dir else self.cache_dir
        if target_dir is None:
            return []
        target_dir.mkdir(parents=True, exist_ok=True)
        written = []
        if self._vi_tree is not None:
            save_vi_tree(self._vi_tree, target_dir / "vi_tree.npz")
            written.append(target_dir / "vi_tree.npz")
        for name, rm in self.roadmaps.items():
            rm.save(target_dir / f"roadmap_{name}.npz")
            written.append(target_dir / f"roadmap_{name}.npz")
        return written

    def stats(self) -> dict:
        out = {}
        for name, rm in self.roadmaps.items():
            labels = rm.component_labels() if rm.n_nodes else np.zeros(0, dtype=np.int64)
            out[name] = {"nodes": rm.n_nodes, "edges": rm.n_edges, "components": int(len(np.unique(labels)))}
        return out

    # ----- a query -----------------------------------------------------------------------------------------------
    def plan(self, start_q, target: Sphere, planner: str | None = None, alpha: float | None = None,
             time_limit: float | None = None, seed: int = 0) -> PlanResult:
        t0 = time.perf_counter()
        planner = planner or self.options.default_planner
        dof = self.robot.dof
        if planner not in PLANNERS:
            return PlanResult.failure(Status.UNKNOWN_PLANNER,
                                      f"unknown planner '{planner}'; choose one of {', '.join(PLANNERS)}", dof)
        alpha = self.options.default_alpha if alpha is None or alpha == 0 else float(alpha)
        if time_limit is None or time_limit == 0:
            time_limit = self.options.default_time_limit
        if not (np.isfinite(time_limit) and 0 < time_limit <= self.options.max_time_limit):
            return PlanResult.failure(Status.INVALID_TIME_LIMIT,
                                      f"time limit {time_limit} s not in (0, {self.options.max_time_limit}] s", dof)
        problem = Problem(self.robot, self.scene, np.asarray(start_q, dtype=np.float64).reshape(-1), target,
                          self.fov, alpha)
        failure = validate_problem(problem) or validate_start(problem, self.exact)
        if failure is not None:
            failure.planning_time = time.perf_counter() - t0
            return failure
        start = self.robot.clamp(problem.start)
        # Pre-processing (VI-tree, VIR clusters) is built once per session, before the query's clock starts: its
        # time is reported in stats["build_*"] and in planning_time of that first query (as the paper counts it),
        # but it does not eat the search's time limit.
        t_build = time.perf_counter()
        if planner == "fov_prm":
            self.vi_tree()
        elif planner == "vir":
            self.vir_clusters()
        build_time = time.perf_counter() - t_build
        rng = np.random.default_rng(seed)
        self.ctx.counters = type(self.ctx.counters)()
        self.ctx.trust_start(None if self.ctx.fast.state_valid(start) else start, self.exact)
        self.ctx.set_stow_arm(start, use_robot_pose=planner in ROADMAP_PLANNERS)
        # Keep a little of the budget for shortcutting and the exact verification.
        reserve = min(0.5, 0.1 * time_limit)
        t_search = t0 + build_time
        deadline = t_search + time_limit - reserve
        blocked = 0
        while True:
            try:
                outcome = self._search_unwound(planner, start, target, alpha, rng, deadline)
            except Exception as exc:  # a bug must not take the node down; report it
                log.exception("planner %s failed", planner)
                return PlanResult.failure(Status.INTERNAL_ERROR, f"{planner} raised {type(exc).__name__}: {exc}",
                                          dof)
            stats = {**outcome.stats, **self.ctx.counters.as_dict(), "time_build": build_time,
                     **{f"build_{k}": v for k, v in self.build_times.items()}, "edges_blocked": blocked}
            if outcome.status != Status.SUCCESS:
                result = PlanResult.failure(outcome.status, outcome.message, dof, **stats)
                result.planning_time = time.perf_counter() - t0
                return result
            result, bad_segment = self._finish(outcome, problem, start, rng, t0, t_search + time_limit, stats)
            # A roadmap edge that the exact verifier rejects (a contact between the fast checker's samples) is
            # blocked and the query searched again, while time remains.
            if (result.status != Status.INVALID_MOTION_PLAN or outcome.node_ids is None or bad_segment < 0
                    or time.perf_counter() >= deadline or blocked >= 5):
                return result
            self.roadmap(planner).block_edge(outcome.node_ids[bad_segment], outcome.node_ids[bad_segment + 1])
            blocked += 1

    def _search_unwound(self, planner: str, start, target, alpha, rng, deadline) -> SearchOutcome:
        """Search from the start's copy in the stow pose's winding (``RobotModel.winding_offset``) and shift the
        path back. Roadmap planners only use nodes whose shifted copy is within the limits; if an RRT's shifted
        path leaves them, it searches again from the start as it is."""
        offset = self.robot.winding_offset(start)
        if not np.any(offset):
            return self._search(planner, start, target, alpha, rng, deadline)
        unwound = start - offset
        self.ctx.trust_start(None if self.ctx.fast.state_valid(unwound) else unwound, self.exact)
        nb = self.robot.n_base
        lo, hi = np.maximum(self.robot.lower, self.robot.lower - offset), np.minimum(self.robot.upper,
                                                                                     self.robot.upper - offset)
        self.ctx.arm_window = (lo[nb:], hi[nb:])
        try:
            outcome = self._search(planner, unwound, target, alpha, rng, deadline,
                                   node_ok=JointBox(self.robot.lower - offset, self.robot.upper - offset))
        finally:
            self.ctx.arm_window = None
        self.ctx.trust_start(None if self.ctx.fast.state_valid(start) else start, self.exact)
        if outcome.status != Status.SUCCESS:
            return outcome
        shifted = np.asarray(outcome.path) + offset
        if not np.all(self.robot.within_limits(shifted)):
            return self._search(planner, start, target, alpha, rng, deadline)
        outcome.path = shifted
        outcome.stats["unwound_joints"] = int(np.count_nonzero(offset))
        return outcome

    def _search(self, planner: str, start, target, alpha, rng, deadline, node_ok=None) -> SearchOutcome:
        ctx, o = self.ctx, self.options
        if planner == "fov_rrt":
            return plan_fov_rrt(ctx, start, target, alpha, rng, deadline, o.fov_rrt)
        if planner == "rrt":
            return plan_rrt(ctx, start, target, alpha, rng, deadline, o.rrt)
        if planner == "fov_prm":
            tree = self.vi_tree()
            return plan_fov_prm(ctx, self.roadmap("fov_prm"), tree, start, target, alpha, rng, deadline, o.fov_prm,
                                node_ok)
        if planner == "prm":
            return plan_prm(ctx, self.roadmap("prm"), start, target, alpha, rng, deadline, o.prm, node_ok)
        clusters = self.vir_clusters()
        return plan_vir(ctx, self.roadmap("vir"), clusters, start, target, alpha, rng, deadline, o.vir, node_ok)

    def _finish(self, outcome: SearchOutcome, problem: Problem, start, rng, t0: float, hard_deadline: float,
                stats: dict) -> tuple[PlanResult, int]:
        """Shortcut, verify; returns the result and the first colliding segment of the unshortened path (-1 if
        none was found)."""
        path = np.asarray(outcome.path, dtype=np.float64)
        path[0] = start
        ts = time.perf_counter()
        short = shortcut(path, self.ctx.edge_valid, rng, max_iters=self.options.shortcut_iters,
                         time_budget=max(0.0, min(1.0, 0.5 * (hard_deadline - ts))),
                         max_idle=self.options.shortcut_idle, min_relative_gain=self.options.shortcut_min_gain)
        stats["time_shortcut"] = time.perf_counter() - ts
        tv = time.perf_counter()
        verdict = verify_plan(self.robot, self.scene, self.exact, short, problem.target, problem.alpha, self.fov,
                              self.options.verify_resolution)
        bad_segment = verdict.failed_segment
        if not verdict.ok and not np.array_equal(short, path):
            long_verdict = verify_plan(self.robot, self.scene, self.exact, path, problem.target, problem.alpha,
                                       self.fov, self.options.verify_resolution)
            bad_segment = long_verdict.failed_segment
            if long_verdict.ok:
                short, verdict = path, long_verdict
        stats["time_verify"] = time.perf_counter() - tv
        planning_time = time.perf_counter() - t0
        if not verdict.ok:
            result = PlanResult.failure(Status.INVALID_MOTION_PLAN,
                                        f"the plan failed independent verification: {verdict.message}",
                                        self.robot.dof, **stats)
            result.planning_time = planning_time
            return result, bad_segment
        stats["path_length"] = path_length(short, self.robot.joint_weights)
        return PlanResult(status=Status.SUCCESS, message=verdict.message, path=short, goal=short[-1].copy(),
                          visible_fraction=verdict.visible_fraction, planning_time=planning_time, stats=stats), -1
