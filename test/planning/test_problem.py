"""Problem validation: target, alpha, start vector, start bounds and collision."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.planning.problem import PlanResult, Problem, validate_problem, validate_start
from vistamp_ros.planning.status import Status
from vistamp_ros.robot.model import OutOfBounds

from .conftest import wall_window_scene


class FakeRobot:
    """The parts of the RobotModel contract that validation uses."""

    dof = 3
    lower = np.array([-1.0, -1.0, -np.pi])
    upper = np.array([1.0, 1.0, np.pi])

    def clamp(self, q, tol=1e-3):
        q = np.asarray(q, dtype=float)
        if np.any(q < self.lower - tol) or np.any(q > self.upper + tol):
            raise OutOfBounds(f"{q} outside the limits")
        return np.clip(q, self.lower, self.upper)


class Checker:
    def __init__(self, valid=True):
        self.valid, self.seen = valid, []

    def state_valid(self, q):
        self.seen.append(np.array(q))
        return self.valid


@pytest.fixture
def scene():
    return wall_window_scene(spheres=[[3.0, 3.0, 1.0, 0.3]])


def make(scene, center=(1.0, 2.0, 1.2), radius=0.1, alpha=0.75, start=(0.0, 0.0, 0.0)):
    return Problem(FakeRobot(), scene, np.array(start), Sphere(center, radius), FieldOfView(), alpha)


def test_valid_problem_passes(scene):
    p = make(scene)
    assert p.alpha == 0.75 and p.start.dtype == np.float64
    assert validate_problem(p) is None
    assert validate_problem(make(scene, alpha=1.0)) is None


@pytest.mark.parametrize(
    "kwargs, status",
    [
        (dict(center=(np.nan, 1.0, 1.0)), Status.INVALID_TARGET),
        (dict(radius=np.inf), Status.INVALID_TARGET),
        (dict(radius=0.0), Status.INVALID_TARGET),
        (dict(radius=-0.1), Status.INVALID_TARGET),
        (dict(radius=2.5), Status.INVALID_TARGET),
        (dict(center=(5.0, 2.0, 1.0)), Status.TARGET_OUTSIDE_WORKSPACE),
        (dict(center=(1.0, 2.0, -0.1)), Status.TARGET_OUTSIDE_WORKSPACE),
        (dict(center=(2.0, 0.5, 1.0)), Status.TARGET_IN_COLLISION),  # inside the wall
        (dict(center=(3.0, 3.1, 1.1)), Status.TARGET_IN_COLLISION),  # inside the ball obstacle
        (dict(alpha=0.0), Status.INVALID_ALPHA),
        (dict(alpha=1.01), Status.INVALID_ALPHA),
        (dict(alpha=np.nan), Status.INVALID_ALPHA),
        (dict(start=(0.0, 0.0)), Status.INVALID_JOINT_STATE),
        (dict(start=(0.0, np.inf, 0.0)), Status.INVALID_JOINT_STATE),
    ],
)
def test_invalid_problems(scene, kwargs, status):
    res = validate_problem(make(scene, **kwargs))
    assert isinstance(res, PlanResult)
    assert res.status == status and not res.success and res.message
    assert res.path.shape == (0, 3)


def test_target_in_the_window_is_not_in_collision(scene):
    assert validate_problem(make(scene, center=(2.0, 2.0, 1.2))) is None


def test_validate_start(scene):
    ok = Checker(True)
    assert validate_start(make(scene, start=(1.0005, 0.0, 0.0)), ok) is None  # within the clamp tolerance
    assert np.allclose(ok.seen[-1], [1.0, 0.0, 0.0])  # the checker sees the clamped state
    res = validate_start(make(scene, start=(1.5, 0.0, 0.0)), ok)
    assert res.status == Status.START_STATE_OUT_OF_BOUNDS
    res = validate_start(make(scene), Checker(False))
    assert res.status == Status.START_STATE_IN_COLLISION
    assert validate_start(make(scene, start=(0.0, 0.0)), ok).status == Status.INVALID_JOINT_STATE


def test_other_clamp_errors_propagate(scene):
    class Broken(FakeRobot):
        def clamp(self, q, tol=1e-3):
            raise RuntimeError("bug")

    p = Problem(Broken(), scene, np.zeros(3), Sphere([1, 2, 1], 0.1))
    with pytest.raises(RuntimeError):
        validate_start(p, Checker())


def test_plan_result_failure_helper():
    r = PlanResult.failure(Status.TIMED_OUT, "late", dof=9, n_nodes=5)
    assert r.path.shape == (0, 9) and r.stats == {"n_nodes": 5} and np.isnan(r.visible_fraction)
    assert PlanResult(Status.SUCCESS).success


def test_validate_start_with_the_real_robot_and_checker(scene):
    from vistamp_ros.collision.fast import FastChecker
    from vistamp_ros.robot.model import load_robot

    robot = load_robot("ur5_mobile")
    checker = FastChecker(robot, scene)
    q = np.zeros(robot.dof)
    q[:2], q[4] = [1.0, 2.0], -1.57  # base in the free half of the room, arm up

    def problem(start):
        return Problem(robot, scene, start, Sphere([1.0, 2.0, 1.2], 0.1), robot.fov)

    assert validate_problem(problem(q)) is None and validate_start(problem(q), checker) is None
    in_wall = q.copy()
    in_wall[:2] = [2.0, 0.5]
    assert validate_start(problem(in_wall), checker).status == Status.START_STATE_IN_COLLISION
    beyond = q.copy()
    beyond[2] = robot.upper[2] + 0.1
    assert validate_start(problem(beyond), checker).status == Status.START_STATE_OUT_OF_BOUNDS
