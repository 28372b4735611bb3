"""The vendored ur_description arms and a calibration-like perturbation of their URDFs, shared by the robot and
node tests."""

from __future__ import annotations

import re

import numpy as np

from vistamp_ros.paths import config_dir

MODELS = ("ur3", "ur3e", "ur5", "ur5e", "ur10", "ur10e", "ur16e", "ur20", "ur30")
ARM_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
              "wrist_3_joint")
VENDORED = config_dir() / "robots" / "ur_description"


def perturbed_urdf(text: str, rng: np.random.Generator, xyz_m: float = 0.002, rpy_rad: float = 0.002) -> str:
    """The URDF with every arm joint's origin moved as ur_calibration moves it (each of x, y, z by up to `xyz_m`,
    roll, pitch, yaw by up to `rpy_rad`)."""
    def move(match):
        head, joint, rpy, xyz = match.group(1), match.group(2), match.group(3), match.group(4)
        if joint not in ARM_JOINTS:
            return match.group(0)
        rpy = np.array(rpy.split(), dtype=float) + rng.uniform(-rpy_rad, rpy_rad, 3)
        xyz = np.array(xyz.split(), dtype=float) + rng.uniform(-xyz_m, xyz_m, 3)
        return f'{head}<origin rpy="{" ".join(f"{v:.17g}" for v in rpy)}" xyz="{" ".join(f"{v:.17g}" for v in xyz)}"/>'
    pattern = r'(<joint name="([^"]+)" type="(?:revolute|continuous)">(?:(?!</joint>).)*?)<origin rpy="([^"]*)" xyz="([^"]*)"/>'
    out, n = re.subn(pattern, move, text, flags=re.S)
    assert n == 6
    return out
