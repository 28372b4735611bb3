"""Pure perception functions: ZED-style detections -> boxes -> minimum enclosing sphere (no DDS here)."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pytest
from zed_msgs.msg import Object, ObjectsStamped

from vistamp_ros.ros.perception import (
    TRACKING_OK,
    TRACKING_SEARCHING,
    TRACKING_TERMINATE,
    NoUsableObject,
    box_corners,
    object_corners,
    objects_to_boxes,
    scan_objects,
    target_sphere_from_objects,
    zed_dimensions_to_half_extents,
)


def make_object(label="mug", confidence=80.0, state=TRACKING_OK, center=(0.5, 0.0, 0.8), whl=(0.08, 0.10, 0.08),
                yaw=0.3, corners="box", label_id=0, position=None, dims=None):
    """A vistamp_msgs/Object (the generated rclpy class, field-identical to zed_msgs/Object)."""
    obj = Object()
    obj.label = label
    obj.label_id = label_id
    obj.confidence = float(confidence)
    obj.tracking_state = state
    obj.tracking_available = True
    obj.position = np.asarray(center if position is None else position, dtype=np.float32)
    obj.dimensions_3d = np.asarray(whl if dims is None else dims, dtype=np.float32)
    if isinstance(corners, str):
        if corners == "box":
            pts = box_corners(center, zed_dimensions_to_half_extents(whl), yaw)
        elif corners == "zero":
            pts = np.zeros((8, 3))
        elif corners == "nan":
            pts = np.full((8, 3), np.nan)
        else:
            raise ValueError(corners)
    else:
        pts = np.asarray(corners)
    for k in range(8):
        obj.bounding_box_3d.corners[k].kp = pts[k].astype(np.float32)
    return obj


def make_msg(*objects, frame="world"):
    msg = ObjectsStamped()
    msg.header.frame_id = frame
    msg.objects = list(objects)
    return msg


def f32_corners(obj) -> np.ndarray:
    return np.array([c.kp for c in obj.bounding_box_3d.corners], dtype=np.float64)


# ---------------------------------------------------------------------------------------------------------------
# brute-force minimum enclosing ball: the smallest ball through 2..4 of the points that contains all of them


def _ball_through(pts: np.ndarray):
    p0 = pts[0]
    v = pts[1:] - p0
    gram = v @ v.T
    if abs(np.linalg.det(gram)) < 1e-18:
        return None
    lam = np.linalg.solve(gram, 0.5 * np.sum(v * v, axis=1))
    c = p0 + lam @ v
    return c, float(np.linalg.norm(c - p0))


def brute_force_mes(points: np.ndarray):
    best = None
    for k in (2, 3, 4):
        for idx in itertools.combinations(range(len(points)), k):
            ball = _ball_through(points[list(idx)])
            if ball is None:
                continue
            c, r = ball
            if best is not None and r >= best[1]:
                continue
            if np.all(np.linalg.norm(points - c, axis=1) <= r + 1e-9):
                best = (c, r)
    return best


# ---------------------------------------------------------------------------------------------------------------


def test_sphere_equals_brute_force_over_all_kept_corners():
    rng = np.random.default_rng(11)
    for trial in range(6):
        objs = []
        for i in range(2):
            center = np.array([0.5, 0.0, 0.8]) + rng.uniform(-0.15, 0.15, 3)
            whl = rng.uniform(0.05, 0.12, 3)
            objs.append(make_object(label=("mug", "pen_holder")[i], center=center, whl=whl,
                                    yaw=rng.uniform(-np.pi, np.pi), label_id=i))
        msg = make_msg(*objs)
        sphere = target_sphere_from_objects(msg)
        pts = np.concatenate([f32_corners(o) for o in objs])
        c, r = brute_force_mes(pts)
        np.testing.assert_allclose(sphere.center, c, atol=1e-7, err_msg=f"trial {trial}")
        assert sphere.radius == pytest.approx(r, abs=1e-9)
        # the kept boxes are exactly the message's corners (float32 -> float64), in message order
        boxes = objects_to_boxes(msg)
        assert [b.label for b in boxes] == ["mug", "pen_holder"]
        np.testing.assert_array_equal(np.concatenate([b.corners for b in boxes]), pts)


def test_label_filter_is_case_insensitive_and_empty_means_any():
    msg = make_msg(make_object("Mug"), make_object("person", center=(2.0, 0, 0.8)),
                   make_object("pen_holder", center=(0.6, 0.1, 0.8)))
    assert [b.label for b in objects_to_boxes(msg)] == ["Mug", "pen_holder"]
    assert [b.label for b in objects_to_boxes(msg, labels=["PERSON"])] == ["person"]
    assert len(objects_to_boxes(msg, labels=[])) == 3
    assert len(objects_to_boxes(msg, labels=None)) == 3
    scan = scan_objects(msg)
    assert [(r.index, r.reason) for r in scan.rejected] == [(1, "label")]


def test_confidence_threshold_is_inclusive():
    msg = make_msg(make_object(confidence=50.0), make_object("pen_holder", confidence=49.9))
    assert [b.label for b in objects_to_boxes(msg, min_confidence=50)] == ["mug"]
    assert len(objects_to_boxes(msg, min_confidence=0)) == 2
    with pytest.raises(NoUsableObject, match=r"confidence 50\.0 < 60"):
        target_sphere_from_objects(msg, min_confidence=60)


def test_tracking_states_default_ok_only_searching_on_request():
    msg = make_msg(make_object(state=TRACKING_OK), make_object("pen_holder", state=TRACKING_SEARCHING),
                   make_object("pen_holder", state=TRACKING_TERMINATE, label_id=5))
    assert [b.label for b in objects_to_boxes(msg)] == ["mug"]
    assert [b.label for b in objects_to_boxes(msg, allowed_tracking_states=[1, 2])] == ["mug", "pen_holder"]
    assert len(objects_to_boxes(msg, allowed_tracking_states=[])) == 3
    reasons = [r.detail for r in scan_objects(msg).rejected]
    assert "tracking_state 2 SEARCHING" in reasons[0] and "tracking_state 3 TERMINATE" in reasons[1]


def test_zero_or_nan_corners_fall_back_to_position_and_dimensions():
    center, whl = np.array([0.7, -0.2, 0.85]), np.array([0.07, 0.11, 0.06])
    for kind in ("zero", "nan"):
        obj = make_object(center=center, whl=whl, corners=kind)
        corners, from_dims = object_corners(obj)
        assert from_dims
        pos = np.asarray(obj.position, dtype=np.float64)
        half = zed_dimensions_to_half_extents(np.asarray(obj.dimensions_3d, dtype=np.float64))
        np.testing.assert_allclose(corners.min(axis=0), pos - half)
        np.testing.assert_allclose(corners.max(axis=0), pos + half)
        # ZED (width, height, length) in a Z-up X-forward frame: height is the z extent
        assert np.ptp(corners[:, 2]) == pytest.approx(whl[1], rel=1e-6)
        sphere = target_sphere_from_objects(make_msg(obj))
        np.testing.assert_allclose(sphere.center, pos, atol=1e-9)
        assert sphere.radius == pytest.approx(np.linalg.norm(half), rel=1e-9)
    # a degenerate box (all corners the same point) is not a box either
    corners, from_dims = object_corners(make_object(corners=np.tile([0.5, 0.0, 0.8], (8, 1))))
    assert from_dims
    # real corners are used as they are
    assert not object_corners(make_object())[1]


def test_no_usable_object_says_why():
    with pytest.raises(NoUsableObject, match="no objects"):
        target_sphere_from_objects(make_msg())
    with pytest.raises(NoUsableObject, match=r"2 rejected by label"):
        target_sphere_from_objects(make_msg(make_object("cup"), make_object("bottle")))
    with pytest.raises(NoUsableObject, match=r"rejected by confidence \(#0 'mug': confidence 10\.0 < 50\)"):
        target_sphere_from_objects(make_msg(make_object(confidence=10)))
    with pytest.raises(NoUsableObject, match=r"rejected by tracking .*SEARCHING"):
        target_sphere_from_objects(make_msg(make_object(state=TRACKING_SEARCHING)))
    with pytest.raises(NoUsableObject, match=r"corners are not finite, and position is not finite"):
        target_sphere_from_objects(make_msg(make_object(corners="nan", position=(np.nan, 0, 0))))
    with pytest.raises(NoUsableObject, match=r"corners are all zero, and dimensions_3d are not positive"):
        target_sphere_from_objects(make_msg(make_object(corners="zero", dims=(0, 0, 0))))
    with pytest.raises(NoUsableObject, match=r"confidence is not finite"):
        target_sphere_from_objects(make_msg(make_object(confidence=np.nan)))
    # mixed reasons are all listed
    with pytest.raises(NoUsableObject) as info:
        target_sphere_from_objects(make_msg(make_object("cup"), make_object(confidence=1),
                                            make_object(state=TRACKING_TERMINATE)))
    text = str(info.value)
    assert "0 of 3 objects kept" in text
    for word in ("label", "confidence", "tracking"):
        assert f"rejected by {word}" in text
    with pytest.raises(NoUsableObject, match="no 'objects'"):
        target_sphere_from_objects(SimpleNamespace(header=None))
    # one bad object does not spoil the good ones
    good = make_object(center=(0.5, 0.1, 0.8))
    sphere = target_sphere_from_objects(make_msg(make_object(corners="nan", position=(np.nan, 0, 0)), good))
    np.testing.assert_allclose(sphere.center, f32_corners(good).mean(axis=0), atol=1e-6)


def _zed_typestore():
    """A rosbags typestore with a foreign detection type: zed_msgs' field names in another package, the skeleton
    fields omitted."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    defs = {
        "acme_msgs/msg/Keypoint3D": "float32[3] kp\n",
        "acme_msgs/msg/BoundingBox3D": "acme_msgs/Keypoint3D[8] corners\n",
        "acme_msgs/msg/Object": (
            "string label\nint16 label_id\nstring sublabel\nfloat32 confidence\nfloat32[3] position\n"
            "float32[6] position_covariance\nfloat32[3] velocity\nbool tracking_available\nint8 tracking_state\n"
            "int8 action_state\nacme_msgs/BoundingBox3D bounding_box_3d\nfloat32[3] dimensions_3d\n"
        ),
        "acme_msgs/msg/ObjectsStamped": "std_msgs/Header header\nacme_msgs/Object[] objects\n",
    }
    typs = {}
    for name, text in defs.items():
        typs.update(get_types_from_msg(text, name))
    store.register(typs)
    return store


def test_duck_typing_any_message_with_zed_field_names():
    ours = make_msg(make_object(yaw=0.7), make_object("pen_holder", center=(0.65, 0.12, 0.81), label_id=1))
    expected = target_sphere_from_objects(ours)

    store = _zed_typestore()
    T = store.types
    f32 = np.float32

    def zed_obj(o):
        return T["acme_msgs/msg/Object"](
            label=o.label, label_id=o.label_id, sublabel="", confidence=f32(o.confidence),
            position=np.asarray(o.position, f32), position_covariance=np.zeros(6, f32),
            velocity=np.zeros(3, f32), tracking_available=True, tracking_state=o.tracking_state, action_state=0,
            bounding_box_3d=T["acme_msgs/msg/BoundingBox3D"](
                corners=[T["acme_msgs/msg/Keypoint3D"](kp=np.asarray(c.kp, f32)) for c in o.bounding_box_3d.corners]
            ),
            dimensions_3d=np.asarray(o.dimensions_3d, f32),
        )

    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id="world")
    zed = T["acme_msgs/msg/ObjectsStamped"](header=header, objects=[zed_obj(o) for o in ours.objects])
    # through CDR and back, as a bag reader would hand it over
    zed = store.deserialize_cdr(store.serialize_cdr(zed, "acme_msgs/msg/ObjectsStamped"), "acme_msgs/msg/ObjectsStamped")
    got = target_sphere_from_objects(zed)
    np.testing.assert_array_equal(got.center, expected.center)
    assert got.radius == expected.radius

    # and a plain namespace holding only the attributes the functions read
    def ns_obj(o):
        return SimpleNamespace(
            label=o.label, confidence=o.confidence, tracking_state=o.tracking_state,
            bounding_box_3d=SimpleNamespace(corners=[SimpleNamespace(kp=list(c.kp)) for c in o.bounding_box_3d.corners]),
            position=list(o.position), dimensions_3d=list(o.dimensions_3d),
        )

    plain = SimpleNamespace(objects=[ns_obj(o) for o in ours.objects])
    got = target_sphere_from_objects(plain)
    np.testing.assert_array_equal(got.center, expected.center)
    assert got.radius == expected.radius


def test_implausible_boxes_are_rejected_not_enclosed():
    """float32-max corners, a 5 m box: rejected with the reason; the sphere encloses only the plausible ones."""
    from vistamp_ros.ros.perception import scan_objects

    huge = make_object(center=(0.5, 0.0, 0.8), whl=(5.0, 5.0, 5.0), corners="zero")
    far = make_object(corners="zero", center=(float(np.finfo(np.float32).max),) * 3, whl=(0.1, 0.1, 0.1))
    scan = scan_objects(make_msg(make_object(), huge, far), labels=None)
    assert [k.index for k in scan.kept] == [0]
    assert [(r.index, r.reason) for r in scan.rejected] == [(1, "invalid"), (2, "invalid")]
    assert all("not a plausible detection" in r.detail for r in scan.rejected), scan.rejected
