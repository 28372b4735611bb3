"""The dynamic-scene experiment's pieces (benchmark/dynamic.py): the obstacle sequence keeps every query
well-posed, and the summary's ratios are what the rows say."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.benchmark.dynamic import MAX_OBJECTS, PLANNER, obstacle_sequence, summarize


def test_every_change_keeps_the_next_query_well_posed():
    from vistamp_ros.benchmark.problems import generate_cell_problems
    from vistamp_ros.collision.exact import ExactChecker
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene
    from vistamp_ros.scene.objects import with_objects

    robot, scene = load_robot("ur5_fixed"), load_scene("ur5_cell")
    problems = generate_cell_problems(robot, scene, 6, seed=0).trials
    home = scene.start_states["home"].q
    paths = [np.stack([home, home + 0.3]) for _ in problems]  # a short motion the boxes are put on
    seq = obstacle_sequence(robot, scene, problems, paths, np.random.default_rng(3))
    again = obstacle_sequence(robot, scene, problems, paths, np.random.default_rng(3))
    assert [sorted(o) for o, _ in seq] == [sorted(o) for o, _ in again]  # same seed, same sequence
    assert seq[0] == ({}, [])
    for (objects, changes), trial in zip(seq[1:], problems[1:]):
        assert changes and len(objects) <= MAX_OBJECTS
        exact = ExactChecker(robot, with_objects(scene, objects))
        assert exact.state_valid(trial.start_for(PLANNER))
        for obj in objects.values():
            assert not obj.contains(trial.target.center[None])[0]


def test_summary_ratios_come_from_the_rows():
    rows = [{"setup": "s", "arm": arm, "query": q, "status": "SUCCESS", "planning_time": 0.1 * (q + 1)}
            for arm in ("static", "repaired", "rebuilt") for q in range(3)]
    for r in rows:
        if r["arm"] == "repaired" and r["query"] > 0:
            r.update(repair_time=0.01, world_time=0.2, invalid_nodes=10, nodes_at_change=100)
        if r["arm"] == "rebuilt":
            r.update(rebuild_time=1.0)
    rows[3]["status"] = "TIMED_OUT"  # the repaired arm's first query
    s = summarize(rows)["s"]
    assert s["changes"] == 2 and s["repaired"]["success_rate"] == pytest.approx(2 / 3)
    assert s["success_points_vs_static"] == pytest.approx(-100 / 3)
    assert s["median_roadmap_repair_over_rebuild"] == pytest.approx(0.01)
    assert s["median_repair_over_rebuild"] == pytest.approx(0.21 / 1.2)
    assert s["invalid_node_share"] == pytest.approx(0.1)
