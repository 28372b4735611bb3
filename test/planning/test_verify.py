"""The independent verifier: its reference visibility against an unculled brute force, and its verdicts."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning import verify
from vistamp_ros.robot.kinematics import flashlight_ray
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


def _unculled_fraction(apex, axis, fov, target, scene, unit):
    """The reference visible fraction with every obstacle of the scene tested (no bounding-box culling)."""
    points = target.center + target.radius * unit
    d = points - apex
    dist = np.linalg.norm(d, axis=1)
    cand = points[(dist <= fov.range) & (d @ axis >= np.cos(fov.half_angle) * dist)]
    if not len(cand):
        return 0.0
    blocked = verify._blocked_by_boxes(apex, cand, scene.boxes)
    blocked |= verify._blocked_by_spheres(apex, cand, scene.spheres)
    blocked |= verify._blocked_by_triangles(apex, cand, scene.all_triangles())
    return float(np.count_nonzero(~blocked)) / len(points)


@pytest.mark.parametrize("robot_name,scene_name", [("ur5_mobile", "double_room"), ("ur5_fixed", "ur5_cell")])
def test_culled_reference_fraction_equals_the_unculled_one(robot_name, scene_name):
    robot, scene = load_robot(robot_name), load_scene(scene_name)
    rng = np.random.default_rng(21)
    unit = verify.verification_samples(512)
    lo, hi = np.asarray(scene.workspace_lo), np.asarray(scene.workspace_hi)
    fractions = []
    for _ in range(60):
        center = rng.uniform(lo + 0.3, hi - 0.3)
        target = Sphere(center, float(rng.uniform(0.03, 0.2)))
        apex = center + rng.normal(size=3) * rng.uniform(0.3, 1.5)
        axis = center - apex + rng.normal(scale=0.1, size=3)
        axis /= np.linalg.norm(axis)
        got = verify.reference_visible_fraction(apex, axis, robot.fov, target, scene, unit)
        assert got == _unculled_fraction(apex, axis, robot.fov, target, scene, unit)
        fractions.append(got)
    fractions = np.array(fractions)
    assert np.any(fractions == 0.0) and np.any((fractions > 0.0) & (fractions < 1.0))


def test_verdicts_name_the_first_colliding_segment_and_the_limits():
    robot, scene = load_robot("ur5_mobile"), load_scene("double_room")
    exact = ExactChecker(robot, scene)
    home = np.array([0.0, -3.2, np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0, 0.0, 0.0])  # in the corridor, arm up
    assert exact.state_valid(home)
    apex, axis = flashlight_ray(robot, home)
    target = Sphere(apex + 1.0 * axis, 0.05)  # straight up the beam, 1 m away
    step = home.copy()
    step[0] += 0.3
    ok = verify.verify_plan(robot, scene, exact, np.array([step, home]), target, 0.5, robot.fov)
    assert ok.ok and not ok.goal_unseen, ok.message
    behind = Sphere(apex - 1.0 * axis, 0.05)  # the same distance behind the flashlight
    unseen = verify.verify_plan(robot, scene, exact, np.array([step, home]), behind, 0.5, robot.fov)
    assert not unseen.ok and unseen.goal_unseen and unseen.failed_segment == -1, unseen.message
    wall = home.copy()
    wall[1] = -1.5  # the base driven into the corridor's side wall
    assert not exact.state_valid(wall)
    bad = verify.verify_plan(robot, scene, exact, np.array([step, home, wall, home]), target, 0.5, robot.fov)
    assert not bad.ok and bad.failed_segment == 1 and "segment 1->2" in bad.message and not bad.goal_unseen
    for plan, part in ((np.array([wall, home]), "start"), (np.array([home, step, wall]), "goal"),
                       (wall[None], "start")):
        end = verify.verify_plan(robot, scene, exact, plan, target, 0.5, robot.fov)
        assert not end.ok and f"the {part} state collides" in end.message and end.failed_segment == -1
        assert not end.goal_unseen
    far = home.copy()
    far[3] = 7.0
    limits = verify.verify_plan(robot, scene, exact, np.array([home, far]), target, 0.5, robot.fov)
    assert not limits.ok and "outside" in limits.message and limits.failed_segment == -1


def test_verification_samples_are_fixed_and_read_only():
    a, b = verify.verification_samples(), verify.verification_samples()
    assert a is b and a.shape == (verify.VERIFY_POINTS, 3) and np.all(np.linalg.norm(a, axis=1) <= 1.0)
    with pytest.raises(ValueError):
        a[0, 0] = 2.0
