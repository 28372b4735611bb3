"""A ros2_control / MoveIt ``joint_limits.yaml`` (the format of ur_description's ``config/<ur_type>/joint_limits.yaml``).

    joint_limits:
      elbow_joint: {has_velocity_limits: true, max_velocity: !degrees 180.0, has_acceleration_limits: false,
                    has_position_limits: true, min_position: !degrees -180.0, max_position: !degrees 180.0}

``!degrees x`` is x degrees in radians (ur_description's yaml tag). A limit counts only when its ``has_*`` flag is
true; a missing flag means "no limit", as in joint_limits_interface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import yaml


@dataclass(frozen=True)
class JointLimits:
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    acceleration: float | None = None


class _Loader(yaml.SafeLoader):
    pass


_Loader.add_constructor("!degrees", lambda loader, node: math.radians(float(loader.construct_scalar(node))))


def read_joint_limits(path: Path, error: type[Exception] = ValueError) -> dict[str, JointLimits]:
    """name -> JointLimits; ``error`` naming the file, joint and entry when something is malformed."""
    try:
        doc = yaml.load(Path(path).read_text(), Loader=_Loader)  # noqa: S506 - SafeLoader + one scalar tag
    except (OSError, yaml.YAMLError, ValueError) as exc:
        raise error(f"{path}: cannot read joint limits: {exc}") from None
    joints = doc.get("joint_limits") if isinstance(doc, dict) else None
    if not isinstance(joints, dict) or not joints:
        raise error(f"{path}: expected a non-empty 'joint_limits' mapping")
    out = {}
    for name, entry in joints.items():
        if not isinstance(entry, dict):
            raise error(f"{path}: joint_limits.{name}: expected a mapping, got {entry!r}")

        def value(key, flag, positive=False):
            if not entry.get(flag, False):
                return None
            v = entry.get(key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (positive and v <= 0):
                raise error(f"{path}: joint_limits.{name}.{key}: expected a finite{' positive' if positive else ''} "
                            f"number ({flag} is true), got {v!r}")
            return float(v)

        limits = JointLimits(value("min_position", "has_position_limits"), value("max_position", "has_position_limits"),
                             value("max_velocity", "has_velocity_limits", True),
                             value("max_acceleration", "has_acceleration_limits", True))
        if limits.lower is not None and limits.lower > limits.upper:
            raise error(f"{path}: joint_limits.{name}: min_position {limits.lower} > max_position {limits.upper}")
        out[str(name)] = limits
    return out
