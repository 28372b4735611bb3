"""Result codes, shared by the planners, the service (`vistamp_msgs/srv/PlanToIlluminate`) and the CLI.

Modelled on MoveIt's `moveit_msgs/MoveItErrorCodes`: 1 is success, negative values are failures. A code whose
meaning MoveIt also has carries MoveIt's number (`MOVEIT_EQUIVALENTS`, pinned by a test); every other code has a
number MoveIt does not use (-40 and below).

| code | ours | MoveIt's code of that number |
|---|---|---|
| 1, -1, -2, -4, -6, -7, -10, -21, -23, -31 | same names | same meaning |
| -16 INVALID_TARGET | NaN/inf centre, bad radius | INVALID_GOAL_CONSTRAINTS (our goal is the target) |
| -26 START_STATE_OUT_OF_BOUNDS | a start joint outside its limits | START_STATE_INVALID |
| -40 .. -62 | ours (request validation, execution, scene) | not used by MoveIt |

Beside the code, the response's ``error_source`` names the part that produced it (MoveIt's ``MoveItErrorCodes.source``;
``error_source()``): "request" (the request was refused before planning), "tf", "feasibility" (proven impossible
before searching: ``feasibility.py``), "planner/<name>", "verifier",
"robot_state" (/joint_states), "execution" (our execution gate), "controller" (the controller's action or its
absence), "cancel" (a cancel, or the node shutting down), "node" (an internal error); "" on success.
"""

from __future__ import annotations

from enum import IntEnum


class Status(IntEnum):
    SUCCESS = 1
    PLANNING_FAILED = -1
    INVALID_MOTION_PLAN = -2  # a candidate plan failed the independent verification
    CONTROL_FAILED = -4  # the controller aborted the motion (its error string in the message)
    TIMED_OUT = -6
    PREEMPTED = -7  # the execution was canceled (/vistamp/cancel_execution)
    START_STATE_IN_COLLISION = -10
    START_STATE_OUT_OF_BOUNDS = -26  # MoveIt's START_STATE_INVALID
    INVALID_TARGET = -16  # NaN/inf centre, radius <= 0 or absurd (MoveIt's INVALID_GOAL_CONSTRAINTS)
    FRAME_TRANSFORM_FAILURE = -21  # no transform from the request's frame to the planning frame (MoveIt's -21)
    ROBOT_STATE_STALE = -23  # execute: the newest /joint_states is older than joint_states_max_age
    NO_IK_SOLUTION = -31
    INVALID_ALPHA = -40
    INVALID_TIME_LIMIT = -41
    NO_START_STATE = -42
    INVALID_JOINT_STATE = -43  # missing joints, mismatched array lengths, non-finite values
    INVALID_POINT_CLOUD = -44  # empty, all-NaN, or without float x/y/z fields
    NO_USABLE_OBJECT = -45  # a detection message with no object passing the filters
    INVALID_OBJECT = -46  # a collision object change that cannot be applied (shape, pose, unknown id, operation)
    START_STATE_MISMATCH = -47  # execute: the plan's start is farther than start_tolerance from /joint_states
    CONTROLLER_UNAVAILABLE = -48  # execute: no FollowJointTrajectory server within controller_timeout
    GOAL_REJECTED = -49  # execute: the controller rejected the trajectory (its log says why)
    PATH_TOLERANCE_VIOLATED = -50  # execute: the controller aborted, a joint left its path tolerance
    GOAL_TOLERANCE_VIOLATED = -51  # execute: the controller aborted, the goal was not reached within tolerance
    BASE_NOT_CONFIGURED = -52  # execute: the plan moves the mobile base and no base controller is configured
    EXECUTION_TIMED_OUT = -53  # execute: no result within the allowed duration (e.g. a protective stop); canceled
    EXECUTION_BUSY = -54  # execute: another execution is in progress
    EXECUTION_DISABLED = -55  # execute: the node's execution_enabled parameter is false
    UNKNOWN_PLANNER = -60
    TARGET_OUTSIDE_WORKSPACE = -61
    TARGET_IN_COLLISION = -62  # the target's centre lies inside an obstacle
    TARGET_NOT_VISIBLE = -63  # proven before searching: too little of the target lies outside obstacles
    # proven before searching: no apex the robot can reach has the target in range, or is far enough to hold alpha
    TARGET_OUT_OF_REACH = -64
    INTERNAL_ERROR = -99


# Our code -> the MoveItErrorCodes name of the same number and meaning.
MOVEIT_EQUIVALENTS = {
    "SUCCESS": "SUCCESS", "PLANNING_FAILED": "PLANNING_FAILED", "INVALID_MOTION_PLAN": "INVALID_MOTION_PLAN",
    "CONTROL_FAILED": "CONTROL_FAILED", "TIMED_OUT": "TIMED_OUT", "PREEMPTED": "PREEMPTED",
    "START_STATE_IN_COLLISION": "START_STATE_IN_COLLISION", "FRAME_TRANSFORM_FAILURE": "FRAME_TRANSFORM_FAILURE",
    "ROBOT_STATE_STALE": "ROBOT_STATE_STALE", "NO_IK_SOLUTION": "NO_IK_SOLUTION",
    "INVALID_TARGET": "INVALID_GOAL_CONSTRAINTS", "START_STATE_OUT_OF_BOUNDS": "START_STATE_INVALID",
}


_SOURCES = {
    "request": ("INVALID_TARGET", "INVALID_ALPHA", "INVALID_TIME_LIMIT", "NO_START_STATE", "INVALID_JOINT_STATE",
                "INVALID_POINT_CLOUD", "NO_USABLE_OBJECT", "INVALID_OBJECT", "UNKNOWN_PLANNER",
                "TARGET_OUTSIDE_WORKSPACE", "TARGET_IN_COLLISION", "START_STATE_OUT_OF_BOUNDS",
                "START_STATE_IN_COLLISION"),
    "tf": ("FRAME_TRANSFORM_FAILURE",),
    "planner": ("PLANNING_FAILED", "TIMED_OUT", "NO_IK_SOLUTION"),
    "verifier": ("INVALID_MOTION_PLAN",),
    "robot_state": ("ROBOT_STATE_STALE", "START_STATE_MISMATCH"),
    "execution": ("EXECUTION_BUSY", "EXECUTION_DISABLED", "BASE_NOT_CONFIGURED"),
    "controller": ("CONTROL_FAILED", "CONTROLLER_UNAVAILABLE", "GOAL_REJECTED", "PATH_TOLERANCE_VIOLATED",
                   "GOAL_TOLERANCE_VIOLATED", "EXECUTION_TIMED_OUT"),
    "feasibility": ("TARGET_NOT_VISIBLE", "TARGET_OUT_OF_REACH"),
    "cancel": ("PREEMPTED",),
    "node": ("INTERNAL_ERROR",),
    "": ("SUCCESS",),
}
SOURCE_OF = {Status[name]: source for source, names in _SOURCES.items() for name in names}


def error_source(status: int, planner: str = "") -> str:
    """The part that produced ``status`` (see the module's docstring); a planner's failure names the planner."""
    source = SOURCE_OF.get(Status(status), "node") if status in Status._value2member_map_ else "node"
    return f"planner/{planner}" if source == "planner" and planner else source
