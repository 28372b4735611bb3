"""The robot layer: model and limits (`model`), forward kinematics (`kinematics`), collision geometry
(`collision_model`), inverse kinematics (`ik`). See docs/ARCHITECTURE.md, section robot/."""

from vistamp_ros.robot.model import OutOfBounds, RobotError, RobotModel, load_robot

__all__ = ["OutOfBounds", "RobotError", "RobotModel", "load_robot"]
