"""The world a query plans in (OMPL's SpaceInformation): robot, scene, collision checkers, occluder, beam, FK.

Built once per (robot, scene, beam), read-only during a query, and replaced as a whole when the scene changes:
nothing of a query (start, target, counters, deadline) is stored here (see ``query.Query``). Two checkers:
``fast`` is the conservative sphere-model tier the planners' loops use, ``exact`` the mesh tier the verifier uses
(and, for a start only the sphere model calls colliding, the edges leaving it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.collision.fast import FastChecker
from vistamp_ros.geometry.primitives import Cone, FieldOfView
from vistamp_ros.planning.base_reach import BaseCells
from vistamp_ros.robot.kinematics import flashlight_ray, flashlight_rays, frame_poses_batch
from vistamp_ros.robot.model import RobotModel
from vistamp_ros.scene.model import Scene
from vistamp_ros.scene.solids import SolidTester
from vistamp_ros.visibility.raycast import Occluder


@dataclass(frozen=True)
class WorldOptions:
    # The paper's bisection resolution for edge checks, in the robot's weighted C-space metric.
    edge_resolution: float = 0.01
    # The apex-reach estimate: FK of this many random states (20k bound the UR5's apex to ~1 cm), drawn from this
    # seed, plus a margin (m).
    reach_samples: int = 20000
    reach_seed: int = 7
    reach_margin: float = 0.02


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


class World:
    """Everything a planner reads of the world. ``fast``/``exact``/``occluder`` may be passed in to share them
    between worlds of the same scene."""

    def __init__(self, robot: RobotModel, scene: Scene, fov: FieldOfView | None = None,
                 options: WorldOptions = WorldOptions(), fast: FastChecker | None = None,
                 exact: ExactChecker | None = None, occluder: Occluder | None = None) -> None:
        self.robot = robot
        self.scene = scene
        self.fov = fov if fov is not None else robot.fov
        self.options = options
        self.edge_resolution = options.edge_resolution
        self.fast = fast if fast is not None else FastChecker(robot, scene)
        self.exact = exact if exact is not None else ExactChecker(robot, scene)
        self.occluder = occluder if occluder is not None else Occluder(scene)
        self.solids = SolidTester(scene)  # points inside obstacles (targets, goal positions)
        self.scene_version = scene.content_hash()  # what roadmap node validity is recorded against
        self.lower = np.asarray(robot.lower, dtype=np.float64)
        self.upper = np.asarray(robot.upper, dtype=np.float64)
        self.sample_lower, self.sample_upper = self._sampling_box()
        self.reach = self._apex_reach()
        # where a mobile base stands free with the arm stowed (base_reach.DrivableBases; ~6k fast checks, once)
        self.base_cells = (BaseCells.compute(self, np.asarray(robot.stow_arm, dtype=np.float64))
                           if robot.n_base and robot.stow_arm is not None else None)

    def _sampling_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint limits, with the planar base's x, y narrowed to the scene's workspace."""
        lo, hi = self.lower.copy(), self.upper.copy()
        if self.robot.n_base:
            lo[:2] = np.maximum(lo[:2], self.scene.workspace_lo[:2])
            hi[:2] = np.minimum(hi[:2], self.scene.workspace_hi[:2])
        return lo, hi

    def _apex_reach(self) -> ApexReach:
        """Bounds of where the beam apex can be, from FK of random states (with a margin)."""
        o = self.options
        qs = np.random.default_rng(o.reach_seed).uniform(self.lower, self.upper, size=(o.reach_samples,
                                                                                       self.robot.dof))
        if self.robot.n_base:
            qs[:, :3] = 0.0  # apex relative to a base at the origin, yaw 0
        apexes, _ = self.beams(qs)
        # The UR5 is symmetric about its base axis: the centre of the apex footprint is the mount's axis.
        anchor = np.zeros(3)
        anchor[:2] = 0.5 * (apexes[:, :2].min(axis=0) + apexes[:, :2].max(axis=0))
        radial = np.linalg.norm(apexes[:, :2] - anchor[:2], axis=1)
        m = o.reach_margin
        return ApexReach(z_min=float(apexes[:, 2].min()) - m, z_max=float(apexes[:, 2].max()) + m,
                         radial_max=float(radial.max()) + m, mobile=bool(self.robot.n_base), anchor=anchor)

    # ----- C-space -----------------------------------------------------------------------------------------------
    def sample(self, rng: np.random.Generator, n: int, arm: np.ndarray | None = None,
               arm_share: float = 0.0, within=None) -> np.ndarray:
        """``n`` uniform states of the sampling box (intersected with ``within``, a ``JointBox``, if given); for a
        mobile robot, a share ``arm_share`` of them keeps the arm joints at ``arm`` (a slice of C-space where only the
        base moves; None: plain uniform sampling). Fixed robots always sample uniformly."""
        lo, hi = self.sample_lower, self.sample_upper
        if within is not None:
            lo, hi = np.maximum(lo, within.lo), np.minimum(hi, within.hi)
        q = rng.uniform(lo, hi, size=(n, self.robot.dof))
        if self.robot.n_base and arm is not None and arm_share > 0:
            keep = rng.random(n) < arm_share
            q[keep, self.robot.n_base:] = arm
        return q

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

    # ----- beam --------------------------------------------------------------------------------------------------
    def beam(self, q: np.ndarray) -> Cone:
        apex, axis = flashlight_ray(self.robot, q)
        return Cone(apex, axis, self.fov)

    def beams(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(apexes (N, 3), axes (N, 3)) of the beams of states (N, dof), one FK batch."""
        return flashlight_rays(self.robot, qs)

    def apex_and_mount(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions of the beam apex and of the arm mount (the arm's base_link), from one FK pass."""
        poses = frame_poses_batch(self.robot, np.asarray(q)[None], [self.robot.apex_frame, self.robot.armbase_frame])
        return poses[0, 0, :3, 3], poses[0, 1, :3, 3]
