"""vistamp_msgs as built and installed: result codes equal to vistamp_ros.planning.status.Status one-to-one, and
the field layout of every interface (the ZED detections are zed_msgs' own: test_zed_msgs_definition.py)."""

from __future__ import annotations

import re
from pathlib import Path

from vistamp_msgs.msg import TargetSphere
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
        "error_source": "string",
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
    assert "error_source" in result
    assert Illuminate.Feedback.get_fields_and_field_types() == {"phase": "string", "progress": "double",
                                                               "tracking_error": "double"}
