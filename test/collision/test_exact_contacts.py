"""ExactChecker.contacts names what a state touches; START_STATE_IN_COLLISION carries it (as MoveIt names the
links)."""

import numpy as np

from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


def test_contacts_name_the_links_and_the_obstacle():
    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.planning.problem import Problem, validate_start
    from vistamp_ros.planning.status import Status

    robot, scene = load_robot("ur5_fixed"), load_scene("ur5_cell")
    checker = ExactChecker(robot, scene)
    home = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
    assert checker.state_valid(home) and checker.contacts(home) == []
    into_platform = np.array([0.0, 0.6, 0.0, 0.0, 0.0, 0.0])  # the arm swung down onto its platform
    assert not checker.state_valid(into_platform)
    assert "upper_arm_link - box platform" in checker.contacts(into_platform)
    folded = np.array([0.0, -1.57, 3.0, 0.0, 0.0, 0.0])  # the forearm folded through the shoulder
    assert "shoulder_link - forearm_link" in checker.contacts(folded)
    problem = Problem(robot, scene, into_platform, Sphere([0.5, 0.0, 0.85], 0.05), robot.fov, 0.75)
    failure = validate_start(problem, checker)
    assert failure.status == Status.START_STATE_IN_COLLISION
    assert "upper_arm_link - box platform" in failure.message, failure.message
