"""The planning problem (alpha-TVMP, paper Sec. III-A), the planners' result type and input validation.

A problem asks for a collision-free path from ``start`` to some configuration t whose beam sees at least an
``alpha`` fraction of the target ball ``P_S`` (alpha = 0.75 in the authors' experiments; alpha = 1 is the strict
TVMP). Validation returns a failed ``PlanResult`` carrying the shared ``Status`` code, or None when all is well.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.geometry.primitives import FieldOfView, Sphere
from vistamp_ros.planning.status import Status
from vistamp_ros.robot.model import OutOfBounds
from vistamp_ros.scene.solids import SolidTester

DEFAULT_ALPHA = 0.75  # the authors' experiments: success when >= 75 % of the target's sample points are lit
MAX_TARGET_RADIUS = 2.0  # metres; anything larger is not an object to illuminate (the beam range is 3 m)
# metres: below a millimetre the visibility test's sample points (offsets of r from the centre) coincide in float64
# arithmetic with the centre's own rounding at cell scale; a point-like target is sent as a ball of a few mm.
MIN_TARGET_RADIUS = 1e-3
# seconds: the shortest time limit a request may ask for. A limit covers the whole query; a share of it is kept for
# shortcutting and the exact re-verification, which is not cut short once started (a plan is never returned
# unverified, nor discarded once verified), so an answer can come a little after a short limit
# (docs/results/deadlines/: at most 0.10 s late over 0.05-2 s limits).
MIN_TIME_LIMIT = 0.01


@dataclass(frozen=True)
class Problem:
    """``robot`` follows the robot contract of docs/ARCHITECTURE.md (dof, lower, upper, clamp, fov, ...)."""

    robot: object
    scene: object
    start: np.ndarray
    target: Sphere
    fov: FieldOfView = field(default_factory=FieldOfView)
    alpha: float = DEFAULT_ALPHA

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", np.asarray(self.start, dtype=np.float64))
        object.__setattr__(self, "alpha", float(self.alpha))


@dataclass
class PlanResult:
    """What every planner returns.

    ``path`` (K, dof) starts at the (clamped) start and ends at ``goal``; empty (0, dof) on failure.
    ``visible_fraction`` is the verified lit fraction of the target at ``goal`` (NaN when there is no goal).
    ``stats``: counters and phase times (seconds), e.g. {"n_nodes": ..., "time_vi_tree": ...}.
    """

    status: Status
    message: str = ""
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    goal: np.ndarray | None = None
    visible_fraction: float = float("nan")
    planning_time: float = 0.0
    stats: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == Status.SUCCESS

    @staticmethod
    def failure(status: Status, message: str, dof: int = 0, **stats) -> "PlanResult":
        return PlanResult(status=Status(status), message=message, path=np.zeros((0, dof)), stats=dict(stats))


def alpha_problem(alpha) -> str | None:
    """What is wrong with ``alpha`` as a visible fraction (None: nothing); the one range check of alpha."""
    if not (np.isfinite(alpha) and 0.0 < alpha <= 1.0):
        return f"alpha {alpha} not in (0, 1]"
    return None


def time_limit_problem(time_limit, max_time_limit: float) -> str | None:
    """What is wrong with ``time_limit`` (s) (None: nothing); the one range check of a time limit:
    [MIN_TIME_LIMIT, max_time_limit]."""
    try:
        ok = bool(np.isfinite(time_limit) and MIN_TIME_LIMIT <= time_limit <= max_time_limit)
    except TypeError:
        ok = False
    return None if ok else f"time limit {time_limit} s not in [{MIN_TIME_LIMIT:g}, {max_time_limit:g}] s"


def _dof(problem: Problem) -> int:
    return int(getattr(problem.robot, "dof", 0) or 0)


def validate_problem(problem: Problem, max_radius: float = MAX_TARGET_RADIUS, solid_tester=None) -> PlanResult | None:
    """Check the target, alpha and the shape of the start vector (not its bounds/collision: ``validate_start``).

    * target centre non-finite, radius not finite or outside [MIN_TARGET_RADIUS, max_radius] -> INVALID_TARGET;
    * centre outside the scene's workspace box -> TARGET_OUTSIDE_WORKSPACE;
    * centre inside an obstacle (boxes, balls, closed meshes) -> TARGET_IN_COLLISION;
    * alpha not in (0, 1] -> INVALID_ALPHA;
    * start not a finite (dof,) vector -> INVALID_JOINT_STATE.

    ``solid_tester``: an object with ``contains(points) -> bool (N,)``; defaults to ``scene.solids.SolidTester(scene)``
    (the session passes its world's).
    """
    dof = _dof(problem)
    c, r = np.asarray(problem.target.center, dtype=np.float64), float(problem.target.radius)
    if not (np.all(np.isfinite(c)) and np.isfinite(r)):
        return PlanResult.failure(Status.INVALID_TARGET, f"target centre/radius not finite: {c}, {r}", dof)
    if not (MIN_TARGET_RADIUS <= r <= max_radius):
        return PlanResult.failure(Status.INVALID_TARGET,
                                  f"target radius {r} m not in [{MIN_TARGET_RADIUS:g}, {max_radius:g}] m", dof)
    alpha_text = alpha_problem(problem.alpha)
    if alpha_text:
        return PlanResult.failure(Status.INVALID_ALPHA, alpha_text, dof)
    start = problem.start
    if start.shape != (dof,) or not np.all(np.isfinite(start)):
        return PlanResult.failure(Status.INVALID_JOINT_STATE,
                                  f"start must be a finite vector of {dof} joint values, got shape {start.shape}", dof)
    scene = problem.scene
    lo, hi = np.asarray(scene.workspace_lo, dtype=float), np.asarray(scene.workspace_hi, dtype=float)
    if not np.all((c >= lo) & (c <= hi)):
        return PlanResult.failure(Status.TARGET_OUTSIDE_WORKSPACE,
                                  f"target centre {c.tolist()} outside workspace {lo.tolist()}..{hi.tolist()}", dof)
    if solid_tester is None:
        solid_tester = SolidTester(scene)
    if bool(np.asarray(solid_tester.contains(c[None]))[0]):
        return PlanResult.failure(Status.TARGET_IN_COLLISION, f"target centre {c.tolist()} lies inside an obstacle",
                                  dof)
    return None


def validate_start(problem: Problem, checker) -> PlanResult | None:
    """Bounds and collision of the start state: ``problem.robot.clamp`` raising ``OutOfBounds`` ->
    START_STATE_OUT_OF_BOUNDS; ``checker.state_valid(clamped) is False`` -> START_STATE_IN_COLLISION.

    Planners should then plan from ``problem.robot.clamp(problem.start)``.
    """
    dof = _dof(problem)
    start = problem.start
    if start.shape != (dof,) or not np.all(np.isfinite(start)):
        return PlanResult.failure(Status.INVALID_JOINT_STATE,
                                  f"start must be a finite vector of {dof} joint values, got shape {start.shape}", dof)
    try:
        q = problem.robot.clamp(start)
    except OutOfBounds as exc:
        return PlanResult.failure(Status.START_STATE_OUT_OF_BOUNDS, f"start state out of bounds: {exc}", dof)
    if not checker.state_valid(q):
        touching = checker.contacts(q) if hasattr(checker, "contacts") else []
        return PlanResult.failure(Status.START_STATE_IN_COLLISION, "start state is in collision" + (
            f": {', '.join(touching)}" if touching else ""), dof)
    return None

