"""The impossibility proofs (feasibility.py): their bounds hold on the robots as they move, they refuse what no view
can solve, at once and with the number, and they never refuse a benchmark target."""

from __future__ import annotations

import time

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.planning.feasibility import apex_reach, check_feasible, free_fraction
from vistamp_ros.planning.status import Status
from vistamp_ros.robot.kinematics import flashlight_ray
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene
from vistamp_ros.scene.model import Scene
from vistamp_ros.scene.solids import SolidTester


@pytest.mark.parametrize("name", ["ur5_fixed", "ur5_mobile", "ur10e_mobile", "ur3e_fixed"])
def test_every_apex_the_robot_reaches_is_within_the_bound(name):
    robot = load_robot(name)
    reach = apex_reach(robot)
    assert reach is not None and 0.5 < reach.length < 2.0
    rng = np.random.default_rng(0)
    apexes = np.array([flashlight_ray(robot, q)[0] for q in robot.sample(rng, 3000)])
    assert max(reach.min_distance(a) for a in apexes) == 0.0  # reached apexes are never "out of reach"
    far = [reach.min_distance(a + 3.0 * rng.normal(size=3)) for a in apexes[:200]]
    assert max(far) > 0.0  # and the bound is not vacuous
    points = apexes[:50] + rng.normal(size=(50, 3))
    for p in points:  # max_distance bounds the distance to every reached apex, and not by far for a fixed arm
        assert np.linalg.norm(apexes - p, axis=1).max() <= reach.max_distance(p)
    if not robot.is_mobile:  # the fixed arm: a ball around the shoulder; the link offsets that partly cancel make
        pivot = np.array([reach.xy_lo[0], reach.xy_lo[1], reach.z])  # it ~0.3 m wider than the farthest apex
        assert 0.0 < reach.length - np.linalg.norm(apexes - pivot, axis=1).max() < 0.4


def test_free_fraction_counts_the_ball_outside_obstacles():
    scene = load_scene("tiny")
    solids = SolidTester(scene)
    lo, hi = (np.asarray(v, dtype=float) for v in scene.boxes[0])
    face_centre = np.array([hi[0], 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])])
    assert free_fraction(Sphere(face_centre, 0.05), solids) == pytest.approx(0.5, abs=0.02)  # half in the box
    assert free_fraction(Sphere(face_centre + [0.5, 0, 0], 0.05), solids) == 1.0


def test_a_target_mostly_inside_an_obstacle_is_refused_at_once_by_every_planner():
    from vistamp_ros.planning.registry import PLANNERS
    from vistamp_ros.planning.session import PlanningSession

    scene = load_scene("tiny")
    robot = load_robot(scene.default_robot)
    session = PlanningSession(robot, scene)
    lo, hi = (np.asarray(v, dtype=float) for v in scene.boxes[0])
    # centre just outside the box's face, 40 % of the ball behind it: at most 0.6 can be lit
    centre = np.array([hi[0] + 0.02, 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])])
    target = Sphere(centre, 0.08)
    free = free_fraction(target, SolidTester(scene))
    assert 0.5 < free < 0.73
    start = next(iter(scene.start_states.values())).q
    for planner in PLANNERS:
        t0 = time.perf_counter()
        result = session.plan(start, target, planner, 0.75, time_limit=60.0, seed=0)
        assert time.perf_counter() - t0 < 5.0, planner  # not the 60 s limit: nothing is searched or built
        assert result.status == Status.TARGET_NOT_VISIBLE, (planner, result.message)
        assert f"only {free:.2f} of the target lies outside obstacles" in result.message
        assert not result.stats.get("state_checks") and not result.stats.get("tree_nodes")  # nothing searched
    assert session._vi_tree is None and session._vir is None  # refused before anything was built


def test_a_target_beyond_reach_and_range_is_refused_with_its_distance():
    robot = load_robot("ur5_fixed")
    reach = apex_reach(robot)
    fov = FieldOfView.from_aperture_deg(10.0, 3.0)
    pivot = np.array([reach.xy_lo[0], reach.xy_lo[1], reach.z])
    nothing = SolidTester(Scene(name="empty", workspace_lo=np.full(3, -9.0), workspace_hi=np.full(3, 9.0)))
    near = Sphere(pivot + [reach.length + fov.range - 0.05, 0, 0], 0.1)  # its near side is in range: allowed
    assert check_feasible(robot, near, 0.75, 0.77, fov, nothing) is None
    far = Sphere(pivot + [reach.length + fov.range + 0.3, 0, 0], 0.1)
    verdict = check_feasible(robot, far, 0.75, 0.77, fov, nothing)
    assert verdict.status == Status.TARGET_OUT_OF_REACH and "nearest point is at least 3.20 m" in verdict.message


def test_a_narrow_beam_target_the_arm_cannot_stand_off_from_is_refused_and_no_configuration_sees_it():
    """UR3e, 10 deg beam, a ball of r = 0.15 m beside its shoulder: a beam holds 0.77 of it only from ~1.4 m, and no
    apex of the arm gets that far. Refused with the numbers; 4000 random configurations (occlusion ignored) confirm
    that none lights it, aimed at the ball or not. The same ball with a 40 deg beam is allowed (and lit)."""
    from vistamp_ros.geometry.primitives import Cone
    from vistamp_ros.visibility.fov import visible_fraction_exact
    from vistamp_ros.visibility.raycast import Occluder

    robot = load_robot("ur3e_fixed")
    reach = apex_reach(robot)
    empty = Scene(name="empty", workspace_lo=np.full(3, -9.0), workspace_hi=np.full(3, 9.0))
    nothing, occluder = SolidTester(empty), Occluder(empty)
    pivot = np.array([reach.xy_lo[0], reach.xy_lo[1], reach.z])
    target = Sphere(pivot + [0.2, 0.0, 0.2], 0.15)
    narrow, wide = FieldOfView.from_aperture_deg(10.0, 3.0), FieldOfView.from_aperture_deg(40.0, 3.0)
    t0 = time.perf_counter()
    verdict = check_feasible(robot, target, 0.75, 0.77, narrow, nothing)
    assert time.perf_counter() - t0 < 1.0
    assert verdict.status == Status.TARGET_OUT_OF_REACH and "10 deg beam lights 0.77" in verdict.message
    assert "only from 1.3" in verdict.message or "only from 1.4" in verdict.message
    assert check_feasible(robot, target, 0.75, 0.77, wide, nothing) is None
    rng = np.random.default_rng(1)
    best = {"narrow": 0.0, "wide": 0.0}
    for q in robot.sample(rng, 4000):
        apex, axis = flashlight_ray(robot, q)
        to_centre = (target.center - apex) / np.linalg.norm(target.center - apex)
        for name, fov in (("narrow", narrow), ("wide", wide)):
            for a in (axis, to_centre):  # the arm's own beam, and the best-aimed beam from its apex
                best[name] = max(best[name], visible_fraction_exact(Cone(apex, a, fov), target, occluder))
    assert best["narrow"] < 0.77 <= best["wide"]


@pytest.mark.parametrize("scene_name,n", [("double_room", 60), ("ur5_cell", 40)])
def test_no_benchmark_target_is_refused(scene_name, n):
    """The benchmark's targets (solved by some planner in docs/results) pass both checks."""
    from vistamp_ros.benchmark.problems import generate_cell_problems, generate_sim_problems
    from vistamp_ros.planning.world import World

    scene = load_scene(scene_name)
    robot = load_robot(scene.default_robot)
    if scene_name == "ur5_cell":
        trials = generate_cell_problems(robot, scene, n, seed=0).trials
    else:
        world = World(robot, scene)
        trials = generate_sim_problems(robot, scene, n, seed=0, fast=world.fast, exact=world.exact).trials
    solids = SolidTester(scene)
    refused = [t.target for t in trials if check_feasible(robot, t.target, 0.75, 0.77, robot.fov, solids)]
    assert refused == []
