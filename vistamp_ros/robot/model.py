"""The robot: joints, limits, C-space metric, the kinematic chain as flat arrays, and the collision model.

`load_robot("ur5_mobile")` reads `config/robots/ur5_mobile.yaml` (see that file for the format), the URDF it
names, and builds:

* joints ``q = (base_x, base_y, base_yaw, shoulder_pan_joint, ..., wrist_3_joint)`` (mobile, dof 9) or the six
  UR joints (fixed, dof 6); limits, velocity and acceleration limits, C-space weights;
* the serial chain ``world -> [base joints] -> mount (fixed) -> URDF joints root_link..tip_link -> flashlight
  apex (fixed)`` as arrays consumed by the numba kernels of `kinematics.py`. Frame 0 is the world; frame j+1 is
  the child frame of chain joint j;
* the collision links, in this order: ``base_box`` (mobile only; frame = the base frame after base_yaw, on the
  floor), the URDF `collision_links`, and ``flashlight`` (frame = tool0);
* the collision model (`collision_model.py`): meshes, sphere covers, self-collision pairs.

Chain joint types: 0 fixed, 1 revolute (rotation q about `axis`), 2 prismatic (translation q along `axis`), the
motion applied after the joint's origin: ``T_child = T_parent @ origin @ M(q)``.
"""

from __future__ import annotations

import math

import functools
from pathlib import Path

import numpy as np

from vistamp_ros.geometry.primitives import FieldOfView
from vistamp_ros.robot.collision_model import attach as attach_collision_model
from vistamp_ros.robot.spec import BASE_BOX, FLASHLIGHT, RobotError, RobotSpec, read_spec
from vistamp_ros.robot.urdf import UrdfError, load_urdf, pose_matrix, resolve_uri

__all__ = ["RobotModel", "RobotError", "OutOfBounds", "load_robot", "robot_path"]

FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


class OutOfBounds(ValueError):
    """A joint value beyond its limits by more than the tolerance (or not finite)."""

    def __init__(self, message: str, joint: str = "", value: float = float("nan")):
        super().__init__(message)
        self.joint = joint
        self.value = value


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


class RobotModel:
    """A loaded robot (immutable: its arrays are read-only; `load_robot` caches one object per file).

    Attributes (contract of docs/ARCHITECTURE.md, plus):
      name, source, urdf_path, dof, n_base, joint_names, arm_joint_names, base_joint_names,
      lower, upper, velocity_limits, acceleration_limits, joint_weights (dof,),
      fov: FieldOfView, flashlight_radius, flashlight_length, flashlight_mount (4,4) tool0 -> the flashlight's
      base (its body and beam along +z), flashlight_offset (4,4) tool0 -> apex (beam = +z),
      mount (4,4): pose of the arm root (base_link) in the base frame (mobile) or the world (fixed),
      base_box_size (3,) or None (box centred at (0, 0, size_z / 2) of the base frame),
      link_names (L,), link_frame (L,) chain frame index per collision link,
      chain_type, chain_qidx (J,) int64, chain_origin (J,4,4), chain_axis (J,3),
      base_frame (the base box frame; 0 = world for the fixed robot), armbase_frame (base_link), tool0_frame,
      apex_frame (chain frame indices),
      collision model: spheres_link (S,), spheres_local (S,3), spheres_radius (S,), link_meshes, link_boxes,
      self_collision_pairs (P,2) - see collision_model.py.
    """

    def __init__(self, spec: RobotSpec):
        self.spec = spec
        limits_file = spec.joint_limits_file
        self.limits_mtime_ns = limits_file.stat().st_mtime_ns if limits_file is not None else None
        self.name = spec.name
        self.source = spec.source
        src = str(spec.source)
        try:
            self.urdf_path = resolve_uri(spec.urdf, relative_to=spec.source)
            urdf = load_urdf(self.urdf_path)
        except UrdfError as exc:
            raise RobotError(f"{src}: arm.urdf: {exc}") from exc
        try:
            chain = urdf.chain(spec.root_link, spec.tip_link)
        except UrdfError as exc:
            raise RobotError(f"{src}: arm.root_link/arm.tip_link: {exc}") from exc
        self.urdf = urdf

        mobile = spec.base_type == "planar"
        self.n_base = 3 if mobile else 0
        self.base_joint_names = tuple(j.name for j in spec.base_joints)
        arm_joints = [j for j in chain if j.type != "fixed"]
        for j in chain:
            if j.type not in ("fixed", "revolute", "continuous", "prismatic"):
                raise RobotError(f"{src}: arm.urdf: joint {j.name!r} has unsupported type {j.type!r}")
        self.arm_joint_names = tuple(j.name for j in arm_joints)
        self.joint_names = self.base_joint_names + self.arm_joint_names
        self.dof = len(self.joint_names)

        # ---- limits
        lower, upper, vel, acc = [], [], [], []
        for b in spec.base_joints:
            lower.append(b.lower), upper.append(b.upper), vel.append(b.velocity), acc.append(b.acceleration)
        unknown = set(spec.position_limits) - set(self.arm_joint_names)
        if unknown:
            raise RobotError(f"{src}: arm.position_limits: unknown arm joints {sorted(unknown)}")
        unknown = set(spec.joint_limits) - set(self.arm_joint_names)
        if unknown:
            raise RobotError(f"{src}: arm.joint_limits: unknown arm joints {sorted(unknown)}")
        for j in arm_joints:
            lo, hi = j.lower, j.upper
            file = spec.joint_limits.get(j.name)
            if file is not None and file.lower is not None:  # the joint_limits file narrows the URDF's
                lo, hi = max(lo, file.lower), min(hi, file.upper)
            if j.name in spec.position_limits:
                nlo, nhi = spec.position_limits[j.name]
                if nlo < lo - 1e-9 or nhi > hi + 1e-9:
                    raise RobotError(
                        f"{src}: arm.position_limits.{j.name}: [{nlo}, {nhi}] widens the URDF limits [{lo}, {hi}]"
                    )
                lo, hi = nlo, nhi
            if not (np.isfinite(lo) and np.isfinite(hi)):
                raise RobotError(f"{src}: arm.position_limits.{j.name}: the URDF gives no finite limits; set them")
            if lo > hi:
                raise RobotError(f"{src}: arm.position_limits.{j.name}: lower limit {lo} > upper limit {hi}")
            lower.append(lo), upper.append(hi)
            file_vel = file.velocity if file is not None and file.velocity is not None else math.inf
            file_acc = file.acceleration if file is not None else None
            vel.append(min(spec.arm_velocity, file_vel, j.velocity))
            if not (math.isfinite(vel[-1]) and vel[-1] > 0):
                raise RobotError(f"{src}: {j.name} has no velocity limit (URDF, arm.joint_limits, arm.velocity_limit)")
            acc.append(file_acc if file_acc is not None else spec.arm_acceleration)
        self.lower = _readonly(np.array(lower, dtype=np.float64))
        self.upper = _readonly(np.array(upper, dtype=np.float64))
        # The arm's travel / retract pose (arm.stow_pose): planners sample base motions with it and retract goals to it.
        self.stow_arm = None
        if spec.stow_pose is not None:
            n_arm = len(self.arm_joint_names)
            if len(spec.stow_pose) != n_arm:
                raise RobotError(f"{src}: arm.stow_pose: expected {n_arm} joint angles, got {len(spec.stow_pose)}")
            lo, hi = self.lower[self.n_base:], self.upper[self.n_base:]
            if np.any(spec.stow_pose < lo) or np.any(spec.stow_pose > hi):
                raise RobotError(f"{src}: arm.stow_pose: {spec.stow_pose.tolist()} is outside the joint limits")
            self.stow_arm = _readonly(spec.stow_pose.copy())
        self.velocity_limits = _readonly(np.array(vel, dtype=np.float64))
        self.acceleration_limits = _readonly(np.array(acc, dtype=np.float64))

        unknown = set(spec.joint_weights) - set(self.joint_names)
        if unknown:
            raise RobotError(f"{src}: joint_weights: unknown joints {sorted(unknown)}")
        missing = [n for n in self.joint_names if n not in spec.joint_weights]
        if missing:
            raise RobotError(f"{src}: joint_weights: missing weights for {missing}")
        self.joint_weights = _readonly(np.array([spec.joint_weights[n] for n in self.joint_names]))

        # ---- flashlight and beam
        try:
            self.fov = FieldOfView.from_aperture_deg(spec.aperture_deg, spec.fov_range)
        except ValueError as exc:
            raise RobotError(f"{src}: flashlight.fov: {exc}") from exc
        self.flashlight_radius = spec.flashlight_radius
        self.flashlight_length = spec.flashlight_length
        self.flashlight_mount = _readonly(_link_to_tip(urdf, chain, spec, src) @ pose_matrix(spec.flashlight_xyz,
                                                                                               spec.flashlight_rpy))
        self.flashlight_offset = _readonly(self.flashlight_mount @ pose_matrix((0.0, 0.0, spec.flashlight_length)))
        self.mount = _readonly(pose_matrix(spec.mount_xyz, spec.mount_rpy))
        self.base_box_size = None if spec.base_box is None else _readonly(spec.base_box.copy())

        # ---- the chain
        types, qidx, origins, axes, names = [], [], [], [], []

        def add(name, jtype, origin, axis, qi):
            names.append(name), types.append(jtype), origins.append(origin), axes.append(axis), qidx.append(qi)

        if mobile:
            add("base_x", PRISMATIC, np.eye(4), np.array([1.0, 0, 0]), 0)
            add("base_y", PRISMATIC, np.eye(4), np.array([0, 1.0, 0]), 1)
            add("base_yaw", REVOLUTE, np.eye(4), np.array([0, 0, 1.0]), 2)
        add("mount", FIXED, self.mount, np.array([0, 0, 1.0]), -1)
        frame_of = {BASE_BOX: len(names) - 1 if mobile else 0, spec.root_link: len(names)}
        qi = self.n_base
        for j in chain:
            if j.type == "fixed":
                add(j.name, FIXED, j.origin, j.axis, -1)
            else:
                add(j.name, PRISMATIC if j.type == "prismatic" else REVOLUTE, j.origin, j.axis, qi)
                qi += 1
            frame_of[j.child] = len(names)
        add("flashlight_apex", FIXED, self.flashlight_offset, np.array([0, 0, 1.0]), -1)
        self.chain_joint_names = tuple(names)
        self.chain_type = _readonly(np.array(types, dtype=np.int64))
        self.chain_qidx = _readonly(np.array(qidx, dtype=np.int64))
        self.chain_origin = _readonly(np.array(origins, dtype=np.float64))
        self.chain_axis = _readonly(np.array(axes, dtype=np.float64))
        self.base_frame = frame_of[BASE_BOX]
        self.armbase_frame = frame_of[spec.root_link]
        self.tool0_frame = frame_of[spec.tip_link]
        self.apex_frame = len(names)

        link_names = ([BASE_BOX] if mobile else []) + list(spec.collision_links) + [FLASHLIGHT]
        frames = []
        for ln in link_names:
            if ln == FLASHLIGHT:
                frames.append(self.tool0_frame)
            elif ln not in frame_of:
                raise RobotError(f"{src}: arm.collision_links: {ln!r} is not on the chain {spec.root_link}..{spec.tip_link}")
            else:
                frames.append(frame_of[ln])
        self.link_names = tuple(link_names)
        self.link_frame = _readonly(np.array(frames, dtype=np.int64))
        self.frame_of_link = dict(frame_of)

        if len(self.arm_joint_names) != 6 or any(j.type == "prismatic" for j in arm_joints):
            raise RobotError(f"{src}: the arm has {len(self.arm_joint_names)} joints; the closed-form IK "
                             "(robot/ur_ik.py) is a 6-revolute-joint UR's")
        from vistamp_ros.robot.ik import IK_MODEL_TOLERANCE, ik_model_mismatch
        from vistamp_ros.robot.ur_dh import fit_ur_dh

        self.ur_dh, self.numeric_ik = fit_ur_dh(self), None
        pos_err, rot_err = ik_model_mismatch(self)
        if not (pos_err <= IK_MODEL_TOLERANCE and rot_err <= IK_MODEL_TOLERANCE):
            # not a UR (the closed form misses its poses by more than refinement closes): the numeric fallback
            from vistamp_ros.robot.numeric_ik import NumericIK

            self.numeric_ik = NumericIK.build(self)
            num_p, num_r = ik_model_mismatch(self)
            if not (num_p <= IK_MODEL_TOLERANCE and num_r <= IK_MODEL_TOLERANCE):
                raise RobotError(
                    f"{src}: arm.urdf {self.urdf_path}: no IK reaches this arm's tool0 poses: the UR IK (the UR DH "
                    f"chain fitted to it leaves {self.ur_dh.residual_m:.4g} m / {self.ur_dh.residual_rad:.4g} rad) "
                    f"misses by up to {pos_err:.4g} m / {rot_err:.4g} rad over 20 states, the numeric IK by "
                    f"{num_p:.4g} m / {num_r:.4g} rad (tolerance {IK_MODEL_TOLERANCE:g}): {root_link_tip(spec)}")
        attach_collision_model(self)
        self.content_hash = self._content_hash()

    @property
    def ik_summary(self) -> str:
        """Which IK serves this arm, in words (logs, vistamp-check-config): the UR closed form exact on the URDF,
        the closed form refined on it (a calibrated description), or the numeric fallback."""
        dh = self.ur_dh
        lengths = (f"UR DH fit d1 {dh.d[0]:.5f} a2 {dh.a[1]:.5f} a3 {dh.a[2]:.5f} d4 {dh.d[3]:.5f} d5 {dh.d[4]:.5f} "
                   f"d6 {dh.d[5]:.5f} m")
        if self.numeric_ik is not None:
            return f"numeric IK (no UR chain fits: the best leaves {dh.residual_m:.2g} m / {dh.residual_rad:.2g} rad)"
        if dh.exact:
            return f"{lengths}, exact: the closed-form IK as is"
        return (f"{lengths}, residual {dh.residual_m:.2g} m / {dh.residual_rad:.2g} rad: IK solutions refined on the "
                "URDF")

    def _content_hash(self) -> str:
        """sha256 of everything a stored roadmap's validity and FOVs depend on: the chain (a calibrated description
        moves it), the collision spheres and pairs, the beam, limits and metric."""
        import hashlib

        h = hashlib.sha256(self.name.encode())
        for a in (self.chain_type, self.chain_qidx, self.chain_origin, self.chain_axis, self.flashlight_offset,
                  self.spheres_local, self.spheres_radius, self.spheres_frame, self.self_collision_pairs,
                  self.lower, self.upper, self.joint_weights, np.array([self.fov.half_angle, self.fov.range])):
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest()

    # ------------------------------------------------------------------ limits and metric
    @property
    def is_mobile(self) -> bool:
        return self.n_base == 3

    def within_limits(self, q, tol: float = 0.0) -> np.ndarray | bool:
        """True where every joint of q ((dof,) or (N,dof)) is within [lower - tol, upper + tol]."""
        q = np.asarray(q, dtype=np.float64)
        ok = np.all((q >= self.lower - tol) & (q <= self.upper + tol), axis=-1)
        return bool(ok) if q.ndim == 1 else ok

    def winding_offset(self, q) -> np.ndarray:
        """Multiples of 2 pi per joint (dof,) such that ``q - offset`` is the in-limit copy of ``q`` nearest the
        stow pose (else the middle of the range) in every arm joint whose range spans more than 2 pi.

        Only shifts that keep the stow pose's copy (stow + offset) within the limits are used. Collision and the
        beam depend on the arm's angles only modulo 2 pi, so a path from ``q - offset`` shifted by ``offset`` is a
        path from ``q``. The shift matters: a UR5 shoulder cannot turn a full circle (the arm
        would pass through its base and the floor), so each winding of it is a separate sheet of C-space, and the
        planners' stow slice, IK goals and roadmap live in the sheet nearest the stow pose.
        """
        q = np.asarray(q, dtype=np.float64).reshape(self.dof)
        tau = 2.0 * np.pi
        offset = np.zeros(self.dof)
        ref = (0.5 * (self.lower + self.upper)).copy()
        if self.stow_arm is not None:
            ref[self.n_base:] = self.stow_arm
        for j in range(self.n_base, self.dof):
            if self.upper[j] - self.lower[j] <= tau:
                continue
            k = np.arange(np.ceil((q[j] - self.upper[j]) / tau), np.floor((q[j] - self.lower[j]) / tau) + 1)
            # ... and keep the stow pose's shifted copy within the limits too, so that the path may pass through it
            k = k[(ref[j] + tau * k >= self.lower[j]) & (ref[j] + tau * k <= self.upper[j])]
            if len(k):
                offset[j] = tau * k[np.argmin(np.abs(q[j] - tau * k - ref[j]))]
        return offset

    def sheet_window(self, q) -> tuple[np.ndarray, np.ndarray] | None:
        """For a state already in its stow-nearest winding (``q - winding_offset(q)``): the joint window (lower,
        upper) (dof,) that keeps every arm joint within pi of ``q`` where ``q`` is still more than pi from the stow
        pose, i.e. where the stow pose's copy in ``q``'s winding lies outside the limits (a UR shoulder at -2 pi + a
        little: its upper arm cannot swing through the base to the stow pose's sheet, so goals and roadmap paths
        must stay in the start's). None when no joint is in that case."""
        q = np.asarray(q, dtype=np.float64).reshape(self.dof)
        if self.stow_arm is None:
            return None
        lo, hi = self.lower.copy(), self.upper.copy()
        trapped = False
        for j in range(self.n_base, self.dof):
            if self.upper[j] - self.lower[j] > 2.0 * np.pi and abs(q[j] - self.stow_arm[j - self.n_base]) > np.pi:
                lo[j], hi[j] = max(lo[j], q[j] - np.pi), min(hi[j], q[j] + np.pi)
                trapped = True
        return (lo, hi) if trapped else None

    def clamp(self, q, tol: float = 1e-3) -> np.ndarray:
        """Clip q ((dof,) or (N,dof)) into the limits; values more than `tol` outside raise `OutOfBounds`.

        Meant for states that left the box by rounding (interpolation, IK wrap-around), never to hide real
        violations. Non-finite values raise as well.
        """
        q = np.array(q, dtype=np.float64)
        if q.shape[-1:] != (self.dof,) or q.ndim not in (1, 2):
            raise ValueError(f"{self.name}: expected shape ({self.dof},) or (N, {self.dof}), got {q.shape}")
        bad = ~np.isfinite(q) | (q < self.lower - tol) | (q > self.upper + tol)
        if bad.any():
            idx = np.argwhere(bad)[0]
            j = int(idx[-1])
            v = float(q[tuple(idx)])
            raise OutOfBounds(
                f"{self.name}: joint {self.joint_names[j]} = {v!r} is outside "
                f"[{self.lower[j]}, {self.upper[j]}] by more than {tol}",
                joint=self.joint_names[j],
                value=v,
            )
        return np.clip(q, self.lower, self.upper)

    def distance(self, q0, q1) -> np.ndarray | float:
        """Weighted C-space distance sqrt(sum_i (w_i (q1_i - q0_i))^2); broadcasts over leading axes.

        No angle wrap-around: the UR joints have +-2 pi limits (two revolutions, each angle is a different state of
        the cables) and base_yaw is a plain [-pi, pi] interval.
        """
        d = (np.asarray(q1, dtype=np.float64) - np.asarray(q0, dtype=np.float64)) * self.joint_weights
        out = np.sqrt(np.einsum("...i,...i->...", d, d))
        return float(out) if out.ndim == 0 else out

    def sample(self, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
        """Uniform states in the joint limits: (dof,) or (n, dof)."""
        shape = (self.dof,) if n is None else (n, self.dof)
        return rng.uniform(self.lower, self.upper, size=shape)

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, dof={self.dof}, links={len(self.link_names)}, spheres={len(self.spheres_radius)})"


def _link_to_tip(urdf, chain, spec: RobotSpec, src: str) -> np.ndarray:
    """(4, 4) pose of ``flashlight.link`` in the tip link's frame; the link must be rigid with the tip (on the chain
    after its last moving joint)."""
    last = max(i for i, j in enumerate(chain) if j.type != "fixed")
    rigid = [chain[last].child] + [j.child for j in chain[last + 1:]]
    if spec.flashlight_link not in rigid:
        raise RobotError(f"{src}: flashlight.link: {spec.flashlight_link!r} is not a link rigid with "
                         f"{spec.tip_link!r} on the chain (one of {rigid})")
    pose = {rigid[0]: np.eye(4)}  # in the frame of the last moving joint's child
    for j in chain[last + 1:]:
        pose[j.child] = pose[j.parent] @ j.origin
    return np.linalg.inv(pose[spec.tip_link]) @ pose[spec.flashlight_link]


def root_link_tip(spec: RobotSpec) -> str:
    return f"the chain {spec.root_link}..{spec.tip_link}"


def robot_path(name_or_path) -> Path:
    """A bare name resolves to `<config_dir>/robots/<name>.yaml`; anything with a suffix or a slash is a path."""
    s = str(name_or_path)
    if isinstance(name_or_path, Path) or "/" in s or s.endswith((".yaml", ".yml")):
        return Path(s).expanduser().resolve()
    from vistamp_ros.paths import config_dir

    path = config_dir() / "robots" / f"{s}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in (config_dir() / "robots").glob("*.yaml"))
        raise RobotError(f"{path}: unknown robot {s!r}; known robots: {known}")
    return path


@functools.lru_cache(maxsize=16)
def _load_cached(path: str, mtime_ns: int, urdf: str | None = None) -> RobotModel:
    spec = read_spec(Path(path))
    if urdf is not None:
        spec.urdf = urdf
    return RobotModel(spec)


def load_robot(name_or_path, urdf: str | Path | None = None) -> RobotModel:
    """Load (and cache per file and modification time) a robot by name (`ur5_mobile`, `ur5_fixed`) or yaml path.

    ``urdf``: a URDF file used instead of the robot file's ``arm.urdf`` (the description the cell publishes on
    ``/robot_description``, calibrated; `ros/robot_description.py`); the rest of the robot file (collision links,
    limits, flashlight, base) applies to it."""
    path = robot_path(name_or_path)
    if not path.is_file():
        raise RobotError(f"{path}: robot file not found")
    override = None if urdf is None else str(Path(urdf).resolve())
    model = _load_cached(str(path), path.stat().st_mtime_ns, override)
    limits = model.spec.joint_limits_file
    if limits is not None and (not limits.is_file() or limits.stat().st_mtime_ns != model.limits_mtime_ns):
        _load_cached.cache_clear()  # the joint_limits file it read has changed since
        model = _load_cached(str(path), path.stat().st_mtime_ns, override)
    return model
