"""Runtime collision objects (scene/objects.py) become scene geometry that the checkers and the occluder see."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.scene.loader import load_scene
from vistamp_ros.scene.objects import CollisionObject, Shape, cylinder_mesh, with_objects
from vistamp_ros.scene.solids import SolidTester
from vistamp_ros.visibility.raycast import Occluder


def _pose(xyz, yaw=0.0):
    c, s = np.cos(yaw), np.sin(yaw)
    pose = np.eye(4)
    pose[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    pose[:3, 3] = xyz
    return pose


@pytest.fixture(scope="module")
def scene():
    return load_scene("ur5_cell")


def test_each_shape_kind_is_solid_where_it_stands(scene):
    objects = {
        "crate": CollisionObject("crate", (Shape("box", (0.2, 0.2, 0.2), _pose([0.5, 0.5, 1.5])),)),
        "tilted": CollisionObject("tilted", (Shape("box", (0.4, 0.05, 0.05), _pose([-0.5, 0.5, 1.5], 0.6)),)),
        "ball": CollisionObject("ball", (Shape("sphere", (0.1,), _pose([0.0, 0.8, 1.5])),)),
        "can": CollisionObject("can", (Shape("cylinder", (0.3, 0.05), _pose([0.3, -0.5, 1.5])),)),
    }
    out = with_objects(scene, objects)
    assert len(out.boxes) == len(scene.boxes) + 1 and len(out.spheres) == len(scene.spheres) + 1
    assert len(out.meshes) == len(scene.meshes) + 2  # the rotated box and the cylinder
    assert out.content_hash() != scene.content_hash()
    solids = SolidTester(out)
    inside = np.array([[0.55, 0.45, 1.55], [-0.5, 0.5, 1.5], [-0.5 + 0.15 * np.cos(0.6), 0.5 + 0.15 * np.sin(0.6), 1.5],
                       [0.0, 0.8, 1.58], [0.3, -0.5, 1.64], [0.348, -0.5, 1.5]])
    outside = np.array([[0.65, 0.5, 1.5], [-0.5 + 0.15 * np.cos(0.6 + 0.4), 0.5 + 0.15 * np.sin(1.0), 1.5],
                        [0.0, 0.8, 1.62], [0.3, -0.5, 1.7], [0.36, -0.5, 1.5]])
    assert solids.contains(inside).all() and not solids.contains(outside).any()
    assert not SolidTester(scene).contains(inside).any()  # the loaded scene is untouched
    # the objects occlude: a ray through the crate is blocked in the new scene only
    a, b = np.array([[0.5, 0.0, 1.5]]), np.array([[0.5, 1.0, 1.5]])
    assert not Occluder(out).segments_clear(a, b)[0] and Occluder(scene).segments_clear(a, b)[0]


def test_the_result_does_not_depend_on_the_order_of_the_objects(scene):
    a = CollisionObject("a", (Shape("sphere", (0.1,), _pose([0.0, 0.8, 1.5])),))
    b = CollisionObject("b", (Shape("box", (0.1, 0.1, 0.1), _pose([0.5, 0.5, 1.5])),))
    assert with_objects(scene, {"a": a, "b": b}).content_hash() == with_objects(scene, {"b": b, "a": a}).content_hash()


def test_cylinder_prism_contains_the_cylinder():
    v, f = cylinder_mesh(0.05, 0.3)
    r = np.linalg.norm(v[:, :2], axis=1)
    assert np.all(r[:-2] > 0.05) and f.max() == len(v) - 1 and len(f) == 4 * 24
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    assert np.all(np.unique(edges, axis=0, return_counts=True)[1] == 2)  # closed: every edge in two faces


@pytest.mark.parametrize("bad, match", [
    (dict(kind="cone", dimensions=(1.0,)), "kind"),
    (dict(kind="box", dimensions=(0.1, 0.1)), "3 finite dimensions"),
    (dict(kind="sphere", dimensions=(-0.1,)), "dimensions > 0"),
    (dict(kind="box", dimensions=(0.1, 0.1, 0.1), pose=np.diag([1.0, 1.0, -1.0, 1.0])), "rotation"),
    (dict(kind="mesh", vertices=np.zeros((3, 3)), faces=np.zeros((1, 3), int)), "mesh needs"),
])
def test_bad_shapes_are_refused_with_the_reason(bad, match):
    with pytest.raises(ValueError, match=match):
        Shape(**bad)
    with pytest.raises(ValueError, match="no shapes"):
        CollisionObject("x", ())


def test_object_pose_places_its_shapes_and_contains_agrees_with_the_solids(scene):
    rng = np.random.default_rng(3)
    shapes = (Shape("box", (0.2, 0.1, 0.3), _pose([0.1, 0.0, 0.0], 0.4)), Shape("sphere", (0.08,), _pose([-0.2, 0, 0])),
              Shape("cylinder", (0.25, 0.06), _pose([0.0, 0.2, 0.0])))
    obj = CollisionObject("thing", shapes, _pose([0.4, -0.3, 1.2], 1.1))
    solids = SolidTester(with_objects(scene, {"thing": obj}))
    points = obj.pose[:3, 3] + rng.uniform(-0.35, 0.35, size=(4000, 3))
    inside = obj.contains(points)
    assert inside.sum() > 50  # ~3 % of the cube about the object
    # the prism circumscribes the cylinder, so the solids may hold a sliver more than contains() does
    assert np.all(solids.contains(points[inside]))
    assert np.mean(solids.contains(points[~inside])) < 0.01


def test_moveit_operations_add_remove_append_move():
    from vistamp_ros.scene.objects import ADD, APPEND, MOVE, REMOVE, ObjectChange, apply_change, same_object

    box = (Shape("box", (0.1, 0.1, 0.1)),)
    ball = (Shape("sphere", (0.05,), _pose([0.0, 0.0, 0.2])),)
    objs = apply_change({}, ObjectChange(ADD, "a", box, _pose([1.0, 0.0, 0.5])))
    again = apply_change(objs, ObjectChange(ADD, "a", box, _pose([1.0, 0.0, 0.5])))
    assert same_object(objs["a"], again["a"]) and again is not objs  # ADD replaces
    moved = apply_change(objs, ObjectChange(MOVE, "a", (), _pose([2.0, 0.0, 0.5], 0.3)))
    assert moved["a"].shapes == objs["a"].shapes and np.allclose(moved["a"].pose[:3, 3], [2.0, 0.0, 0.5])
    assert not same_object(moved["a"], objs["a"]) and np.allclose(objs["a"].pose[:3, 3], [1.0, 0.0, 0.5])
    # APPEND to an existing object: the new shape keeps its place in the planning frame
    grown = apply_change(moved, ObjectChange(APPEND, "a", ball, _pose([2.0, 0.0, 0.5])))
    assert len(grown["a"].shapes) == 2
    placed = grown["a"].placed_shapes()[1][1]
    np.testing.assert_allclose(placed[:3, 3], [2.0, 0.0, 0.7], atol=1e-12)
    assert grown["a"].contains(np.array([[2.0, 0.0, 0.7]]))[0]
    created = apply_change({}, ObjectChange(APPEND, "b", ball))  # APPEND of a missing object adds it
    assert list(created) == ["b"]
    assert apply_change(grown, ObjectChange(REMOVE, "a")) == {}
    assert apply_change({**grown, **created}, ObjectChange(REMOVE, "")) == {}  # an empty id: all
    for change, match in ((ObjectChange(REMOVE, "zz"), "REMOVE of object 'zz': no such object"),
                          (ObjectChange(MOVE, "zz"), "MOVE of object 'zz': no such object"),
                          (ObjectChange(MOVE, "a", box), "must not carry shapes"),
                          (ObjectChange(7, "a", box), "operation 7")):
        with pytest.raises(ValueError, match=match):
            apply_change(grown, change)
    assert len(grown["a"].shapes) == 2  # a refused change leaves the input as it was
