"""A planning session: one world, and everything that persists across its queries.

It holds the ``World`` (robot, scene, checkers, occluder), the structures the planners build once and reuse (the
VI-tree, the VIR clusters, one aggregated roadmap per roadmap planner; built on first use, or by ``prebuild``, or
loaded from ``cache_dir`` when their keys match), and the options. ``plan`` makes a ``Query`` per call, runs the
planner named in the registry, shortcuts, and has the exact verifier check the path before it returns; nothing of
the query is kept but what the roadmaps learned. It never raises on bad input: it returns a ``PlanResult`` with a
specific status.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.planning.algorithms.fov_prm import FOVPRMOptions
from vistamp_ros.planning.algorithms.fov_rrt import FOVRRTOptions
from vistamp_ros.planning.algorithms.fov_rrt_connect import FOVRRTConnectOptions
from vistamp_ros.planning.algorithms.vi_tree import (VITree, VITreeOptions, build_vi_tree, load_vi_tree,
                                                     save_vi_tree, vi_tree_key)
from vistamp_ros.planning.baselines.ompl_rrtconnect import OMPLOptions
from vistamp_ros.planning.baselines.prm import PRMOptions
from vistamp_ros.planning.baselines.rrt import RRTOptions
from vistamp_ros.planning.baselines.vir import VIRPlannerOptions
from vistamp_ros.planning.baselines.vir_clusters import (VIRClusters, build_vir_clusters, load_vir_clusters,
                                                         save_vir_clusters, vir_clusters_key)
from vistamp_ros.planning.cache_io import CacheError
from vistamp_ros.planning.feasibility import check_feasible
from vistamp_ros.planning.goal_test import GoalTest
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.problem import (PlanResult, Problem, time_limit_problem, validate_problem,
                                          validate_start)
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.registry import PLANNERS
from vistamp_ros.planning.roadmap import Roadmap, roadmap_key
from vistamp_ros.planning.roadmap_cap import RoadmapCap, enforce_cap
from vistamp_ros.planning.shortcut import path_length, shortcut
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import Verdict, verify_plan
from vistamp_ros.planning.unwinding import unwinding
from vistamp_ros.planning.world import World, WorldOptions
from vistamp_ros.robot.model import RobotModel
from vistamp_ros.scene.model import Scene
from vistamp_ros.scene.objects import CollisionObject, with_objects
from vistamp_ros.scene.solids import SolidTester
from vistamp_ros.visibility.raycast import Occluder

log = logging.getLogger(__name__)


@dataclass
class SessionOptions:
    max_time_limit: float = 600.0  # s; longer requests are INVALID_TIME_LIMIT
    # Share of the time limit kept for shortcutting and the exact verification (at most ``reserve_max`` s).
    reserve_share: float = 0.1
    reserve_max: float = 0.5
    shortcut_iters: int = 40  # random attempts (20 sim queries: path length within noise of 100's, 40 % less time)
    shortcut_idle: int = 10  # stop shortcutting after this many attempts in a row that gained nothing
    # Skip random shortcuts gaining under this share of the path length (recorded FOV-PRM paths: shortcut time
    # -1/3 in the cell, -15 % in the sim, for 0.3 % / 0.8 % longer paths)
    shortcut_min_gain: float = 0.001
    verify_resolution: float = 0.005  # exact-mesh check of every intermediate state (rad / m)
    max_blocked_edges: int = 5  # rejected paths searched again per query (a roadmap routes around the edge / goal)
    roadmap_cap: RoadmapCap = field(default_factory=RoadmapCap)  # the growth bound of every persistent roadmap
    world: WorldOptions = field(default_factory=WorldOptions)
    fov_prm: FOVPRMOptions = field(default_factory=FOVPRMOptions)
    fov_rrt: FOVRRTOptions = field(default_factory=FOVRRTOptions)
    fov_rrt_connect: FOVRRTConnectOptions = field(default_factory=FOVRRTConnectOptions)
    prm: PRMOptions = field(default_factory=PRMOptions)
    rrt: RRTOptions = field(default_factory=RRTOptions)
    vir: VIRPlannerOptions = field(default_factory=VIRPlannerOptions)
    # The OMPL peers' RRTConnect ranges: the best of 4 measured (docs/results/ompl_peers, ompl_ours/range_study)
    ompl_rrtconnect: OMPLOptions = field(default_factory=lambda: OMPLOptions(range=1.5))
    ompl_ours: OMPLOptions = field(default_factory=lambda: OMPLOptions(range=0.75))
    ompl_shell: OMPLOptions = field(default_factory=lambda: OMPLOptions(range=0.75))
    vi_tree: VITreeOptions = field(default_factory=VITreeOptions)


def _closest_view(query: Query, stats: dict) -> str:
    """How near a search that found no goal came, so an operator can tell "more time" from "move the robot": how
    many placed beams saw the target (beside "0 goal states": views exist, but IK, the limits, collisions or the
    start's joint sheet ruled out every state holding one), and the best exact fraction among the beams that passed
    the cheap pre-test but fell short (``stats["best_visible_fraction"]``; below the threshold by construction)."""
    goal = query.goal
    seen = query.counters.seeing_beams
    held = f"{seen} placed beams saw the target" if seen else ""
    best = query.best_near_miss()
    if best is None:
        return held or (f"no beam tried lit even {max(0.0, goal.alpha - goal.goal_prefilter_margin):.2f} of the "
                        "target on the 100-point pre-test")
    stats["best_visible_fraction"] = best
    short = f"the best beam that fell short lit {best:.3f} of the target (a goal needs {goal.threshold:.3f})"
    return f"{held}; {short}" if held else short


def seed_key(seed: int) -> int:
    """A request's int64 seed as a generator seed: its 64-bit two's complement (negative seeds are valid requests;
    numpy takes only non-negative ones), so distinct int64 seeds stay distinct and 0..2^63-1 are unchanged."""
    return int(seed) & 0xFFFF_FFFF_FFFF_FFFF


@dataclass(frozen=True)
class Sight:
    """What a target is seen against (``PlanningSession.sight``): the scene the verifier ray-casts, the occluder
    the goal test uses, the solids the target's centre must be outside of."""

    scene: Scene
    occluder: Occluder
    solids: SolidTester


class PlanningSession:
    def __init__(self, robot: RobotModel, scene: Scene, fov: FieldOfView | None = None,
                 cache_dir: str | Path | None = None, options: SessionOptions | None = None) -> None:
        self.options = options or SessionOptions()
        self.base_scene = scene  # the scene as loaded; runtime objects (``set_objects``) are added to it
        self.objects: dict[str, CollisionObject] = {}
        self.world = World(robot, scene, fov, self.options.world)
        self.cache_dir = Path(cache_dir) if cache_dir else None
        self._vi_tree: VITree | None = None
        self._vir: VIRClusters | None = None
        self._vir_key = ""
        self._base_occluder: Occluder | None = None  # the loaded scene's, for the VI-tree once objects exist
        self._sights: dict[tuple[str, ...], Sight] = {}  # by the target's own objects (``sight``)
        self.roadmaps: dict[str, Roadmap] = {}
        self.events: list[str] = []  # what was loaded, rebuilt or discarded, for the node's log
        self.build_times: dict[str, float] = {}

    @property
    def robot(self) -> RobotModel:
        return self.world.robot

    @property
    def scene(self) -> Scene:
        return self.world.scene

    @property
    def fov(self) -> FieldOfView:
        return self.world.fov

    # ----- the scene changes ---------------------------------------------------------------------------------------
    def set_objects(self, objects: dict[str, CollisionObject]) -> dict:
        """Make the world the loaded scene plus ``objects`` (by id). The roadmaps are repaired, not discarded:
        their nodes are checked in the new world at once (one batch; invalid ones are left out of every search
        until a later change frees them) and their edges lazily, when a path uses them. The VI-tree is the loaded
        scene's and stays: it only proposes apex positions, and every proposal is judged by the goal test in the
        current world (runtime objects occluding), so a change can make a proposal useless, never a plan wrong.
        The VIR clusters are the loaded scene's too (cached like the VI-tree) and likewise only propose apex
        positions. Returns what the repair did."""
        t0 = time.perf_counter()
        scene = with_objects(self.base_scene, objects)
        world = World(self.robot, scene, self.fov, self.options.world)
        t_world = time.perf_counter() - t0
        if not self.objects and self._base_occluder is None:
            self._base_occluder = self.world.occluder  # the loaded scene's: kept for VI-tree builds
        self.objects = dict(objects)
        self.world = world
        self._sights = {}
        report = {"objects": len(objects), "time_world": t_world, "roadmaps": {}}
        for name, roadmap in self.roadmaps.items():
            report["roadmaps"][name] = self._revalidate(roadmap)
        report["time_total"] = time.perf_counter() - t0
        self.events.append(f"scene now {len(objects)} runtime object(s): world in {t_world:.2f} s, " + ", ".join(
            f"{k} roadmap {v['invalid_nodes']} of {v['nodes']} nodes invalid ({v['time']:.2f} s)"
            for k, v in report["roadmaps"].items()))
        return report

    def _revalidate(self, roadmap: Roadmap) -> dict:
        """Check every node of ``roadmap`` in the current world (fast tier, one batch) and let it adopt it."""
        t0 = time.perf_counter()
        node_ok = self.world.fast.states_valid(roadmap.nodes) if roadmap.n_nodes else np.zeros(0, dtype=bool)
        roadmap.revalidate(node_ok, self.world.scene_version)
        return {"nodes": roadmap.n_nodes, "invalid_nodes": int(np.count_nonzero(~node_ok)),
                "time": time.perf_counter() - t0}

    # ----- what the target is seen against --------------------------------------------------------------------
    def own_objects(self, target: Sphere, named: tuple[str, ...] = ()) -> tuple[str, ...]:
        """The runtime objects ``target`` is part of: those ``named`` (ids the caller knows the target was made
        from, e.g. the detections perception enclosed; ids not in the scene are ignored) and those containing the
        target's centre (``CollisionObject.contains``).

        The rule: such an object still collides with the robot, but it does not occlude the target and does not
        make it TARGET_IN_COLLISION. A detected mug is the target and an obstacle at once; the ball made from its
        box has its centre inside the box, and the box would otherwise hide most of the ball."""
        centre = np.asarray(target.center, dtype=np.float64)[None]
        return tuple(oid for oid in sorted(self.objects)
                     if oid in named or self.objects[oid].contains(centre)[0])

    def sight(self, own: tuple[str, ...] = ()) -> "Sight":
        """The scene, occluder and solids a target is seen against: the world's, without the objects ``own``."""
        if not own:
            return Sight(self.world.scene, self.world.occluder, self.world.solids)
        if own not in self._sights:
            scene = with_objects(self.base_scene, {k: v for k, v in self.objects.items() if k not in own})
            self._sights[own] = Sight(scene, Occluder(scene), SolidTester(scene))
        return self._sights[own]

    def base_occluder(self) -> Occluder:
        """The loaded scene's occluder (the VI-tree is built with it): the world's while no runtime object exists."""
        if self._base_occluder is None:
            self._base_occluder = self.world.occluder if not self.objects else Occluder(self.base_scene)
        return self._base_occluder

    # ----- persistent structures ---------------------------------------------------------------------------------
    def _cache_path(self, name: str) -> Path | None:
        return self.cache_dir / f"{name}.npz" if self.cache_dir else None

    def _cached(self, name: str, label: str, key: str, load, build, time_key: str):
        """A structure of the loaded scene: loaded from ``<cache_dir>/<name>.npz`` when its key matches (a stale or
        damaged file is discarded, an event says why), else built, its build time kept under ``time_key``."""
        path = self._cache_path(name)
        if path is not None and path.exists():
            try:
                value = load(path, key)
                self.events.append(f"loaded {label} from {path}")
                return value
            except CacheError as exc:
                self.events.append(f"discarded {label} cache: {exc}")
        t0 = time.perf_counter()
        value = build()
        self.build_times[time_key] = time.perf_counter() - t0
        self.events.append(f"built {label} in {self.build_times[time_key]:.2f} s")
        return value

    def vi_tree(self) -> VITree:
        if self._vi_tree is None:
            self._vi_tree = self._cached(
                "vi_tree", "VI-tree", vi_tree_key(self.base_scene, self.options.vi_tree), load_vi_tree,
                lambda: build_vi_tree(self.base_scene, self.base_occluder(), self.options.vi_tree), "vi_tree")
        return self._vi_tree

    def vir_clusters(self) -> VIRClusters:
        """VIR's workspace clusters of the loaded scene (with the loaded scene's occluder, like the VI-tree: runtime
        objects do not invalidate them)."""
        if self._vir is None:
            options = self.options.vir.clusters
            self._vir_key = vir_clusters_key(self.base_scene, options)
            self._vir = self._cached(
                "vir_clusters", "VIR clusters", self._vir_key, load_vir_clusters,
                lambda: build_vir_clusters(self.base_scene, self.base_occluder(), options,
                                           np.random.default_rng(options.seed)), "vir")
        return self._vir

    def roadmap(self, planner: str) -> Roadmap:
        """The planner's aggregated roadmap: loaded from the cache (keyed by the loaded scene, so it survives runtime
        objects; revalidated when it was saved in another version of the scene), else empty."""
        if planner not in self.roadmaps:
            key = roadmap_key(self.base_scene, self.robot, f"{planner}|{self.world.edge_resolution}")
            path = self._cache_path(f"roadmap_{planner}")
            if path is not None and path.exists():
                try:
                    loaded = Roadmap.load(path, key)
                    if loaded.n_nodes and not np.all(self.robot.within_limits(loaded.nodes, tol=1e-9)):
                        raise CacheError(f"{path}: roadmap nodes outside the robot's joint limits")
                    self.roadmaps[planner] = loaded
                    self.events.append(f"loaded {planner} roadmap ({loaded.n_nodes} nodes) from {path}")
                except CacheError as exc:
                    self.events.append(f"discarded {planner} roadmap cache: {exc}")
            if planner not in self.roadmaps:
                self.roadmaps[planner] = Roadmap(self.robot.dof, self.robot.joint_weights, key=key)
                self.roadmaps[planner].scene_version = self.world.scene_version
            elif self.roadmaps[planner].scene_version != self.world.scene_version:
                done = self._revalidate(self.roadmaps[planner])
                self.events.append(f"{planner} roadmap was saved in another version of the scene: "
                                   f"{done['invalid_nodes']} of {done['nodes']} nodes invalid here")
        return self.roadmaps[planner]

    def prebuild(self, planner: str) -> None:
        """Build (or load) what ``planner`` needs before its first query, so that no query's clock pays for it."""
        spec = PLANNERS[planner]
        for name in spec.prebuild:
            getattr(self, name)()
        if spec.roadmap:
            self.roadmap(planner)

    def save(self, cache_dir: str | Path | None = None) -> list[Path]:
        """Write the VI-tree and roadmaps atomically; returns the files written. Something that is not a file in
        a cache file's place is moved aside (an event says where) so that this and every later save succeed."""
        target_dir = Path(cache_dir) if cache_dir else self.cache_dir
        if target_dir is None:
            return []
        target_dir.mkdir(parents=True, exist_ok=True)
        written = []

        def note(path: Path, moved: str | None) -> None:
            written.append(path)
            if moved is not None:
                self.events.append(f"{path} was not a file (a directory?): moved aside to {moved}, cache saved")

        if self._vi_tree is not None:
            note(target_dir / "vi_tree.npz", save_vi_tree(self._vi_tree, target_dir / "vi_tree.npz"))
        if self._vir is not None:
            note(target_dir / "vir_clusters.npz",
                 save_vir_clusters(self._vir, target_dir / "vir_clusters.npz", self._vir_key))
        for name, rm in self.roadmaps.items():
            note(target_dir / f"roadmap_{name}.npz", rm.save(target_dir / f"roadmap_{name}.npz"))
        return written

    def stats(self) -> dict:
        out = {}
        for name, rm in self.roadmaps.items():
            labels = rm.component_labels() if rm.n_nodes else np.zeros(0, dtype=np.int64)
            out[name] = {"nodes": rm.n_nodes, "edges": rm.n_edges, "components": int(len(np.unique(labels)))}
        return out

    # ----- a query -----------------------------------------------------------------------------------------------
    def plan(self, start_q, target: Sphere, planner: str, alpha: float, time_limit: float,
             seed: int = 0, target_objects: tuple[str, ...] = (), abandon=None) -> PlanResult:
        """Plan from ``start_q`` (dof,) to a state whose beam sees ``alpha`` of ``target``, within ``time_limit``
        seconds on the wall clock, everything included (a VI-tree or VIR build on first use too: ``prebuild``
        keeps it out of the query). ``target_objects``: ids of runtime objects the target is part of
        (``own_objects``); ``abandon``: a threading.Event that, set, ends the search at once (PREEMPTED). Same seed,
        same world and roadmap: same plan. A roadmap planner's roadmap is held to ``options.roadmap_cap``
        after the query (``roadmap_cap.enforce_cap``)."""
        result = self._plan(start_q, target, planner, alpha, time_limit, seed, target_objects, abandon)
        if planner in self.roadmaps:
            pruned, text = enforce_cap(self.roadmaps[planner], self.options.roadmap_cap)
            if text is not None:
                self.roadmaps[planner] = pruned
                self.events.append(f"{planner} {text}")
        return result

    def _plan(self, start_q, target: Sphere, planner: str, alpha: float, time_limit: float, seed: int,
              target_objects: tuple[str, ...], abandon) -> PlanResult:
        t0 = time.perf_counter()
        dof = self.robot.dof
        spec = PLANNERS.get(planner)
        if spec is None:
            return PlanResult.failure(Status.UNKNOWN_PLANNER,
                                      f"unknown planner '{planner}'; choose one of {', '.join(PLANNERS)}", dof)
        problem_text = time_limit_problem(time_limit, self.options.max_time_limit)
        if problem_text:
            return PlanResult.failure(Status.INVALID_TIME_LIMIT, problem_text, dof)
        problem = Problem(self.robot, self.scene, np.asarray(start_q, dtype=np.float64).reshape(-1), target,
                          self.fov, alpha)
        own = self.own_objects(target, tuple(target_objects))  # (a NaN centre is inside nothing)
        sight = self.sight(own)
        failure = (validate_problem(problem, solid_tester=sight.solids)
                   or validate_start(problem, self.world.exact))
        if failure is None:  # proofs of impossibility, before anything is built or searched (feasibility.py)
            threshold = GoalTest(problem.target, problem.alpha, self.fov, sight.occluder).threshold
            impossible = check_feasible(self.robot, problem.target, problem.alpha, threshold, self.fov, sight.solids)
            if impossible is not None:
                failure = PlanResult.failure(impossible.status, impossible.message, dof)
        if failure is not None:
            failure.planning_time = time.perf_counter() - t0
            return failure
        start = self.robot.clamp(problem.start)
        t_build, built_before = time.perf_counter(), dict(self.build_times)
        self.prebuild(planner)
        build_time = time.perf_counter() - t_build
        # A share of the budget is kept for shortcutting and the exact verification.
        reserve = min(self.options.reserve_max, self.options.reserve_share * time_limit)
        query = Query.make(self.world, start, problem.target, problem.alpha, np.random.default_rng(seed_key(seed)),
                           t0 + time_limit - reserve, occluder=sight.occluder, abandon=abandon)
        built = [k for k, v in self.build_times.items() if built_before.get(k) != v]
        if built and query.expired():
            result = PlanResult.failure(
                Status.TIMED_OUT, f"building the {' and the '.join(built)} for {planner} took {build_time:.2f} s "
                f"of the {time_limit:g} s limit; it is kept for the next request (prebuild avoids the wait)", dof,
                time_build=build_time, **{f"build_{k}": v for k, v in self.build_times.items()})
            result.planning_time = time.perf_counter() - t0
            return result
        blocked = 0
        while True:
            try:
                outcome = self._search_unwound(spec, query)
            except Exception as exc:  # a bug must not take the node down; report it
                log.exception("planner %s failed", planner)
                return PlanResult.failure(Status.INTERNAL_ERROR, f"{planner} raised {type(exc).__name__}: {exc}",
                                          dof)
            stats = {**outcome.stats, **query.counters.as_dict(), "time_build": build_time, "target_objects": own,
                     **{f"build_{k}": v for k, v in self.build_times.items()}, "edges_blocked": blocked,
                     "goals_rejected": len(query.rejected_goals)}
            if abandon is not None and abandon.is_set():
                result = PlanResult.failure(Status.PREEMPTED, "abandoned: the planner is shutting down", dof, **stats)
                result.planning_time = time.perf_counter() - t0
                return result
            if outcome.status != Status.SUCCESS:
                message = outcome.message
                if outcome.status == Status.TIMED_OUT and not stats.get("goal_states"):
                    message += "; " + _closest_view(query, stats)
                result = PlanResult.failure(outcome.status, message, dof, **stats)
                result.planning_time = time.perf_counter() - t0
                return result
            result, verdict = self._finish(outcome, query, sight.scene, t0, t0 + time_limit, stats)
            # A path the exact verifier rejects (a contact between the fast checker's samples, or a goal whose view
            # its denser sample puts below alpha) is searched again while time remains: a roadmap with the offending
            # edge blocked or without that goal, a tree planner with a new tree (the query's generator has moved
            # on). At most ``max_blocked_edges`` times.
            tree = outcome.node_ids is None
            if (result.status != Status.INVALID_MOTION_PLAN or query.expired()
                    or blocked >= self.options.max_blocked_edges):
                return result
            if not tree:
                if verdict.failed_segment >= 0:
                    self.roadmap(planner).block_edge(outcome.node_ids[verdict.failed_segment],
                                                     outcome.node_ids[verdict.failed_segment + 1])
                elif verdict.goal_unseen:
                    query.rejected_goals.add(outcome.node_ids[-1])
                else:
                    return result
            blocked += 1

    def _search_unwound(self, spec, query: Query) -> SearchOutcome:
        """Search from the start's copy in the stow pose's winding (``RobotModel.winding_offset``) and shift the
        path back. Roadmap planners only use nodes whose shifted copy is within the limits (``node_ok``); if an
        RRT's shifted path leaves them, it searches again from the start as it is."""
        options = getattr(self.options, spec.options_field)
        robot, start = self.robot, query.start
        unwind = unwinding(robot, start)  # (joints that cannot reach the stow pose's sheet keep to theirs)
        if unwind is None:
            return spec.search(query, self, options)
        offset, sheet = unwind.offset, robot.sheet_window(start - unwind.offset)
        unwound = query.from_start(start - offset, arm_window=unwind.arm_window, node_ok=unwind.box)
        outcome = spec.search(unwound, self, options)
        if outcome.status != Status.SUCCESS:
            return outcome
        shifted = np.asarray(outcome.path) + offset
        if not np.all(robot.within_limits(shifted)):
            return spec.search(query, self, options)
        outcome.path = shifted
        outcome.stats["unwound_joints"] = int(np.count_nonzero(offset))
        if sheet is not None:
            outcome.stats["sheet_joints"] = int(np.count_nonzero((sheet[0] > robot.lower) | (sheet[1] < robot.upper)))
        return outcome

    def _finish(self, outcome: SearchOutcome, query: Query, seen_scene: Scene, t0: float, hard_deadline: float,
                stats: dict) -> tuple[PlanResult, Verdict]:
        """Shortcut, verify (collisions in the world, visibility against ``seen_scene``: ``sight``); returns the
        result and the verdict on the unshortened path where the shortened one failed (its ``failed_segment``
        indexes the search's path)."""
        o, world = self.options, self.world
        path = np.asarray(outcome.path, dtype=np.float64)
        path[0] = query.start
        ts = time.perf_counter()
        short = shortcut(path, query.edge_valid, query.rng, max_iters=o.shortcut_iters,
                         time_budget=max(0.0, min(1.0, 0.5 * (hard_deadline - ts))),
                         max_idle=o.shortcut_idle, min_relative_gain=o.shortcut_min_gain)
        stats["time_shortcut"] = time.perf_counter() - ts
        tv = time.perf_counter()
        target, alpha = query.target, query.alpha
        verdict = verify_plan(world.robot, seen_scene, world.exact, short, target, alpha, world.fov,
                              o.verify_resolution)
        search_verdict = verdict  # on the search's own path (its segments are the roadmap's edges)
        # The search's path ends at the same goal: when that goal's view failed, it cannot pass either.
        if not verdict.ok and not verdict.goal_unseen and not np.array_equal(short, path):
            search_verdict = verify_plan(world.robot, seen_scene, world.exact, path, target, alpha, world.fov,
                                         o.verify_resolution)
            if search_verdict.ok:
                short, verdict = path, search_verdict
        stats["time_verify"] = time.perf_counter() - tv
        planning_time = time.perf_counter() - t0
        if not verdict.ok:
            result = PlanResult.failure(Status.INVALID_MOTION_PLAN,
                                        f"the plan failed independent verification: {verdict.message}",
                                        world.robot.dof, **stats)
            result.planning_time = planning_time
            return result, search_verdict
        stats["path_length"] = path_length(short, world.robot.joint_weights)
        return PlanResult(status=Status.SUCCESS, message=verdict.message, path=short, goal=short[-1].copy(),
                          visible_fraction=verdict.visible_fraction, planning_time=planning_time, stats=stats), verdict
