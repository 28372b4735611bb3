"""Result codes, shared by the planners, the service (`vistamp_msgs/srv/PlanToIlluminate`) and the CLI.

Modelled on MoveIt's `moveit_msgs/MoveItErrorCodes`: 1 is success, negative values are failures; the values that
MoveIt also defines carry MoveIt's number.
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
    START_STATE_OUT_OF_BOUNDS = -11
    UNKNOWN_PLANNER = -15
    INVALID_TARGET = -16  # NaN/inf centre, radius <= 0 or absurd
    TARGET_OUTSIDE_WORKSPACE = -17
    TARGET_IN_COLLISION = -18  # the target's centre lies inside an obstacle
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
    INTERNAL_ERROR = -99
