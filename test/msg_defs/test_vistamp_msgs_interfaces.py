"""vistamp_msgs as built and installed: result codes equal to vistamp_ros.planning.status.Status one-to-one, and
the field layout of every interface (the ZED-style ones field for field as zed_msgs)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from vistamp_msgs.msg import (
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
    TargetSphere,
)
from vistamp_msgs.srv import PlanToIlluminate

from vistamp_ros.planning.status import Status

SRV_SOURCE = Path(__file__).resolve().parents[2] / "msg_defs" / "vistamp_msgs" / "srv" / "PlanToIlluminate.srv"


def _generated_constants(cls) -> dict[str, int]:
    meta = type(cls)
    return dict(getattr(meta, f"_{meta.__name__}__constants"))


def _source_constants(text: str) -> dict[str, int]:
    out = {}
    for line in text.splitlines():
        m = re.match(r"^\s*int32\s+([A-Z][A-Z0-9_]*)\s*=\s*(-?\d+)\s*(#.*)?$", line)
        if m:
            assert m.group(1) not in out, f"constant {m.group(1)} defined twice in {SRV_SOURCE}"
            out[m.group(1)] = int(m.group(2))
    return out


STATUS = {s.name: int(s.value) for s in Status}


def test_generated_response_constants_equal_status_one_to_one():
    got = _generated_constants(PlanToIlluminate.Response)
    assert got == STATUS, (
        f"PlanToIlluminate.Response constants drifted from Status: only in srv {sorted(set(got) - set(STATUS))}, "
        f"only in Status {sorted(set(STATUS) - set(got))}, "
        f"different {[(k, got[k], STATUS[k]) for k in set(got) & set(STATUS) if got[k] != STATUS[k]]}"
    )
    for name, value in STATUS.items():  # also through the public attribute
        assert getattr(PlanToIlluminate.Response, name) == value


def test_source_srv_constants_equal_status_one_to_one():
    # Catches an edit of the .srv that was not rebuilt yet, as well as an edit of status.py.
    assert _source_constants(SRV_SOURCE.read_text()) == STATUS


def test_status_values_unique_and_constants_only_in_response():
    assert len(set(STATUS.values())) == len(STATUS)
    assert _generated_constants(PlanToIlluminate.Request) == {}


def test_plan_to_illuminate_fields():
    assert PlanToIlluminate.Request.get_fields_and_field_types() == {
        "target": "vistamp_msgs/TargetSphere",
        "target_cloud": "sensor_msgs/PointCloud2",
        "start_state": "sensor_msgs/JointState",
        "planner": "string",
        "min_visible_fraction": "double",
        "time_limit": "double",
        "execute": "boolean",
        "seed": "int64",
    }
    assert PlanToIlluminate.Response.get_fields_and_field_types() == {
        "result_code": "int32",
        "message": "string",
        "trajectory": "trajectory_msgs/JointTrajectory",
        "goal_state": "sensor_msgs/JointState",
        "visible_fraction": "double",
        "planning_time": "double",
        "path_length": "double",
        "planner": "string",
        "roadmap_nodes": "uint32",
        "roadmap_edges": "uint32",
        "roadmap_components": "uint32",
        "planned_target": "vistamp_msgs/TargetSphere",
        "trajectory_method": "string",
        "execution_time": "double",
    }


def test_target_sphere_fields():
    assert TargetSphere.get_fields_and_field_types() == {
        "header": "std_msgs/Header",
        "center": "geometry_msgs/Point",
        "radius": "double",
        "object_ids": "sequence<string>",
    }


# zed_msgs (stereolabs/zed-ros2-interfaces, 4.2.5+) with the package name replaced: rosidl spells float32 "float".
ZED_LAYOUT = {
    ObjectsStamped: {"header": "std_msgs/Header", "objects": "sequence<vistamp_msgs/Object>"},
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
        "bounding_box_2d": "vistamp_msgs/BoundingBox2Di",
        "bounding_box_3d": "vistamp_msgs/BoundingBox3D",
        "dimensions_3d": "float[3]",
        "skeleton_available": "boolean",
        "body_format": "int8",
        "head_bounding_box_2d": "vistamp_msgs/BoundingBox2Df",
        "head_bounding_box_3d": "vistamp_msgs/BoundingBox3D",
        "head_position": "float[3]",
        "skeleton_2d": "vistamp_msgs/Skeleton2D",
        "skeleton_3d": "vistamp_msgs/Skeleton3D",
        "skeleton_keypoint_confidence": "float[70]",
    },
    BoundingBox2Di: {"corners": "vistamp_msgs/Keypoint2Di[4]"},
    BoundingBox2Df: {"corners": "vistamp_msgs/Keypoint2Df[4]"},
    BoundingBox3D: {"corners": "vistamp_msgs/Keypoint3D[8]"},
    Keypoint2Di: {"kp": "uint32[2]"},
    Keypoint2Df: {"kp": "float[2]"},
    Keypoint3D: {"kp": "float[3]"},
    Skeleton2D: {"keypoints": "vistamp_msgs/Keypoint2Df[70]"},
    Skeleton3D: {"keypoints": "vistamp_msgs/Keypoint3D[70]"},
}


@pytest.mark.parametrize("cls", list(ZED_LAYOUT), ids=lambda c: c.__name__)
def test_zed_style_layout(cls):
    assert cls.get_fields_and_field_types() == ZED_LAYOUT[cls]


def test_object_tracking_states_documented():
    text = (SRV_SOURCE.parents[1] / "msg" / "Object.msg").read_text()
    for line in ("0 -> OFF", "1 -> OK", "2 -> SEARCHING", "3 -> TERMINATE"):
        assert line in text


def test_objects_stamped_serialization_round_trip():
    from rclpy.serialization import deserialize_message, serialize_message

    obj = Object(label="Person", label_id=3, confidence=87.5, tracking_state=1, tracking_available=True)
    obj.position[:] = [1.0, -2.0, 0.5]
    obj.bounding_box_3d.corners[6].kp[:] = [0.25, 0.5, 0.75]
    obj.bounding_box_2d.corners[2].kp[:] = [640, 360]
    obj.skeleton_keypoint_confidence[69] = 0.5
    msg = ObjectsStamped(objects=[obj, Object(label="Bottle")])
    msg.header.frame_id = "zed_left_camera_frame"
    back = deserialize_message(serialize_message(msg), ObjectsStamped)
    assert back == msg
    assert back.objects[0].bounding_box_2d.corners[2].kp.tolist() == [640, 360]
    assert back.objects[1].label == "Bottle"


# moveit_msgs/msg/CollisionObject (moveit/moveit_msgs, ROS 2 branches) as rosidl spells it, for the fields we keep.
MOVEIT_COLLISION_OBJECT = {
    "header": "std_msgs/Header",
    "pose": "geometry_msgs/Pose",
    "id": "string",
    "primitives": "sequence<shape_msgs/SolidPrimitive>",
    "primitive_poses": "sequence<geometry_msgs/Pose>",
    "meshes": "sequence<shape_msgs/Mesh>",
    "mesh_poses": "sequence<geometry_msgs/Pose>",
    "operation": "octet",
}


def test_collision_object_is_moveits_for_the_fields_it_has():
    from vistamp_msgs.msg import CollisionObject

    assert CollisionObject.get_fields_and_field_types() == MOVEIT_COLLISION_OBJECT
    assert [CollisionObject.ADD, CollisionObject.REMOVE, CollisionObject.APPEND, CollisionObject.MOVE] == [
        bytes([0]), bytes([1]), bytes([2]), bytes([3])]


def test_collision_object_services_use_the_status_values():
    from vistamp_msgs.srv import ApplyCollisionObjects, GetCollisionObjects

    got = _generated_constants(ApplyCollisionObjects.Response)
    assert got and all(STATUS[name] == value for name, value in got.items()), got
    assert GetCollisionObjects.Response.get_fields_and_field_types() == {
        "objects": "sequence<vistamp_msgs/CollisionObject>"}


def test_illuminate_action_mirrors_the_service():
    """The action's goal is the service request without `execute` (implied); its result the response's main
    fields, with the same types."""
    from vistamp_msgs.action import Illuminate

    request = PlanToIlluminate.Request.get_fields_and_field_types()
    del request["execute"]
    assert Illuminate.Goal.get_fields_and_field_types() == request
    response = PlanToIlluminate.Response.get_fields_and_field_types()
    result = Illuminate.Result.get_fields_and_field_types()
    assert all(response[k] == v for k, v in result.items()), result
    assert Illuminate.Feedback.get_fields_and_field_types() == {"phase": "string", "progress": "double",
                                                               "tracking_error": "double"}
