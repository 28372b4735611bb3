"""zed_msgs (msg_defs/zed_msgs: ObjectsStamped and its parts from stereolabs/zed-ros2-interfaces tag 5.3.0) as built
and installed: the checked-in definitions are the release's byte for byte (git blob ids of the tag, the reference
this test holds), and the generated classes have exactly the release's fields, so the type (and its hash) is the
one a real ZED camera node publishes on ~/obj_det/objects."""

from __future__ import annotations

from pathlib import Path

import pytest
from zed_msgs.msg import (
    BoundingBox2Df,
    BoundingBox2Di,
    BoundingBox3D,
    Keypoint2Df,
    Keypoint2Di,
    Keypoint3D,
    Object,
    ObjectsStamped,
    Skeleton2D,
    Skeleton3D,
)

PKG = Path(__file__).resolve().parents[2] / "msg_defs" / "zed_msgs"

# `git rev-parse 5.3.0:msg/<Name>.msg` in stereolabs/zed-ros2-interfaces (tag 5.3.0 = commit e970087)
UPSTREAM_BLOBS = {
    "msg/BoundingBox2Df.msg": "f34ff92e3047fadc15ceee69fadcba4f2ad2bc83",
    "msg/BoundingBox2Di.msg": "ab66a036173a1c8d9520c9ef828e847c982381af",
    "msg/BoundingBox3D.msg": "83e0c24ee212ba7ecfe6160209db56a2ac22df5a",
    "msg/Keypoint2Df.msg": "dbadcaf2ea32760a15f67127984bdb9f5d6a3501",
    "msg/Keypoint2Di.msg": "16a8348d46196bce77c41544790dfbe47f34695c",
    "msg/Keypoint3D.msg": "aa21f09fccb7b7f3370cfd9eb974b2cf14643b9c",
    "msg/Object.msg": "df51009a844bf4955845b6e9883f8a36472afeaf",
    "msg/ObjectsStamped.msg": "0c820d9bd371cf9ca21aee9557b8b7cf3085119e",
    "msg/Skeleton2D.msg": "2faa88362c71b56b47f82714ac58381faa1df1e2",
    "msg/Skeleton3D.msg": "c352f93ae7bcb84625077d19e74a7d322b8910c1",
}

# zed_msgs 5.3.0 as rosidl's Python generator spells it (float32 -> float, T[] -> sequence<pkg/T>).
LAYOUT = {
    ObjectsStamped: {"header": "std_msgs/Header", "objects": "sequence<zed_msgs/Object>"},
    Object: {
        "label": "string",
        "label_id": "int16",
        "sublabel": "string",
        "confidence": "float",
        "position": "float[3]",
        "position_covariance": "float[6]",
        "velocity": "float[3]",
        "tracking_available": "boolean",
        "tracking_state": "int8",
        "action_state": "int8",
        "bounding_box_2d": "zed_msgs/BoundingBox2Di",
        "bounding_box_3d": "zed_msgs/BoundingBox3D",
        "dimensions_3d": "float[3]",
        "skeleton_available": "boolean",
        "body_format": "int8",
        "head_bounding_box_2d": "zed_msgs/BoundingBox2Df",
        "head_bounding_box_3d": "zed_msgs/BoundingBox3D",
        "head_position": "float[3]",
        "skeleton_2d": "zed_msgs/Skeleton2D",
        "skeleton_3d": "zed_msgs/Skeleton3D",
    },
    BoundingBox2Di: {"corners": "zed_msgs/Keypoint2Di[4]"},
    BoundingBox2Df: {"corners": "zed_msgs/Keypoint2Df[4]"},
    BoundingBox3D: {"corners": "zed_msgs/Keypoint3D[8]"},
    Keypoint2Di: {"kp": "uint32[2]"},
    Keypoint2Df: {"kp": "float[2]"},
    Keypoint3D: {"kp": "float[3]"},
    Skeleton2D: {"keypoints": "zed_msgs/Keypoint2Df[70]"},
    Skeleton3D: {"keypoints": "zed_msgs/Keypoint3D[70]"},
}



@pytest.mark.parametrize("name", sorted(UPSTREAM_BLOBS))
def test_the_definitions_are_the_release_files(name, git_blob_id):
    assert git_blob_id(PKG / name) == UPSTREAM_BLOBS[name], f"{name} differs from zed-ros2-interfaces 5.3.0"


def test_every_built_message_is_a_release_file():
    built = {f"msg/{p.name}" for p in (PKG / "msg").glob("*.msg")}
    assert built == set(UPSTREAM_BLOBS)
    cmake = (PKG / "CMakeLists.txt").read_text()
    assert all(f'"{name}"' in cmake for name in UPSTREAM_BLOBS)


@pytest.mark.parametrize("cls", list(LAYOUT), ids=lambda c: c.__name__)
def test_generated_layout_is_the_releases(cls):
    assert cls.get_fields_and_field_types() == LAYOUT[cls]


def test_objects_stamped_serialization_round_trip():
    from rclpy.serialization import deserialize_message, serialize_message

    obj = Object(label="Person", label_id=3, confidence=87.5, tracking_state=1, tracking_available=True)
    obj.position[:] = [1.0, -2.0, 0.5]
    obj.bounding_box_3d.corners[6].kp[:] = [0.25, 0.5, 0.75]
    obj.bounding_box_2d.corners[2].kp[:] = [640, 360]
    msg = ObjectsStamped(objects=[obj, Object(label="Bottle")])
    msg.header.frame_id = "zed_left_camera_frame"
    back = deserialize_message(serialize_message(msg), ObjectsStamped)
    assert back == msg
    assert back.objects[0].bounding_box_2d.corners[2].kp.tolist() == [640, 360]
    assert back.objects[1].label == "Bottle"
