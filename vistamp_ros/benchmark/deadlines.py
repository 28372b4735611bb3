"""How late do queries answer? Many short time limits, every planner, both robots, on the wall clock.

``python -m vistamp_ros.benchmark.deadlines --out DIR`` runs, for each robot (the cell's fixed UR5 and the mobile
UR5 in the double room, one process each, so both cores are busy), every registered planner on the first
``--trials`` benchmark targets at every limit of ``--limits``, with the structures each planner prebuilds (VI-tree,
VIR clusters) built before the first query (``PlanningSession.prebuild``: a build inside a query is counted in
its limit and cannot be interrupted). Each query's elapsed wall-clock time around ``PlanningSession.plan`` is
compared with its limit; ``DIR/deadlines.jsonl`` holds every query, ``DIR/summary.json`` the maximum overrun per
planner and robot.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from pathlib import Path

SETUPS = {"cell": ("ur5_fixed", "ur5_cell"), "sim": ("ur5_mobile", "double_room")}


def run_setup(setup: str, limits: list[float], trials: int, out: Path) -> list[dict]:
    from vistamp_ros.benchmark.problems import generate_cell_problems, generate_sim_problems
    from vistamp_ros.planning.registry import PLANNERS
    from vistamp_ros.planning.session import PlanningSession
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    robot_name, scene_name = SETUPS[setup]
    robot, scene = load_robot(robot_name), load_scene(scene_name)
    rows = []
    for planner in PLANNERS:
        session = PlanningSession(robot, scene)
        if setup == "cell":
            problems = generate_cell_problems(robot, scene, trials, seed=0).trials
        else:
            problems = generate_sim_problems(robot, scene, trials, seed=0, fast=session.world.fast,
                                             exact=session.world.exact).trials
        tb = time.perf_counter()
        session.prebuild(planner)
        build = time.perf_counter() - tb
        for limit in limits:
            for trial in problems:
                t0 = time.perf_counter()
                result = session.plan(trial.start_for(planner), trial.target, planner, 0.75, limit,
                                      seed=trial.index)
                elapsed = time.perf_counter() - t0
                rows.append({"setup": setup, "planner": planner, "trial": trial.index, "limit": limit,
                             "elapsed": elapsed, "overrun": elapsed - limit, "status": result.status.name,
                             "prebuild_seconds": build})
        with open(out / f"deadlines_{setup}.jsonl", "a") as fh:
            for row in rows[-len(limits) * len(problems):]:
                fh.write(json.dumps(row) + "\n")
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--limits", default="0.05,0.1,0.2,0.5,1,2", help="comma list of time limits (s)")
    p.add_argument("--trials", type=int, default=4, help="benchmark targets per limit")
    a = p.parse_args(argv)
    limits = [float(x) for x in a.limits.split(",")]
    a.out.mkdir(parents=True, exist_ok=True)
    for f in a.out.glob("deadlines_*.jsonl"):
        f.unlink()
    with mp.get_context("spawn").Pool(len(SETUPS)) as pool:
        parts = pool.starmap(run_setup, [(s, limits, a.trials, a.out) for s in SETUPS])
    rows = [r for part in parts for r in part]
    summary = {}
    for r in rows:
        key = f"{r['setup']}/{r['planner']}"
        s = summary.setdefault(key, {"queries": 0, "max_overrun": -1e9, "worst_limit": None, "statuses": {}})
        s["queries"] += 1
        s["statuses"][r["status"]] = s["statuses"].get(r["status"], 0) + 1
        if r["overrun"] > s["max_overrun"]:
            s["max_overrun"], s["worst_limit"] = r["overrun"], r["limit"]
    total = {"queries": len(rows), "max_overrun": max(r["overrun"] for r in rows),
             "over_0.2s": sum(r["overrun"] > 0.2 for r in rows), "limits": limits, "trials": a.trials}
    (a.out / "summary.json").write_text(json.dumps({"all": total, "by_planner": summary}, indent=1))
    print(json.dumps(total))
    for key, s in summary.items():
        print(f"{key:16s} {s['queries']:4d} queries, max overrun {s['max_overrun']:+.3f} s (limit {s['worst_limit']} s)"
              f", {s['statuses']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
