"""``vistamp-bench --experiment dynamic``: FOV-PRM's roadmap when obstacles come, move and go between queries.

For each setup (the cell's fixed UR5, the mobile UR5 in the double room; one process each) the benchmark's first
``trials`` problems are planned three times with FOV-PRM, on the same starts, targets, seeds and time limit:

* ``static``: the scene file only, one persistent roadmap (the reference success rate);
* ``repaired``: before every query but the first, one change of the runtime objects (ADD a box, MOVE one, REMOVE
  one; 1-4 boxes alive); the session repairs its roadmap (``PlanningSession.set_objects``: nodes revalidated in
  one batch, edges lazily) and the query runs on it;
* ``rebuilt``: the same scene as ``repaired`` at every query, but the roadmap is thrown away at each change and
  grown from scratch in the new world (``roadmap_search.grow`` batches) to the repaired roadmap's node count before
  the query: the cost a planner without repair pays to be back where it was.

Obstacles: a box of 8-25 cm sides centred on a robot link at a random point of the static arm's path for the
previous query (so it stands where the robot went: the changes matter), never touching the next query's target
ball or making its start collide (objects that would are removed first, as changes of their own). The sequence is
drawn once from ``seed`` and is the same for the repaired and rebuilt arms. Every returned plan is verified by the
session's exact checker in the world it was planned in.

Writes ``DIR/dynamic_<setup>.jsonl`` (one row per query and arm), ``DIR/summary.json`` and ``DIR/summary.md``.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

SETUPS = {"cell": ("ur5_fixed", "ur5_cell"), "sim": ("ur5_mobile", "double_room")}
PLANNER = "fov_prm"
MAX_OBJECTS = 4


def _problems(setup: str, robot, scene, session, trials: int, seed: int):
    from vistamp_ros.benchmark.problems import generate_cell_problems, generate_sim_problems

    if setup == "cell":
        return generate_cell_problems(robot, scene, trials, seed=seed).trials
    return generate_sim_problems(robot, scene, trials, seed=seed, fast=session.world.fast,
                                 exact=session.world.exact).trials


def _fits(robot, scene, objects: dict, obj, trial) -> bool:
    """``obj`` keeps ``trial`` well-posed: clear of its target ball and of its start (exact meshes)."""
    from vistamp_ros.collision.exact import ExactChecker
    from vistamp_ros.scene.objects import with_objects

    centre, half = obj.pose[:3, 3], 0.5 * np.asarray(obj.shapes[0].dimensions)
    t = trial.target
    if np.linalg.norm(np.maximum(np.abs(t.center - centre) - half, 0.0)) <= t.radius:
        return False
    return bool(ExactChecker(robot, with_objects(scene, {obj.id: obj})).state_valid(trial.start_for(PLANNER)))


def obstacle_sequence(robot, scene, problems, paths, rng: np.random.Generator) -> list[tuple[dict, list[str]]]:
    """(objects present at query k, the changes made just before it) for every query."""
    from vistamp_ros.robot.kinematics import link_poses
    from vistamp_ros.scene.objects import box_object

    objects: dict = {}
    out, counter = [], 0
    for k, trial in enumerate(problems):
        changes = []
        for oid in [oid for oid, obj in objects.items() if not _fits(robot, scene, objects, obj, trial)]:
            del objects[oid]
            changes.append(f"REMOVE {oid} (in the way of query {k})")
        if k > 0:
            roll = rng.random()
            if objects and (len(objects) >= MAX_OBJECTS or roll < 0.3):
                oid = sorted(objects)[int(rng.integers(len(objects)))]
                del objects[oid]
                changes.append(f"REMOVE {oid}")
            else:
                moving = sorted(objects)[int(rng.integers(len(objects)))] if objects and roll < 0.6 else None
                for _ in range(30):
                    if moving is not None:
                        old = objects[moving]
                        shift = rng.uniform(-0.3, 0.3, 3)
                        cand = box_object(moving, old.shapes[0].dimensions, old.pose[:3, 3] + shift)
                    else:
                        path = paths[k - 1]
                        if path is not None and len(path) > 1:
                            s = int(rng.integers(len(path) - 1))
                            q = path[s] + rng.random() * (path[s + 1] - path[s])
                            links = link_poses(robot, q)
                            centre = links[int(rng.integers(robot.n_base + 1, len(links))), :3, 3]
                        else:
                            centre = rng.uniform(scene.workspace_lo, scene.workspace_hi)
                        cand = box_object(f"box{counter}", rng.uniform(0.08, 0.25, 3), centre)
                    if _fits(robot, scene, objects, cand, trial):
                        objects[cand.id] = cand
                        changes.append(f"{'MOVE' if moving else 'ADD'} {cand.id}")
                        counter += moving is None
                        break
        out.append((dict(objects), changes))
    return out


def _row(setup, arm, k, trial, result, **extra) -> dict:
    return {"setup": setup, "arm": arm, "query": k, "trial": trial.index, "status": result.status.name,
            "planning_time": float(result.planning_time), "visible_fraction": float(result.visible_fraction),
            **extra}


def run_setup(setup: str, trials: int, time_limit: float, seed: int, out: Path, cache: Path) -> list[dict]:
    from vistamp_ros.planning.query import Query
    from vistamp_ros.planning.roadmap_search import grow
    from vistamp_ros.planning.session import PlanningSession
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    robot_name, scene_name = SETUPS[setup]
    robot, scene = load_robot(robot_name), load_scene(scene_name)
    cache = cache / setup  # the VI-tree, shared by the arms (not part of the results)
    static = PlanningSession(robot, scene, cache_dir=cache)
    problems = _problems(setup, robot, scene, static, trials, seed)
    static.vi_tree()
    static.save()  # the VI-tree, so that every session of this setup loads the same one
    rows, paths = [], []
    for k, trial in enumerate(problems):
        result = static.plan(trial.start_for(PLANNER), trial.target, PLANNER, 0.75, time_limit, seed=trial.index)
        rows.append(_row(setup, "static", k, trial, result, roadmap_nodes=static.roadmap(PLANNER).n_nodes))
        paths.append(result.path if result.success else None)
    sequence = obstacle_sequence(robot, scene, problems, paths, np.random.default_rng([seed, 7]))

    repaired = PlanningSession(robot, scene, cache_dir=cache)
    sizes = []
    for k, (trial, (objects, changes)) in enumerate(zip(problems, sequence)):
        repair = {}
        if changes:
            report = repaired.set_objects(objects)
            rm = report["roadmaps"].get(PLANNER, {"time": 0.0, "invalid_nodes": 0, "nodes": 0})
            repair = {"repair_time": rm["time"], "world_time": report["time_world"],
                      "invalid_nodes": rm["invalid_nodes"], "nodes_at_change": rm["nodes"]}
        sizes.append(repaired.roadmap(PLANNER).n_nodes)
        result = repaired.plan(trial.start_for(PLANNER), trial.target, PLANNER, 0.75, time_limit, seed=trial.index)
        rows.append(_row(setup, "repaired", k, trial, result, objects=len(objects), changes=changes,
                         roadmap_nodes=repaired.roadmap(PLANNER).n_nodes, **repair))

    for k, (trial, (objects, changes)) in enumerate(zip(problems, sequence)):
        session = PlanningSession(robot, scene, cache_dir=cache)
        session.set_objects(objects)
        roadmap = session.roadmap(PLANNER)
        t0 = time.perf_counter()
        grower = Query.make(session.world, trial.start_for(PLANNER), trial.target, 0.75,
                            np.random.default_rng([seed, k]), np.inf)
        while roadmap.n_nodes < sizes[k]:
            grow(grower, roadmap, session.options.fov_prm.roadmap)
        rebuild = time.perf_counter() - t0
        result = session.plan(trial.start_for(PLANNER), trial.target, PLANNER, 0.75, time_limit, seed=trial.index)
        rows.append(_row(setup, "rebuilt", k, trial, result, objects=len(objects), rebuild_time=rebuild,
                         rebuilt_nodes=roadmap.n_nodes, rebuilt_edges=roadmap.n_edges))
    with open(out / f"dynamic_{setup}.jsonl", "w") as fh:
        for row in rows:
            fh.write(json.dumps(row) + "\n")
    return rows


def summarize(rows: list[dict]) -> dict:
    out = {}
    for setup in sorted({r["setup"] for r in rows}):
        s = {}
        for arm in ("static", "repaired", "rebuilt"):
            mine = [r for r in rows if r["setup"] == setup and r["arm"] == arm]
            ok = [r["planning_time"] for r in mine if r["status"] == "SUCCESS"]
            s[arm] = {"queries": len(mine), "success_rate": len(ok) / max(1, len(mine)),
                      "median_time_success": float(np.median(ok)) if ok else None,
                      "statuses": {st: sum(r["status"] == st for r in mine)
                                   for st in sorted({r["status"] for r in mine})}}
        rep = [r for r in rows if r["setup"] == setup and r["arm"] == "repaired" and "repair_time" in r]
        reb = {r["query"]: r for r in rows if r["setup"] == setup and r["arm"] == "rebuilt"}
        pairs = [(r["repair_time"] + r["world_time"], reb[r["query"]]["rebuild_time"] + r["world_time"]) for r in rep]
        s["changes"] = len(rep)
        if rep:
            s["median_repair_time"] = float(np.median([r["repair_time"] for r in rep]))
            s["median_world_time"] = float(np.median([r["world_time"] for r in rep]))
            s["median_rebuild_time"] = float(np.median([reb[r["query"]]["rebuild_time"] for r in rep]))
            s["median_repair_over_rebuild"] = float(np.median([a / b for a, b in pairs if b > 0]))
            s["median_roadmap_repair_over_rebuild"] = float(np.median(
                [r["repair_time"] / reb[r["query"]]["rebuild_time"] for r in rep
                 if reb[r["query"]]["rebuild_time"] > 0]))
            s["invalid_node_share"] = float(np.median([r["invalid_nodes"] / max(1, r["nodes_at_change"]) for r in rep]))
            s["median_nodes_at_change"] = float(np.median([r["nodes_at_change"] for r in rep]))
        s["success_points_vs_static"] = 100.0 * (s["repaired"]["success_rate"] - s["static"]["success_rate"])
        out[setup] = s
    return out


def write_markdown(summary: dict, meta: dict, path: Path) -> None:
    lines = [f"# Dynamic scenes: FOV-PRM's roadmap repaired vs rebuilt ({meta['trials']} queries per setup, "
             f"{meta['time_limit']:g} s each, seed {meta['seed']})", "",
             "| setup | arm | success | median time of successes (s) |", "|---|---|---|---|"]
    for setup, s in summary.items():
        for arm in ("static", "repaired", "rebuilt"):
            a = s[arm]
            t = f"{a['median_time_success']:.3f}" if a["median_time_success"] is not None else "-"
            lines.append(f"| {setup} | {arm} | {a['success_rate']:.0%} ({a['statuses']}) | {t} |")
    lines += ["", "| setup | changes | median nodes at a change | invalid share | repair (s) | new world (s) | "
              "rebuild to the same size (s) | repair / rebuild (roadmap only) | (world + repair) / (world + rebuild) | "
              "repaired - static success (points) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for setup, s in summary.items():
        if s["changes"]:
            lines.append(f"| {setup} | {s['changes']} | {s['median_nodes_at_change']:.0f} | "
                         f"{s['invalid_node_share']:.1%} | {s['median_repair_time']:.4f} | "
                         f"{s['median_world_time']:.3f} | "
                         f"{s['median_rebuild_time']:.3f} | {s['median_roadmap_repair_over_rebuild']:.3f} | "
                         f"{s['median_repair_over_rebuild']:.3f} | {s['success_points_vs_static']:+.1f} |")
    lines += ["", f"Command: `{meta['command']}`; commit {meta['commit']}; machine: {meta['machine']}."]
    path.write_text("\n".join(lines) + "\n")


def _provenance() -> str:
    """The commit of the code being run (read before the run starts), and whether tracked files differed from it."""
    import subprocess

    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=here,
                                check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=here).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + (" (with modified files)" if dirty else " (clean tree)")


def run(out: Path, trials: int, time_limit: float, seed: int, command: str) -> dict:
    import platform
    import tempfile

    commit = _provenance()
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="vistamp_dynamic_") as cache:
        with mp.get_context("spawn").Pool(len(SETUPS)) as pool:
            parts = pool.starmap(run_setup, [(s, trials, time_limit, seed, out, Path(cache)) for s in SETUPS])
    rows = [r for part in parts for r in part]
    summary = summarize(rows)
    meta = {"trials": trials, "time_limit": time_limit, "seed": seed, "command": command, "commit": commit,
            "machine": f"{platform.processor() or platform.machine()}, {mp.cpu_count()} cores"}
    (out / "summary.json").write_text(json.dumps({"meta": meta, "summary": summary}, indent=1))
    write_markdown(summary, meta, out / "summary.md")
    return summary
