"""``vistamp-bench --experiment trajectory``: how long the executed motion takes, blended vs stop-at-every-waypoint.

For each setup (the cell's fixed UR5, the mobile UR5 in the double room) the benchmark's first ``trials`` problems
are planned with each planner (same starts, targets, seeds and time limit); every verified path is then timed two
ways at the planner node's default scales (0.5 of the velocity and acceleration limits):

* ``stop_at_waypoints``: synchronised rest-to-rest trapezoids per segment (planning/trajectory.py, the node's
  trajectory before issue 19);
* the node's executable trajectory (planning/executable.py): corners blended within ``max_deviation`` (each of
  DEVIATIONS, rad; the node's default trajectory_max_deviation is the first), TOPP-RA, re-verified on the exact
  meshes; ``method`` says whether the blend was kept or the trapezoids were used.

Reported per setup and planner: the duration ratio (executable / trapezoids; 1.0 where nothing was blended), how
often the blend was kept, its largest deviation from the verified path, and the time the parameterisation and
re-verification took. Writes ``DIR/trajectory.jsonl``, ``DIR/summary.json`` and ``DIR/summary.md``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

SETUPS = {"cell": ("ur5_fixed", "ur5_cell"), "sim": ("ur5_mobile", "double_room")}
PLANNERS = ("fov_rrt", "rrt")
SCALE = 0.5  # planner_node's velocity_scale / acceleration_scale defaults
DEVIATIONS = (0.05, 0.1, 0.2)  # the node's default, MoveIt TOTG's path_tolerance default, twice that


def run_setup(setup: str, trials: int, time_limit: float, seed: int) -> list[dict]:
    from vistamp_ros.benchmark.problems import generate_cell_problems, generate_sim_problems
    from vistamp_ros.planning.executable import executable_trajectory
    from vistamp_ros.planning.smooth_trajectory import BlendOptions
    from vistamp_ros.planning.session import PlanningSession
    from vistamp_ros.planning.trajectory import stop_at_waypoints
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    robot_name, scene_name = SETUPS[setup]
    robot, scene = load_robot(robot_name), load_scene(scene_name)
    session = PlanningSession(robot, scene)
    if setup == "cell":
        problems = generate_cell_problems(robot, scene, trials, seed=seed).trials
    else:
        problems = generate_sim_problems(robot, scene, trials, seed=seed, fast=session.world.fast,
                                         exact=session.world.exact).trials
    rows = []
    for planner in PLANNERS:
        for trial in problems:
            result = session.plan(trial.start_for(planner), trial.target, planner, 0.75, time_limit,
                                  seed=seed + trial.index)
            row = {"setup": setup, "planner": planner, "trial": trial.index, "status": result.status.name}
            if result.success and len(result.path) > 1:
                base = stop_at_waypoints(result.path, robot.velocity_limits, robot.acceleration_limits, SCALE,
                                         SCALE)[0][-1]
                for d in DEVIATIONS:
                    t0 = time.perf_counter()
                    traj = executable_trajectory(robot, session.world.exact, result.path, SCALE, SCALE,
                                                 session.options.verify_resolution, BlendOptions(max_deviation=d))
                    took = time.perf_counter() - t0
                    rows.append({**row, "max_deviation": d, "waypoints": len(result.path), "method": traj.method,
                                 "duration": traj.duration, "trapezoid_duration": float(base),
                                 "ratio": traj.duration / float(base), "deviation": traj.deviation, "time": took,
                                 "notes": traj.notes})
            else:
                rows.append(row)
    return rows


def summarise(rows: list[dict]) -> dict:
    out = {}
    for setup, planner in sorted({(r["setup"], r["planner"]) for r in rows}):
        mine = [r for r in rows if (r["setup"], r["planner"]) == (setup, planner)]
        for d in DEVIATIONS:
            timed = [r for r in mine if r.get("max_deviation") == d]
            _summarise_one(out, f"{setup}/{planner} @ {d:g} rad", mine, timed)
    return out


def _summarise_one(out: dict, key: str, mine: list, timed: list) -> None:
    multi = [r for r in timed if r["waypoints"] > 2]
    out[key] = {
        "solved": len(timed), "trials": len({r["trial"] for r in mine}),
        "multi_segment": len(multi),
        "blended": sum(r["method"] == "blended" for r in timed),
        "ratio_median_multi": float(np.median([r["ratio"] for r in multi])) if multi else None,
        "ratio_min_multi": float(min(r["ratio"] for r in multi)) if multi else None,
        "ratio_median_all": float(np.median([r["ratio"] for r in timed])) if timed else None,
        "duration_sum": float(sum(r["duration"] for r in timed)),
        "trapezoid_sum": float(sum(r["trapezoid_duration"] for r in timed)),
        "deviation_max": float(max((r["deviation"] for r in timed), default=0.0)),
        "time_median": float(np.median([r["time"] for r in timed])) if timed else None,
        "time_median_multi": float(np.median([r["time"] for r in multi])) if multi else None,
        "time_max": float(max((r["time"] for r in timed), default=0.0)),
    }


def run(out: Path, trials: int, time_limit: float, seed: int, command: str) -> dict:
    from vistamp_ros.benchmark.dynamic import _provenance
    from vistamp_ros.benchmark.machine import cpu_model

    out.mkdir(parents=True, exist_ok=True)
    provenance = {"command": command, "code": _provenance(), "machine": cpu_model(), "trials": trials,
                  "time_limit": time_limit, "seed": seed, "scale": SCALE}
    rows = []
    for setup in SETUPS:
        rows += run_setup(setup, trials, time_limit, seed)
    with open(out / "trajectory.jsonl", "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    summary = {"provenance": provenance, "results": summarise(rows)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    lines = ["# Executed trajectory duration: blended + TOPP-RA vs stop at every waypoint", "",
             f"`{command}`; commit {provenance['code']}; {provenance['machine']}; scales {SCALE} of the joint limits.", "",
             "| setup/planner @ max_deviation | solved | multi-segment | blend kept | median ratio (multi) | min ratio | "
             "sum s (exec / trapezoids) | max deviation rad | median (multi) / max time s |",
             "|---|---|---|---|---|---|---|---|---|"]
    for key, s in summary["results"].items():
        def f(x, fmt="{:.3f}"):
            return "-" if x is None else fmt.format(x)
        lines.append(f"| {key} | {s['solved']}/{s['trials']} | {s['multi_segment']} | {s['blended']} | "
                     f"{f(s['ratio_median_multi'])} | {f(s['ratio_min_multi'])} | {s['duration_sum']:.1f} / "
                     f"{s['trapezoid_sum']:.1f} | {s['deviation_max']:.3f} | {f(s['time_median_multi'], '{:.2f}')} / "
                     f"{s['time_max']:.2f} |")
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    return summary
