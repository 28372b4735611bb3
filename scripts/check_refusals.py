"""Do the feasibility proofs (planning/feasibility.py) ever refuse a target some planner solved? (issue 21 item 2)

Every distinct (scene, robot, beam, target, alpha) of the committed benchmark trials (docs/results/*/trials.jsonl and
one level below) is put through `check_feasible` with the planners' acceptance threshold; the refusals are listed
with whether any planner solved that target.

    .venv/bin/python scripts/check_refusals.py      # -> a summary line per results directory, then the totals
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.planning.feasibility import check_feasible
from vistamp_ros.planning.goal_test import GoalTest
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene
from vistamp_ros.scene.solids import SolidTester

ROOT = Path(__file__).resolve().parents[1] / "docs" / "results"


def main() -> int:
    trials: dict[tuple, list[bool]] = {}
    for path in sorted(ROOT.glob("*/trials.jsonl")) + sorted(ROOT.glob("*/*/trials.jsonl")):
        for line in path.read_text().splitlines():
            d = json.loads(line)
            if "target" not in d or "robot" not in d:
                continue
            aperture = d["planner"].split("@")[1] if "@" in d["planner"] else ""
            key = (d["scene"], d["robot"], aperture, tuple(np.round(d["target"]["center"], 9)),
                   round(d["target"]["radius"], 9), d.get("alpha", 0.75))
            trials.setdefault(key, []).append(d.get("status") == "SUCCESS")
    scenes, robots = {}, {}
    refused = refused_solved = 0
    margin = next(f.default for f in dataclasses.fields(GoalTest) if f.name == "accept_margin")
    for (scene_name, robot_name, aperture, center, radius, alpha), solved in sorted(trials.items()):
        scene = scenes[scene_name] if scene_name in scenes else scenes.setdefault(scene_name, load_scene(scene_name))
        robot = robots[robot_name] if robot_name in robots else robots.setdefault(robot_name, load_robot(robot_name))
        fov = robot.fov if not aperture else FieldOfView.from_aperture_deg(float(aperture), robot.fov.range)
        solids = scenes[(scene_name, 1)] if (scene_name, 1) in scenes else scenes.setdefault((scene_name, 1), SolidTester(scene))
        verdict = check_feasible(robot, Sphere(np.array(center), radius), alpha, min(1.0, alpha + margin), fov, solids)
        if verdict is not None:
            refused += 1
            refused_solved += any(solved)
            print(f"refused {scene_name}/{robot_name}{'@' + aperture if aperture else ''} target {center} r {radius}: "
                  f"{verdict.status.name}; solved by a planner: {any(solved)}")
    print(f"{len(trials)} distinct targets; {refused} refused; {refused_solved} refused although a planner solved it")
    return 1 if refused_solved else 0


if __name__ == "__main__":
    sys.exit(main())
