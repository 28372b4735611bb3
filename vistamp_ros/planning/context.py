"""What every planner needs of the world, bundled once: robot, scene, checkers, occluder, beam, sample sets.

The planners only talk to the world through this object, so the algorithms read like the paper:
``ctx.valid(q)``, ``ctx.edge_valid(a, b)``, ``ctx.beam(q)``, ``ctx.fraction(q, target)``, ``ctx.sees(q, target)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.collision.fast import FastChecker
from vistamp_ros.geometry.primitives import Cone, FieldOfView, Sphere
from vistamp_ros.robot.kinematics import flashlight_ray, flashlight_rays, frame_poses_batch
from vistamp_ros.robot.model import RobotModel
from vistamp_ros.scene.model import Scene
from vistamp_ros.visibility.fov import (ball_samples, required_count, sees_exact, sees_many, visible_fraction,
                                       visible_fraction_exact)
from vistamp_ros.visibility.kernels import cone_point_counts
from vistamp_ros.visibility.raycast import Occluder

# The authors' alpha-relaxed test draws 100 points in the target ball (reference implementation notes).
ALPHA_TEST_POINTS = 100
# Goals are accepted on the planners' dense sample with this margin above alpha, so that the verifier's own,
# independent dense sample (2048 points: sampling std ~0.01) confirms them instead of rejecting borderline goals.
ACCEPT_MARGIN = 0.02


def acceptance_threshold(alpha: float) -> float:
    return min(1.0, alpha + ACCEPT_MARGIN)


@dataclass
class Counters:
    """Work done by one planning call, reported in PlanResult.stats."""

    state_checks: int = 0
    edge_checks: int = 0
    fov_checks: int = 0
    ik_calls: int = 0
    goals_found: int = 0
    phase_times: dict = field(default_factory=dict)

    def add_time(self, phase: str, seconds: float) -> None:
        self.phase_times[phase] = self.phase_times.get(phase, 0.0) + seconds

    def as_dict(self) -> dict:
        return {
            "state_checks": self.state_checks,
            "edge_checks": self.edge_checks,
            "fov_checks": self.fov_checks,
            "ik_calls": self.ik_calls,
            "goals_found": self.goals_found,
            **{f"time_{k}": v for k, v in self.phase_times.items()},
        }


class PlanningContext:
    """The planners' view of the world.

    ``fast`` is the conservative sphere-model checker used inside the loops; goals are accepted with the exact
    visibility predicate on a dense fixed sample (``sees``) so that a verified plan is the usual outcome.
    """

    def __init__(self, robot: RobotModel, scene: Scene, fov: FieldOfView | None = None,
                 fast: FastChecker | None = None, occluder: Occluder | None = None,
                 edge_resolution: float = 0.01) -> None:
        self.robot = robot
        self.scene = scene
        self.fov = fov if fov is not None else robot.fov
        self.fast = fast if fast is not None else FastChecker(robot, scene)
        self.occluder = occluder if occluder is not None else Occluder(scene)
        self.edge_resolution = edge_resolution  # the paper's bisection resolution, 0.01
        self.alpha_samples = ball_samples(ALPHA_TEST_POINTS, np.random.default_rng(20240611))
        self.counters = Counters()
        self._sight_cache: tuple = (None, None, 0)  # (target key, its points, count needed)
        self.trusted_start: np.ndarray | None = None
        # Per query: the (lower, upper) window IK goals' arm angles are wrapped into (None: the joint limits); the
        # session narrows it to the limits shifted by the start's winding offset.
        self.arm_window: tuple[np.ndarray, np.ndarray] | None = None
        # Travel pose of the arm (robot yaml arm.stow_pose); without one, the session uses the start's arm joints.
        self.stow_arm: np.ndarray | None = None
        self.set_stow_arm(None)
        self.stow_fraction = 0.25
        self.exact = None
        self.lower = np.asarray(robot.lower, dtype=np.float64)
        self.upper = np.asarray(robot.upper, dtype=np.float64)
        self.sample_lower, self.sample_upper = self._sampling_box()

    def _sampling_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint limits, with the planar base's x, y narrowed to the scene's workspace."""
        lo, hi = self.lower.copy(), self.upper.copy()
        if self.robot.n_base:
            lo[:2] = np.maximum(lo[:2], self.scene.workspace_lo[:2])
            hi[:2] = np.minimum(hi[:2], self.scene.workspace_hi[:2])
        return lo, hi

    # ----- C-space -----------------------------------------------------------------------------------------------
    def sample(self, rng: np.random.Generator, n: int, stow_fraction: float | None = None) -> np.ndarray:
        """Uniform samples of the sampling box; for a mobile robot a share ``stow_fraction`` (default
        ``self.stow_fraction``) of them keeps the arm at the stow pose (the robot's travel pose, else the start's
        arm joints), so base motions through doors and passages are sampled in the 3-D base space instead of the
        9-D one. The RRTs use the default share; the roadmap planners pass their own (``RoadmapOptions``)."""
        share = self.stow_fraction if stow_fraction is None else stow_fraction
        q = rng.uniform(self.sample_lower, self.sample_upper, size=(n, self.robot.dof))
        if self.stow_arm is not None and share > 0:
            stow = rng.random(n) < share
            q[stow, self.robot.n_base:] = self.stow_arm
        return q

    def set_stow_arm(self, q: np.ndarray | None, use_robot_pose: bool = True) -> None:
        """Arm joints of the stow share of the samples: the robot's ``stow_arm`` when it has one and
        ``use_robot_pose`` (the roadmap planners: one slice shared by all queries), else those of ``q`` (the RRTs:
        the start's own arm; None: plain uniform sampling). Fixed robots sample uniformly."""
        if not self.robot.n_base:
            self.stow_arm = None
        elif use_robot_pose and self.robot.stow_arm is not None:
            self.stow_arm = np.array(self.robot.stow_arm, dtype=np.float64)
        elif q is None:
            self.stow_arm = None
        else:
            self.stow_arm = np.array(q[self.robot.n_base:], dtype=np.float64)

    def retracted(self, q: np.ndarray) -> np.ndarray | None:
        """``q`` with the arm at the robot's stow pose (base kept), or None if the robot has no stow pose.

        A goal that reaches through a window or into a bin is usually joined to the roadmap most easily by folding
        the arm in place: the retracted state lies in the 3-D stow slice where base motions are sampled."""
        if self.robot.stow_arm is None:
            return None
        r = np.array(q, dtype=np.float64)
        r[self.robot.n_base:] = self.robot.stow_arm
        return r

    def distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return self.robot.distance(a, b)

    def valid(self, q: np.ndarray) -> bool:
        self.counters.state_checks += 1
        return bool(self.fast.state_valid(q))

    def valid_many(self, qs: np.ndarray) -> np.ndarray:
        self.counters.state_checks += len(qs)
        return self.fast.states_valid(qs)

    def edge_valid(self, a: np.ndarray, b: np.ndarray) -> bool:
        self.counters.edge_checks += 1
        if self.fast.edge_valid(a, b, self.edge_resolution):
            return True
        # The fast tier is conservative: a start that only the sphere model calls colliding (checked free on the
        # meshes by the session) may still leave along edges that the exact checker clears.
        if self.trusted_start is not None and self.exact is not None and (
                np.array_equal(a, self.trusted_start) or np.array_equal(b, self.trusted_start)):
            return bool(self.exact.edge_valid(a, b, self.edge_resolution))
        return False

    def trust_start(self, start: np.ndarray, exact) -> None:
        """Let edges leaving ``start`` fall back to ``exact`` when the fast tier rejects them (None: reset)."""
        self.trusted_start = None if start is None else np.array(start, dtype=np.float64)
        self.exact = exact

    # ----- beam ------------------------------------------------------------------------------------------------
    def beam(self, q: np.ndarray) -> Cone:
        apex, axis = flashlight_ray(self.robot, q)
        return Cone(apex, axis, self.fov)

    def beams(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return flashlight_rays(self.robot, qs)

    def apex_and_mount(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions of the beam apex and of the arm mount (``arm_mount``), from one FK pass."""
        poses = frame_poses_batch(self.robot, np.asarray(q)[None], [self.robot.apex_frame, self.robot.armbase_frame])
        return poses[0, 0, :3, 3], poses[0, 1, :3, 3]

    def arm_mount(self, q: np.ndarray) -> np.ndarray:
        """World position of the arm's base_link frame (the shoulder axis foot)."""
        return frame_poses_batch(self.robot, np.asarray(q)[None], [self.robot.armbase_frame])[0, 0, :3, 3]

    def fraction(self, q: np.ndarray, target: Sphere) -> float:
        """The alpha-relaxed test of the paper: visible share of 100 fixed points of the ball."""
        self.counters.fov_checks += 1
        return visible_fraction(self.beam(q), target, self.occluder, self.alpha_samples)

    def sees(self, q: np.ndarray, target: Sphere, alpha: float) -> bool:
        """Goal acceptance: the exact predicate on the dense verification sample (never just the 100 points),
        after the 100-point test at alpha - 0.15 has let the beam through (``seeing`` of one state)."""
        return len(self.seeing(np.asarray(q, dtype=np.float64)[None], target, alpha, 1)) == 1

    def seeing(self, Q: np.ndarray, target: Sphere, alpha: float, limit: int) -> np.ndarray:
        """Indices (ascending) of the first ``limit`` states of Q for which ``sees`` holds (``seeing_beams`` on
        their FK beams, computed in one batch)."""
        Q = np.asarray(Q, dtype=np.float64).reshape(-1, self.robot.dof)
        if len(Q) == 0 or limit <= 0:
            return np.zeros(0, dtype=np.int64)
        apexes, axes = self.beams(Q)
        return self.seeing_beams(apexes, axes, target, alpha, limit)

    def seeing_beams(self, apexes: np.ndarray, axes: np.ndarray, target: Sphere, alpha: float, limit: int,
                     margin: float = 0.15) -> np.ndarray:
        """Indices (ascending) of the first ``limit`` placed beams that see the target: the cheap 100-point test
        at ``alpha - margin`` on all of them in one batch (early exit per beam), then the exact one (the dense
        sample at ``acceptance_threshold(alpha)``, early exit) in order on the beams that pass it."""
        apexes = np.asarray(apexes, dtype=np.float64).reshape(-1, 3)
        axes = np.asarray(axes, dtype=np.float64).reshape(-1, 3)
        if len(apexes) == 0 or limit <= 0:
            return np.zeros(0, dtype=np.int64)
        self.counters.fov_checks += len(apexes)
        cheap = sees_many(apexes, axes, self.fov, target, self.occluder, max(0.0, alpha - margin),
                          self.alpha_samples)
        threshold = acceptance_threshold(alpha)
        found = []
        for i in np.flatnonzero(cheap):
            if sees_exact(Cone(apexes[i], axes[i], self.fov), target, self.occluder, threshold):
                found.append(int(i))
                if len(found) >= limit:
                    break
        return np.asarray(found, dtype=np.int64)

    def beam_sees(self, apex: np.ndarray, axis: np.ndarray, target: Sphere, alpha: float) -> bool:
        """``sees`` for a beam placed at ``apex`` along ``axis`` (no state needed): the cone is symmetric about its
        axis, so every IK solution of that flashlight position and direction (any roll, any base) has this one
        cone, and goal lifting decides visibility once per position, before the IK."""
        return len(self.seeing_beams(apex, axis, target, alpha, 1)) == 1

    def exact_fraction(self, q: np.ndarray, target: Sphere) -> float:
        return visible_fraction_exact(self.beam(q), target, self.occluder)

    def line_of_sight_fraction(self, apex: np.ndarray, target: Sphere) -> float:
        """Share of the 100 target points whose segment from ``apex`` is clear and within range (beam ignored).

        FOV-RRT's "is close" oracle: the paper shoots rays from FK(c') to the points of P_S.
        """
        points = target.center + target.radius * self.alpha_samples
        in_range = np.linalg.norm(points - apex, axis=1) <= self.fov.range
        if not np.any(in_range):
            return 0.0
        clear = self.occluder.segments_clear_from(apex, points[in_range])
        return float(np.count_nonzero(clear)) / len(points)

    def first_with_line_of_sight(self, apexes: np.ndarray, target: Sphere, share: float) -> int:
        """Index of the first apex whose ``line_of_sight_fraction`` is >= ``share``, -1 if none (one kernel call,
        each apex stopping once its answer is known)."""
        key = (tuple(target.center.tolist()), float(target.radius), float(share))
        if self._sight_cache[0] != key:  # one target per query: its points and count are built once
            points = np.ascontiguousarray(target.center + target.radius * self.alpha_samples)
            self._sight_cache = (key, points, required_count(share, len(points)))
        _, points, need = self._sight_cache
        return self.occluder.first_seeing(apexes, points, self.fov.range, need)

    def candidates_in_beam(self, apexes: np.ndarray, axes: np.ndarray, target: Sphere, alpha: float) -> np.ndarray:
        """Cheap necessary condition for many beams at once: at least ~alpha of the ball's sample in the cone.

        Occlusion is ignored, so this only discards beams that cannot see enough; survivors are tested fully.
        """
        points = target.center + target.radius * self.alpha_samples[:: max(1, len(self.alpha_samples) // 25)]
        inside = np.empty(len(apexes), dtype=np.int64)
        cone_point_counts(np.ascontiguousarray(points), np.ascontiguousarray(apexes, dtype=np.float64),
                          np.ascontiguousarray(axes, dtype=np.float64), float(np.cos(self.fov.half_angle)),
                          float(self.fov.range), inside)
        return inside >= max(1, int(np.floor((alpha - 0.2) * len(points))))

    # ----- reachable volume of the beam apex ---------------------------------------------------------------------
    def reach(self) -> "ApexReach":
        """Bounds of where the beam apex can be, estimated once from FK of random states (with a margin)."""
        if getattr(self, "_reach", None) is None:
            rng = np.random.default_rng(7)
            qs = rng.uniform(self.lower, self.upper, size=(20000, self.robot.dof))
            if self.robot.n_base:
                qs[:, :3] = 0.0  # apex relative to a base at the origin, yaw 0
            apexes, _ = self.beams(qs)
            # The UR5 is symmetric about its base axis: the centre of the apex footprint is the mount's axis.
            anchor = np.zeros(3)
            anchor[:2] = 0.5 * (apexes[:, :2].min(axis=0) + apexes[:, :2].max(axis=0))
            radial = np.linalg.norm(apexes[:, :2] - anchor[:2], axis=1)
            self._reach = ApexReach(
                z_min=float(apexes[:, 2].min()) - 0.02, z_max=float(apexes[:, 2].max()) + 0.02,
                radial_max=float(radial.max()) + 0.02, mobile=bool(self.robot.n_base), anchor=anchor,
            )
        return self._reach


@dataclass(frozen=True)
class ApexReach:
    """Where the apex can go: a height band, and (fixed base) a horizontal radius about the arm's mount axis."""

    z_min: float
    z_max: float
    radial_max: float
    mobile: bool
    anchor: np.ndarray

    def contains(self, points: np.ndarray) -> np.ndarray:
        points = np.atleast_2d(points)
        ok = (points[:, 2] >= self.z_min) & (points[:, 2] <= self.z_max)
        if not self.mobile:
            ok &= np.linalg.norm(points[:, :2] - self.anchor[:2], axis=1) <= self.radial_max
        return ok
