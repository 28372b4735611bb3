"""control_msgs (msg_defs/control_msgs: the FollowJointTrajectory subset of ros-controls/control_msgs 5.8.0, the
Jazzy release) as built and installed: the checked-in definitions are upstream's byte for byte, and the generated
classes have exactly upstream's fields, types and constants (5.8.0 has no `indices` feedback fields: those came
with 6.x), so the type (and its hash) is the one a real joint_trajectory_controller serves."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from control_msgs.action import FollowJointTrajectory
from control_msgs.msg import JointComponentTolerance, JointTolerance

PKG = Path(__file__).resolve().parents[2] / "msg_defs" / "control_msgs"
ACTION_SOURCE = PKG / "action" / "FollowJointTrajectory.action"
MSG_SOURCES = {name: PKG / "msg" / f"{name}.msg" for name in ("JointTolerance", "JointComponentTolerance")}

# git blob ids of the files at tag 5.8.0 (`git rev-parse 5.8.0:control_msgs/<path>` in ros-controls/control_msgs)
UPSTREAM_BLOBS = {
    "action/FollowJointTrajectory.action": "dd0f809f6d9cf6d35fda4250787ef8f059f831c6",
    "msg/JointTolerance.msg": "43767db5478710016304148f50e27f54be965cba",
    "msg/JointComponentTolerance.msg": "9c4541ab51f8589cd3808a0cc5a392eb0db1f5e0",
}

# Upstream 5.8.0 as rosidl's Python generator spells it (float64 -> double, T[] -> sequence<pkg/T>).
GOAL = {
    "trajectory": "trajectory_msgs/JointTrajectory",
    "multi_dof_trajectory": "trajectory_msgs/MultiDOFJointTrajectory",
    "path_tolerance": "sequence<control_msgs/JointTolerance>",
    "component_path_tolerance": "sequence<control_msgs/JointComponentTolerance>",
    "goal_tolerance": "sequence<control_msgs/JointTolerance>",
    "component_goal_tolerance": "sequence<control_msgs/JointComponentTolerance>",
    "goal_time_tolerance": "builtin_interfaces/Duration",
}
RESULT = {"error_code": "int32", "error_string": "string"}
FEEDBACK = {
    "header": "std_msgs/Header",
    "joint_names": "sequence<string>",
    "desired": "trajectory_msgs/JointTrajectoryPoint",
    "actual": "trajectory_msgs/JointTrajectoryPoint",
    "error": "trajectory_msgs/JointTrajectoryPoint",
    "multi_dof_joint_names": "sequence<string>",
    "multi_dof_desired": "trajectory_msgs/MultiDOFJointTrajectoryPoint",
    "multi_dof_actual": "trajectory_msgs/MultiDOFJointTrajectoryPoint",
    "multi_dof_error": "trajectory_msgs/MultiDOFJointTrajectoryPoint",
}
JOINT_TOLERANCE = {"name": "string", "position": "double", "velocity": "double", "acceleration": "double"}
JOINT_COMPONENT_TOLERANCE = {
    "joint_name": "string",
    "component": "uint16",
    "position": "double",
    "velocity": "double",
    "acceleration": "double",
}
RESULT_CONSTANTS = {
    "SUCCESSFUL": 0,
    "INVALID_GOAL": -1,
    "INVALID_JOINTS": -2,
    "OLD_HEADER_TIMESTAMP": -3,
    "PATH_TOLERANCE_VIOLATED": -4,
    "GOAL_TOLERANCE_VIOLATED": -5,
}
COMPONENT_CONSTANTS = {"X_AXIS": 1, "Y_AXIS": 2, "Z_AXIS": 3, "TRANSLATION": 4, "ROTATION": 5}

# .msg primitive names -> rosidl_generator_py's spelling in get_fields_and_field_types()
_PRIMITIVES = {"float64": "double", "float32": "float", "byte": "octet", "bool": "boolean", "char": "uint8"}
_FIELD = re.compile(r"^([A-Za-z][\w/]*)(\[\])?\s+([a-z]\w*)$")
_CONSTANT = re.compile(r"^([A-Za-z][\w/]*)\s+([A-Z][A-Z0-9_]*)=(-?\d+)$")


def _parse(text: str) -> tuple[dict[str, str], dict[str, int]]:
    """(fields as rosidl spells them, integer constants) of one .msg section (no bounded/fixed arrays, defaults or
    non-integer constants occur in these files; anything else fails the match)."""
    fields: dict[str, str] = {}
    constants: dict[str, int] = {}
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()  # no string defaults here, so "#" always starts a comment
        if not line:
            continue
        line = re.sub(r"\s*=\s*", "=", line)  # "uint16 X_AXIS=1" and "int32 SUCCESSFUL = 0" alike
        m = _CONSTANT.match(line)
        if m:
            assert m.group(2) not in constants, f"constant {m.group(2)} defined twice"
            constants[m.group(2)] = int(m.group(3))
            continue
        m = _FIELD.match(line)
        assert m, f"unexpected line in a control_msgs definition: {raw!r}"
        typ, seq, name = m.group(1), m.group(2), m.group(3)
        typ = _PRIMITIVES.get(typ, typ)
        if "/" not in typ and typ[0].isupper():
            typ = f"control_msgs/{typ}"
        assert name not in fields, f"field {name} defined twice"
        fields[name] = f"sequence<{typ}>" if seq else typ
    return fields, constants


def _sections(path: Path) -> list[tuple[dict[str, str], dict[str, int]]]:
    return [_parse(part) for part in re.split(r"(?m)^---\s*$", path.read_text())]


def _generated_constants(cls) -> dict[str, int]:
    meta = type(cls)
    return dict(getattr(meta, f"_{meta.__name__}__constants"))



@pytest.mark.parametrize("rel", list(UPSTREAM_BLOBS))
def test_checked_in_definitions_are_upstream_5_8_0(rel, git_blob_id):
    assert git_blob_id(PKG / rel) == UPSTREAM_BLOBS[rel], f"{rel} differs from control_msgs 5.8.0"


def test_action_source_sections():
    # Catches an edit of the .action as well as a drift of the pins above.
    goal, result, feedback = _sections(ACTION_SOURCE)
    assert goal == (GOAL, {})
    assert result == (RESULT, RESULT_CONSTANTS)
    assert feedback == (FEEDBACK, {})
    assert [list(s[0]) for s in (goal, result, feedback)] == [list(GOAL), list(RESULT), list(FEEDBACK)]


def test_msg_sources():
    assert _sections(MSG_SOURCES["JointTolerance"]) == [(JOINT_TOLERANCE, {})]
    assert _sections(MSG_SOURCES["JointComponentTolerance"]) == [(JOINT_COMPONENT_TOLERANCE, COMPONENT_CONSTANTS)]
    assert list(_sections(MSG_SOURCES["JointTolerance"])[0][0]) == list(JOINT_TOLERANCE)
    assert list(_sections(MSG_SOURCES["JointComponentTolerance"])[0][0]) == list(JOINT_COMPONENT_TOLERANCE)


@pytest.mark.parametrize(
    ("cls", "fields"),
    [
        (FollowJointTrajectory.Goal, GOAL),
        (FollowJointTrajectory.Result, RESULT),
        (FollowJointTrajectory.Feedback, FEEDBACK),
        (JointTolerance, JOINT_TOLERANCE),
        (JointComponentTolerance, JOINT_COMPONENT_TOLERANCE),
    ],
    ids=lambda v: v.__name__ if isinstance(v, type) else None,
)
def test_generated_fields_are_upstreams(cls, fields):
    # dict equality ignores order; the order is the wire layout, so compare it too
    got = cls.get_fields_and_field_types()
    assert got == fields
    assert list(got) == list(fields)


def test_no_6x_fields():
    # master/6.x added `indices`-style fields to the feedback; the Jazzy type must not have them
    for cls in (FollowJointTrajectory.Goal, FollowJointTrajectory.Result, FollowJointTrajectory.Feedback):
        assert not [f for f in cls.get_fields_and_field_types() if "indices" in f]


def test_result_constants():
    assert _generated_constants(FollowJointTrajectory.Result) == RESULT_CONSTANTS
    for name, value in RESULT_CONSTANTS.items():  # also through the public attribute
        assert getattr(FollowJointTrajectory.Result, name) == value
    assert _generated_constants(FollowJointTrajectory.Goal) == {}
    assert _generated_constants(FollowJointTrajectory.Feedback) == {}


def test_component_tolerance_constants():
    assert _generated_constants(JointComponentTolerance) == COMPONENT_CONSTANTS
    assert _generated_constants(JointTolerance) == {}


def test_goal_serialization_round_trip():
    from builtin_interfaces.msg import Duration
    from rclpy.serialization import deserialize_message, serialize_message
    from trajectory_msgs.msg import JointTrajectoryPoint

    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = ["shoulder_pan_joint", "elbow_joint"]
    goal.trajectory.points = [JointTrajectoryPoint(positions=[0.5, -1.0], time_from_start=Duration(sec=2))]
    goal.path_tolerance = [JointTolerance(name="elbow_joint", position=0.1, velocity=-1.0)]
    goal.component_goal_tolerance = [
        JointComponentTolerance(joint_name="base", component=JointComponentTolerance.ROTATION, position=0.05)]
    goal.goal_time_tolerance = Duration(sec=0, nanosec=500_000_000)
    back = deserialize_message(serialize_message(goal), FollowJointTrajectory.Goal)
    assert back == goal
    assert back.component_goal_tolerance[0].component == 5
