"""A target that is itself a runtime object (a detected mug): the object collides but does not hide the target
(``PlanningSession.own_objects``); a neighbouring object still occludes; the VI-tree stays the loaded scene's."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.planning.algorithms.vi_tree import VITreeOptions
from vistamp_ros.planning.session import PlanningSession, SessionOptions
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import reference_visible_fraction, verify_plan
from vistamp_ros.robot.kinematics import flashlight_ray
from vistamp_ros.robot.model import load_robot
from vistamp_ros.ros.perception import box_corners
from vistamp_ros.scene.loader import load_scene
from vistamp_ros.scene.objects import box_object

FAST_TREE = VITreeOptions(n_samples=300, min_side=0.3)


@pytest.fixture(scope="module")
def cell():
    scene = load_scene("ur5_cell")
    session = PlanningSession(load_robot("ur5_fixed"), scene, options=SessionOptions(vi_tree=FAST_TREE))
    region = next(iter(scene.target_regions.values()))
    centre = 0.5 * (region.lo + region.hi)
    centre[2] = region.lo[2] + 0.05  # a 10 cm mug standing on the table
    return session, scene.start_states["home"].q, centre


def test_the_target_object_collides_but_does_not_hide_its_own_target(cell):
    session, start, centre = cell
    tree_before = session.vi_tree()
    size = np.array([0.08, 0.08, 0.10])
    mug = box_object("mug", size, centre)
    bottle = box_object("bottle", (0.06, 0.06, 0.2), centre + np.array([0.0, 0.16, 0.05]))
    session.set_objects({"mug": mug, "bottle": bottle})
    assert session.vi_tree() is tree_before  # the tree is the loaded scene's: kept across the change
    target = minimum_enclosing_sphere(box_corners(centre, size / 2))
    assert session.own_objects(target) == ("mug",)  # the bottle does not contain the centre: it occludes
    result = session.plan(start, target, "fov_prm", 0.75, 30.0, seed=2)
    assert result.status == Status.SUCCESS, result.message
    assert result.stats["target_objects"] == ("mug",)
    seen = session.sight(("mug",)).scene  # the world's scene less the mug, for the target's visibility only
    verdict = verify_plan(session.robot, seen, session.world.exact, result.path, target, 0.75, session.fov)
    assert verdict.ok, verdict.message  # collisions checked with the mug (and the bottle) in the world
    apex, axis = flashlight_ray(session.robot, result.goal)
    with_mug = reference_visible_fraction(apex, axis, session.fov, target, session.scene)
    assert with_mug < 0.75 <= reference_visible_fraction(apex, axis, session.fov, target, seen)  # the rule mattered
    with_nothing = reference_visible_fraction(apex, axis, session.fov, target, session.base_scene)
    assert reference_visible_fraction(apex, axis, session.fov, target, seen) <= with_nothing + 1e-12


def test_named_target_objects_and_target_in_collision(cell):
    session, start, centre = cell
    mug = box_object("mug", (0.08, 0.08, 0.10), centre)
    session.set_objects({"mug": mug})
    beside = minimum_enclosing_sphere(np.concatenate([box_corners(centre, np.array([0.04, 0.04, 0.05])),
                                                      box_corners(centre + [0.0, 0.2, 0.0], np.full(3, 0.03))]))
    assert not mug.contains(beside.center[None])[0]
    assert session.own_objects(beside) == ()
    assert session.own_objects(beside, ("mug", "not-there")) == ("mug",)  # named; unknown ids are ignored
    # a centre inside a runtime object is the object's own target, never TARGET_IN_COLLISION; inside the loaded
    # scene's obstacles it still is
    table_point = np.asarray(session.base_scene.boxes[0]).mean(axis=0)
    assert session.plan(start, type(beside)(table_point, 0.05), "fov_rrt", 0.75, 5.0).status == \
        Status.TARGET_IN_COLLISION
    assert session.plan(start, type(beside)(centre, 0.06), "fov_rrt", 0.75, 0.5).status != Status.TARGET_IN_COLLISION
