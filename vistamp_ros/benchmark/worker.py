"""One benchmark task = one planner on one scene over a sequence of trials, with ONE ``PlanningSession``.

PRM variants (``fov_prm``, ``prm``, ``vir``) keep their roadmap across the task's trials, in trial order (paper:
"maintained the aggregated roadmap throughout the entire experiment"); the VI-tree / VIR build happens inside the
first trial's ``plan`` call and is counted in its time. RRT variants and the OMPL peers hold no state between
trials. Trial i is planned with seed ``seed + i``.

A planner name may carry a beam override ``name@deg`` (full aperture in degrees), e.g. ``prm@30`` for Table III's
30 deg PRM. After every trial of a roadmap planner the session is saved to ``state_dir`` (first the VI-tree and
roadmap, then the roadmap only) so that ``--resume`` continues with the same roadmap.

Every successful plan is re-verified here, outside the timed call, with ``verify_plan`` and the session's exact
checker: ``verified`` does not rely on the planner's own claim.
"""

from __future__ import annotations

import math
import os
import time
import traceback
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from vistamp_ros.benchmark.ablations import is_cold, session_options, split_variant
from vistamp_ros.benchmark.problems import ProblemSet
from vistamp_ros.planning.registry import is_roadmap_planner

@dataclass
class Task:
    experiment: str
    planner: str
    robot: str
    scene: str
    problems_path: str
    indices: list
    time_limit: float
    alpha: float
    seed: int
    state_dir: str | None = None
    options: dict = field(default_factory=dict)
    same_starts: bool = False  # every planner the roadmap planners' start (``ProblemTrial.start_for``)

    @property
    def key(self) -> str:
        return f"{self.experiment}/{self.planner}"


def ompl_peer(base: str) -> tuple[str, float | None]:
    """``"ompl_ours~1.5"`` -> ("ompl_ours", 1.5): an OMPL peer with RRTConnect's range set; no "~": (base, None),
    the range of ``SessionOptions``."""
    peer, _, value = base.partition("~")
    return peer, (float(value) if value else None)


def split_planner(name: str) -> tuple[str, float | None]:
    """``"prm@30"`` -> ("prm", 30.0); ``"fov_rrt"`` -> ("fov_rrt", None)."""
    base, _, deg = name.partition("@")
    return base, (float(deg) if deg else None)


def _finite(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def _session(task: Task):
    from vistamp_ros.geometry.primitives import FieldOfView
    from vistamp_ros.planning.session import PlanningSession
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    robot, scene = load_robot(task.robot), load_scene(task.scene)
    _base, deg = split_planner(task.planner)
    fov = FieldOfView.from_aperture_deg(deg, robot.fov.range) if deg else None
    cache = task.state_dir if task.state_dir and is_roadmap_planner(task.planner) else None
    options = session_options(task.planner)
    peer, range_ = ompl_peer(_base)
    if range_ is not None:
        options = replace(options, **{peer: replace(getattr(options, peer), range=range_)})
    return PlanningSession(robot, scene, fov, cache_dir=cache, options=options)


def _record(task: Task, trial, start, result, wall: float, new_builds: dict, verdict, roadmap) -> dict:
    stats = result.stats
    phases = {k: float(v) for k, v in stats.items() if k.startswith("time_")}
    counters = {k: _finite(v) for k, v in stats.items()
                if not k.startswith(("time_", "build_")) and isinstance(v, (int, float))}
    within = result.planning_time <= task.time_limit
    verified = bool(verdict.ok) if verdict is not None else False
    return {
        "experiment": task.experiment, "planner": task.planner, "scene": task.scene, "robot": task.robot,
        "trial": int(trial.index), "region": trial.region, "group": trial.group,
        "target": {"center": list(trial.center), "radius": trial.radius}, "start": np.asarray(start).tolist(),
        "seed": int(task.seed + trial.index), "time_limit": task.time_limit, "alpha": task.alpha,
        "status": result.status.name, "status_code": int(result.status), "message": result.message,
        "success": bool(result.success and verified and within), "within_cap": bool(within),
        "verified": verified, "planning_time": float(result.planning_time), "wall_time": wall,
        "phase_times": phases, "build_times": new_builds, "counters": counters,
        "path_length": _finite(stats.get("path_length")), "n_waypoints": int(len(result.path)),
        "visible_fraction": _finite(float(result.visible_fraction)),
        "verify_fraction": _finite(verdict.visible_fraction) if verdict is not None else None,
        "roadmap": roadmap, "pid": os.getpid(), "finished_at": time.time(),
    }


def _plan_one(task: Task, session, trial, start):
    base = ompl_peer(split_planner(task.planner)[0])[0]
    seed = task.seed + trial.index
    planner = split_variant(base)[0]
    if is_cold(base):  # a fresh roadmap for every trial (the structures, e.g. the VI-tree, are kept)
        session.roadmaps.pop(planner, None)
    return session.plan(start, trial.target, planner, task.alpha, task.time_limit, seed)


def run_task(task: Task, emit) -> None:
    """Plan every trial of ``task`` in order; ``emit(kind, payload)`` receives "ready", "trial" and "done"."""
    from vistamp_ros.planning.problem import PlanResult
    from vistamp_ros.planning.status import Status
    from vistamp_ros.planning.verify import verify_plan

    t0 = time.perf_counter()
    problems = ProblemSet.load(task.problems_path)
    by_index = {t.index: t for t in problems.trials}
    session = _session(task)
    emit("ready", {"task": task.key, "setup_time": time.perf_counter() - t0, "events": list(session.events)})
    base = split_variant(task.planner)[0]
    saved_once = False
    for index in task.indices:
        trial = by_index[index]
        start = trial.start_for(task.planner, same=task.same_starts)
        builds_before = dict(session.build_times)
        tw = time.perf_counter()
        try:
            result = _plan_one(task, session, trial, start)
        except Exception as exc:  # a planner crash is a result to report, not the end of the benchmark
            result = PlanResult.failure(Status.INTERNAL_ERROR, f"{type(exc).__name__}: {exc}\n"
                                        f"{traceback.format_exc(limit=8)}", session.robot.dof)
            result.planning_time = time.perf_counter() - tw
        wall = time.perf_counter() - tw
        new_builds = {k: v for k, v in session.build_times.items() if builds_before.get(k) != v}
        verdict = None
        if result.success:
            verdict = verify_plan(session.robot, session.scene, session.world.exact, result.path, trial.target,
                                  task.alpha, session.fov, session.options.verify_resolution)
        roadmap = session.stats().get(base)
        if task.state_dir and is_roadmap_planner(task.planner) and not is_cold(task.planner):
            _save_state(session, base, Path(task.state_dir), full=not saved_once or bool(new_builds))
            saved_once = True
        emit("trial", _record(task, trial, start, result, wall, new_builds, verdict, roadmap))
    emit("done", {"task": task.key, "elapsed": time.perf_counter() - t0, "events": list(session.events)})


def _save_state(session, planner: str, state_dir: Path, full: bool) -> None:
    """Persist what the next trial needs (VI-tree once, then the roadmap after every trial)."""
    state_dir.mkdir(parents=True, exist_ok=True)
    if full:
        session.save(state_dir)
    elif planner in session.roadmaps:
        session.roadmaps[planner].save(state_dir / f"roadmap_{planner}.npz")


def task_to_dict(task: Task) -> dict:
    return asdict(task)
