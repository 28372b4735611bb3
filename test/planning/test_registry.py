"""The planner registry: one table, read by the session, the request parser, the benchmark."""

from __future__ import annotations

import dataclasses

from vistamp_ros.planning.registry import PLANNERS, is_roadmap_planner, planner_names, roadmap_planners
from vistamp_ros.planning.session import SessionOptions
from vistamp_ros.ros.requests import RequestConfig


def test_every_planner_has_its_options_and_structures():
    fields = {f.name for f in dataclasses.fields(SessionOptions)}
    for name, spec in PLANNERS.items():
        assert spec.name == name and spec.options_field in fields
        assert set(spec.prebuild) <= {"vi_tree", "vir_clusters"}
        assert spec.family in ("paper", "extension", "baseline", "peer")
    assert planner_names() == ("fov_prm", "fov_rrt", "fov_rrt_connect", "prm", "rrt", "vir", "ompl_rrtconnect",
                               "ompl_ours", "ompl_shell")
    assert roadmap_planners() == ("fov_prm", "prm", "vir")
    assert {n for n, s in PLANNERS.items() if s.family == "paper"} == {"fov_prm", "fov_rrt"}
    assert {n for n, s in PLANNERS.items() if s.family == "extension"} == {"fov_rrt_connect"}
    assert {n for n, s in PLANNERS.items() if s.family == "peer"} == {"ompl_rrtconnect", "ompl_ours", "ompl_shell"}


def test_readers_take_the_names_from_the_registry():
    assert RequestConfig(joint_names=("a",) * 6).planners == planner_names()
    assert is_roadmap_planner("prm@30") and is_roadmap_planner("vir") and not is_roadmap_planner("fov_rrt")
    assert not is_roadmap_planner("ompl_rrtconnect") and not is_roadmap_planner("ompl_ours~0.75")
