"""Benchmark variants (ablations.py): each changes only the options it names; ``/cold`` gives a roadmap planner a
fresh roadmap per trial; unknown names stop the CLI before anything runs; ``--same-starts`` pairs the starts."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vistamp_ros.benchmark.ablations import ABLATIONS, is_cold, session_options, split_variant
from vistamp_ros.benchmark.cli import main
from vistamp_ros.planning.registry import PLANNERS, is_roadmap_planner
from vistamp_ros.planning.session import SessionOptions

TINY = ["--experiment", "sim", "--sim-scene", "tiny", "--time-limit", "3", "--no-progress", "--workers", "1"]


def test_names_split_into_planner_and_variant():
    assert split_variant("fov_prm/paper@30") == ("fov_prm", "paper")
    assert split_variant("prm@30") == ("prm", None)
    assert is_cold("fov_prm/cold") and not is_cold("fov_prm/paper")
    assert is_roadmap_planner("fov_prm/cold") and not is_roadmap_planner("fov_rrt/paper")
    assert all(a.planner in PLANNERS for a in ABLATIONS.values())


def test_each_variant_changes_only_its_own_planners_options():
    base = SessionOptions()
    for name, ablation in ABLATIONS.items():
        changed = session_options(name)
        assert changed != base, name
        for field in ("fov_prm", "fov_rrt", "fov_rrt_connect", "prm", "rrt", "vir"):
            if field != ablation.planner:
                assert getattr(changed, field) == getattr(base, field), (name, field)
    paper = session_options("fov_prm/paper").fov_prm
    assert paper.start_goal is None and paper.roadmap.direct_connect is None and paper.roadmap.stow_slice is None
    assert session_options("fov_prm/min_side_0.1").vi_tree.min_side == 0.1
    assert session_options("fov_rrt/paper").fov_rrt.glance is None
    assert session_options("fov_rrt_connect/no_shell").fov_rrt_connect.shell_goals is None
    assert session_options("fov_prm/cold") == base and session_options("fov_rrt") == base


def _differing(a, b, fields) -> set[str]:
    return {f for f in fields if getattr(a, f) != getattr(b, f)}


def test_each_alone_variant_is_the_papers_algorithm_plus_one_extension_at_its_default():
    base = SessionOptions()
    prm_paper, rrt_paper = session_options("fov_prm/paper").fov_prm, session_options("fov_rrt/paper").fov_rrt
    prm_top, roadmap_fields = ("start_goal", "shell_goals"), ("stow_slice", "retraction", "reachable_bases",
                                                               "direct_connect")
    alone = [n for n in ABLATIONS if "/only_" in n]
    assert len(alone) == 9
    for name in alone:
        field = name.split("/only_")[1]
        if name.startswith("fov_prm/"):
            got = session_options(name).fov_prm
            changed = _differing(got, prm_paper, prm_top) | _differing(got.roadmap, prm_paper.roadmap,
                                                                         roadmap_fields)
            (one,) = changed
            assert field in one, name  # only_shell -> shell_goals, only_direct -> direct_connect
            source = base.fov_prm if one in prm_top else base.fov_prm.roadmap
            target = got if one in prm_top else got.roadmap
            assert getattr(target, one) == getattr(source, one) is not None, name
        else:
            got = session_options(name).fov_rrt
            (one,) = _differing(got, rrt_paper, ("glance", "greedy", "start_arm_share"))
            assert one.startswith(field), name
            assert getattr(got, one) == getattr(base.fov_rrt, one), name


def test_an_unknown_variant_is_named_with_the_known_ones():
    with pytest.raises(ValueError, match="unknown benchmark variant 'fov_prm/nope'.*fov_prm/paper"):
        session_options("fov_prm/nope")
    for bad in ("fov_prm/nope", "no_such_planner"):
        with pytest.raises(SystemExit, match="unknown"):
            main(TINY + ["--planners", bad, "--trials", "1", "--out", "/nonexistent/never"])


def test_cold_gives_a_fresh_roadmap_per_trial_and_warm_keeps_it():
    from vistamp_ros.benchmark.problems import generate_sim_problems
    from vistamp_ros.benchmark.worker import Task, _plan_one, _session
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    scene = load_scene("tiny")
    robot = load_robot(scene.default_robot)
    trials = generate_sim_problems(robot, scene, 2, 0).trials
    for name, fresh in (("prm/cold", True), ("prm", False)):
        task = Task("sim", name, scene.default_robot, "tiny", "", [0, 1], 2.0, 0.75, 0)
        session = _session(task)
        seen = []
        for trial in trials:
            _plan_one(task, session, trial, trial.start_for(name))
            seen.append(session.roadmaps["prm"])
        assert (seen[0] is not seen[1]) == fresh, name


def test_same_starts_gives_every_planner_the_same_start(tmp_path):
    for flag, out in (([], tmp_path / "protocol"), (["--same-starts"], tmp_path / "same")):
        assert main(TINY + ["--planners", "fov_rrt,prm", "--trials", "2", "--out", str(out), *flag]) == 0
        recs = [json.loads(x) for x in (out / "trials.jsonl").read_text().splitlines()]
        by = {(r["planner"], r["trial"]): np.array(r["start"]) for r in recs}
        same = all(np.array_equal(by["fov_rrt", i], by["prm", i]) for i in (0, 1))
        assert same == bool(flag)
        assert json.loads((out / "run.json").read_text())["same_starts"] == bool(flag)
        assert ("every planner the same start" in (out / "summary.md").read_text()) == bool(flag)


def test_paper_runs_fov_prm_with_the_papers_vi_tree():
    from vistamp_ros.benchmark.cli import build_config, parse_args

    argv = ["--paper", "--planners", "fov_prm,fov_rrt,prm@30"]
    cfg = build_config(parse_args(argv), argv)
    sim = next(e for e in cfg.experiments if e.name == "sim")
    assert sim.planners == ["fov_prm/min_side_0.1", "fov_rrt", "prm@30"] and sim.time_limit == 120.0
    assert session_options(sim.planners[0]).vi_tree.min_side == 0.1
