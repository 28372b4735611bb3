"""Searching a wound start in the stow pose's winding (``RobotModel.winding_offset``): what to search and how to
shift the path back. Collision and the beam depend on the arm's angles only modulo 2 pi, so a path from
``start - offset`` shifted by ``offset`` is a path from ``start``; the search keeps to the box of states whose
shifted copy is within the limits, and (``RobotModel.sheet_window``) to the start's sheet where a joint cannot
turn back to the stow pose's. Used by ``PlanningSession`` for every planner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.planning.roadmap import JointBox


@dataclass(frozen=True)
class Unwinding:
    offset: np.ndarray  # (dof,) multiples of 2 pi: search from start - offset, add offset to the path
    arm_window: tuple[np.ndarray, np.ndarray]  # the arm angles IK wraps goals into
    box: JointBox  # the states a returned path may use (their shifted copies are within the limits)


def unwinding(robot, start: np.ndarray) -> Unwinding | None:
    """The unwinding of ``start``, or None when it is in the stow pose's winding and sheet already."""
    offset = robot.winding_offset(start)
    sheet = robot.sheet_window(start - offset)
    if not np.any(offset) and sheet is None:
        return None
    nb = robot.n_base
    lo, hi = np.maximum(robot.lower, robot.lower - offset), np.minimum(robot.upper, robot.upper - offset)
    node_lo, node_hi = robot.lower - offset, robot.upper - offset
    if sheet is not None:
        lo, hi = np.maximum(lo, sheet[0]), np.minimum(hi, sheet[1])
        node_lo, node_hi = np.maximum(node_lo, sheet[0]), np.minimum(node_hi, sheet[1])
    return Unwinding(offset, (lo[nb:], hi[nb:]), JointBox(node_lo, node_hi))
