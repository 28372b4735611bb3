"""Result codes against moveit_msgs/MoveItErrorCodes (ROS 2, the numbers copied from its .msg): a code with MoveIt's
number has MoveIt's meaning (MOVEIT_EQUIVALENTS), every other code uses a number MoveIt does not define."""

from vistamp_ros.planning.status import MOVEIT_EQUIVALENTS, Status

MOVEIT = {
    "SUCCESS": 1, "UNDEFINED": 0, "FAILURE": 99999, "PLANNING_FAILED": -1, "INVALID_MOTION_PLAN": -2,
    "MOTION_PLAN_INVALIDATED_BY_ENVIRONMENT_CHANGE": -3, "CONTROL_FAILED": -4, "UNABLE_TO_AQUIRE_SENSOR_DATA": -5,
    "TIMED_OUT": -6, "PREEMPTED": -7, "START_STATE_IN_COLLISION": -10, "START_STATE_VIOLATES_PATH_CONSTRAINTS": -11,
    "START_STATE_INVALID": -26, "GOAL_IN_COLLISION": -12, "GOAL_VIOLATES_PATH_CONSTRAINTS": -13,
    "GOAL_CONSTRAINTS_VIOLATED": -14, "GOAL_STATE_INVALID": -27, "UNRECOGNIZED_GOAL_TYPE": -28,
    "INVALID_GROUP_NAME": -15, "INVALID_GOAL_CONSTRAINTS": -16, "INVALID_ROBOT_STATE": -17, "INVALID_LINK_NAME": -18,
    "INVALID_OBJECT_NAME": -19, "FRAME_TRANSFORM_FAILURE": -21, "COLLISION_CHECKING_UNAVAILABLE": -22,
    "ROBOT_STATE_STALE": -23, "SENSOR_INFO_STALE": -24, "COMMUNICATION_FAILURE": -25, "CRASH": -29, "ABORT": -30,
    "NO_IK_SOLUTION": -31,
}


def test_moveit_numbers_only_with_moveit_meanings():
    by_number = {v: k for k, v in MOVEIT.items()}
    for code in Status:
        if code.name in MOVEIT_EQUIVALENTS:
            assert MOVEIT[MOVEIT_EQUIVALENTS[code.name]] == code.value, code
        else:
            assert code.value not in by_number, f"{code.name} = {code.value} is MoveIt's {by_number[code.value]}"
    assert len({c.value for c in Status}) == len(Status)


def test_every_code_names_the_part_that_produced_it():
    from vistamp_ros.planning.status import SOURCE_OF, error_source

    assert set(SOURCE_OF) == set(Status)
    assert error_source(Status.SUCCESS) == ""
    assert error_source(Status.TIMED_OUT, "fov_prm") == "planner/fov_prm"
    assert error_source(Status.INVALID_MOTION_PLAN, "fov_prm") == "verifier"
    assert error_source(Status.INVALID_TIME_LIMIT) == "request"
    assert error_source(Status.GOAL_REJECTED) == "controller"
    assert error_source(12345) == "node"  # a number that is no code of ours
