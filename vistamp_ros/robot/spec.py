"""Reading and validating a robot yaml (`config/robots/<name>.yaml`) into plain numbers.

Every problem raises `RobotError` whose message names the file, the entry (e.g. ``base.joints.base_x.lower``) and
what is wrong. The file format is documented by the shipped `ur5_mobile.yaml` / `ur5_fixed.yaml`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

BASE_JOINTS = ("base_x", "base_y", "base_yaw")
FLASHLIGHT = "flashlight"
BASE_BOX = "base_box"


class RobotError(ValueError):
    """A robot description that cannot be used; the message names file, entry and problem."""


@dataclass
class JointSpec:
    name: str
    lower: float
    upper: float
    velocity: float
    acceleration: float


@dataclass
class RobotSpec:
    source: Path
    name: str
    urdf: str
    root_link: str
    tip_link: str
    collision_links: list[str]
    position_limits: dict[str, tuple[float, float]]
    arm_velocity: float
    arm_acceleration: float
    base_type: str  # planar | fixed
    base_joints: list[JointSpec]
    base_box: np.ndarray | None  # (3,) size
    mount_xyz: np.ndarray
    mount_rpy: np.ndarray
    flashlight_radius: float | None  # a cylinder's radius, or None for a box / mesh
    flashlight_length: float  # the apex's distance from the flashlight's base along its +z
    flashlight_link: str  # the link the flashlight is bolted to (default: arm.tip_link)
    flashlight_xyz: np.ndarray  # its base's pose in that link; body and beam along its +z
    flashlight_rpy: np.ndarray
    aperture_deg: float
    fov_range: float
    joint_weights: dict[str, float]  # already scaled
    sphere_margin: float
    sphere_counts: dict[str, int]
    base_box_cells: tuple[int, int, int] = (3, 3, 2)
    stow_pose: np.ndarray | None = None  # arm joints of the travel / retract pose (None: not given)
    joint_limits: dict = field(default_factory=dict)  # arm joint -> JointLimits from arm.joint_limits (a file)
    joint_limits_file: Path | None = None
    excluded_pairs: list[tuple[str, str]] = field(default_factory=list)  # collision.excluded_pairs
    flashlight_box: np.ndarray | None = None  # (3,) size; its base face centred on the flashlight's base
    flashlight_mesh: Path | None = None  # a mesh in the flashlight's base frame
    flashlight_mesh_scale: np.ndarray = field(default_factory=lambda: np.ones(3))
    extra: dict = field(default_factory=dict)


class _Reader:
    def __init__(self, source: Path):
        self.source = source

    def fail(self, entry: str, problem: str):
        raise RobotError(f"{self.source}: {entry}: {problem}")

    def mapping(self, d, key: str, entry: str, required: bool = True) -> dict:
        if not isinstance(d, dict) or key not in d:
            if required:
                self.fail(entry, "missing required entry")
            return {}
        v = d[key]
        if not isinstance(v, dict):
            self.fail(entry, f"expected a mapping, got {type(v).__name__}")
        return v

    def string(self, d, key: str, entry: str) -> str:
        if key not in d:
            self.fail(entry, "missing required entry")
        v = d[key]
        if not isinstance(v, str) or not v:
            self.fail(entry, f"expected a non-empty string, got {v!r}")
        return v

    def number(self, d, key: str, entry: str, default=None, positive: bool = False) -> float:
        if key not in d:
            if default is None:
                self.fail(entry, "missing required entry")
            return float(default)
        v = d[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(entry, f"expected a finite number, got {v!r}")
        if positive and not v > 0:
            self.fail(entry, f"must be positive, got {v!r}")
        return float(v)

    def vector(self, d, key: str, entry: str, n: int, default=None) -> np.ndarray:
        if key not in d:
            if default is None:
                self.fail(entry, "missing required entry")
            return np.asarray(default, dtype=np.float64)
        v = d[key]
        ok = isinstance(v, (list, tuple)) and len(v) == n
        ok = ok and all(not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x) for x in v)
        if not ok:
            self.fail(entry, f"expected a list of {n} finite numbers, got {v!r}")
        return np.asarray(v, dtype=np.float64)

    def interval(self, lo: float, hi: float, entry: str):
        if lo > hi:
            self.fail(entry, f"lower limit {lo} > upper limit {hi}")


def read_spec(path: Path) -> RobotSpec:
    """Parse and validate the yaml at `path` (no URDF access yet)."""
    r = _Reader(path)
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise RobotError(f"{path}: cannot read robot file: {exc}") from exc
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise RobotError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(doc, dict):
        r.fail("<top level>", "expected a mapping")
    name = r.string(doc, "name", "name")

    arm = r.mapping(doc, "arm", "arm")
    urdf = r.string(arm, "urdf", "arm.urdf")
    root_link = r.string(arm, "root_link", "arm.root_link")
    tip_link = r.string(arm, "tip_link", "arm.tip_link")
    links = arm.get("collision_links")
    if not isinstance(links, list) or not links or not all(isinstance(x, str) for x in links):
        r.fail("arm.collision_links", f"expected a non-empty list of link names, got {links!r}")
    limits = {}
    for jname, val in r.mapping(arm, "position_limits", "arm.position_limits", required=False).items():
        entry = f"arm.position_limits.{jname}"
        lo, hi = r.vector({jname: val}, jname, entry, 2)
        r.interval(lo, hi, entry)
        limits[str(jname)] = (float(lo), float(hi))
    joint_limits, file = {}, None
    if "joint_limits" in arm:
        from vistamp_ros.robot.joint_limits import read_joint_limits
        from vistamp_ros.robot.urdf import resolve_uri

        ref = r.string(arm, "joint_limits", "arm.joint_limits")
        try:
            file = resolve_uri(ref, relative_to=Path(path))
        except Exception as exc:  # noqa: BLE001 - UrdfError, OSError: a reference that cannot be resolved
            r.fail("arm.joint_limits", f"cannot resolve {ref!r}: {exc}")
        if not file.is_file():  # a relative path beside a copied robot file: the shipped ones
            from vistamp_ros.paths import config_dir

            shipped = config_dir() / "robots" / ref
            file = shipped if not Path(ref).is_absolute() and shipped.is_file() else file
        joint_limits = read_joint_limits(file, RobotError)
    # with a joint_limits file the velocity limit may come from it alone (inf: the file's and the URDF's)
    arm_vel = r.number(arm, "velocity_limit", "arm.velocity_limit", positive=True,
                       default=math.inf if joint_limits else None)
    arm_acc = r.number(arm, "acceleration_limit", "arm.acceleration_limit", positive=True)
    stow = arm.get("stow_pose")
    if stow is not None:
        ok = isinstance(stow, list) and all(
            not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x) for x in stow)
        if not ok or not stow:
            r.fail("arm.stow_pose", f"expected a list of finite joint angles, got {stow!r}")
        stow = np.asarray(stow, dtype=np.float64)

    base = r.mapping(doc, "base", "base")
    btype = r.string(base, "type", "base.type")
    if btype not in ("planar", "fixed"):
        r.fail("base.type", f"expected 'planar' or 'fixed', got {btype!r}")
    mount = r.mapping(base, "mount", "base.mount")
    mount_xyz = r.vector(mount, "xyz", "base.mount.xyz", 3)
    mount_rpy = r.vector(mount, "rpy", "base.mount.rpy", 3, default=(0.0, 0.0, 0.0))
    base_joints: list[JointSpec] = []
    box = None
    if btype == "planar":
        joints = r.mapping(base, "joints", "base.joints")
        for jname in BASE_JOINTS:
            e = f"base.joints.{jname}"
            j = r.mapping(joints, jname, e)
            lo, hi = r.number(j, "lower", f"{e}.lower"), r.number(j, "upper", f"{e}.upper")
            r.interval(lo, hi, e)
            vel = r.number(j, "velocity", f"{e}.velocity", positive=True)
            acc = r.number(j, "acceleration", f"{e}.acceleration", positive=True)
            base_joints.append(JointSpec(jname, lo, hi, vel, acc))
        unknown = set(joints) - set(BASE_JOINTS)
        if unknown:
            r.fail("base.joints", f"unknown joints {sorted(unknown)}; a planar base has {list(BASE_JOINTS)}")
        box_d = r.mapping(base, "box", "base.box")
        box = r.vector(box_d, "size", "base.box.size", 3)
        if not np.all(box > 0):
            r.fail("base.box.size", f"sizes must be positive, got {box.tolist()}")

    fl = r.mapping(doc, "flashlight", "flashlight")
    shapes = [k for k in ("radius", "box", "mesh") if k in fl]
    if len(shapes) != 1:
        r.fail("flashlight", f"give the tool's geometry as exactly one of radius (a cylinder of that radius and the "
                             f"length), box ([x, y, z]) or mesh ({{file, scale}}); got {shapes or 'none'}")
    radius = r.number(fl, "radius", "flashlight.radius", positive=True) if "radius" in fl else None
    fl_box, fl_mesh, fl_scale = None, None, np.ones(3)
    if "box" in fl:
        fl_box = r.vector(fl, "box", "flashlight.box", 3)
        if not np.all(fl_box > 0):
            r.fail("flashlight.box", f"sizes must be positive, got {fl_box.tolist()}")
    if "mesh" in fl:
        from vistamp_ros.robot.urdf import resolve_uri

        m = r.mapping(fl, "mesh", "flashlight.mesh")
        ref = r.string(m, "file", "flashlight.mesh.file")
        try:
            fl_mesh = resolve_uri(ref, relative_to=Path(path))
        except Exception as exc:  # noqa: BLE001 - UrdfError: a package that cannot be resolved
            r.fail("flashlight.mesh.file", f"cannot resolve {ref!r}: {exc}")
        if not fl_mesh.is_file():
            r.fail("flashlight.mesh.file", f"mesh not found: {fl_mesh}")
        fl_scale = r.vector(m, "scale", "flashlight.mesh.scale", 3, default=(1.0, 1.0, 1.0))
    length = r.number(fl, "length", "flashlight.length", positive=True)
    fov = r.mapping(fl, "fov", "flashlight.fov")
    aperture = r.number(fov, "aperture_deg", "flashlight.fov.aperture_deg", positive=True)
    if not aperture < 180.0:
        r.fail("flashlight.fov.aperture_deg", f"must be below 180, got {aperture}")
    fov_range = r.number(fov, "range", "flashlight.fov.range", positive=True)
    fl_link = r.string(fl, "link", "flashlight.link") if "link" in fl else tip_link
    fl_mount = r.mapping(fl, "mount", "flashlight.mount", required=False)
    fl_xyz = r.vector(fl_mount, "xyz", "flashlight.mount.xyz", 3, default=(0.0, 0.0, 0.0))
    fl_rpy = r.vector(fl_mount, "rpy", "flashlight.mount.rpy", 3, default=(0.0, 0.0, 0.0))

    w = r.mapping(doc, "joint_weights", "joint_weights")
    scale = r.number(w, "scale", "joint_weights.scale", default=1.0, positive=True)
    weights = {}
    for k in w:
        if k != "scale":
            weights[str(k)] = r.number(w, k, f"joint_weights.{k}", positive=True) * scale

    col = r.mapping(doc, "collision", "collision")
    margin = r.number(col, "sphere_margin", "collision.sphere_margin", default=0.001)
    if margin < 0:
        r.fail("collision.sphere_margin", f"must be >= 0, got {margin}")
    counts = {}
    for k, v in r.mapping(col, "spheres", "collision.spheres").items():
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            r.fail(f"collision.spheres.{k}", f"expected a positive integer, got {v!r}")
        counts[str(k)] = v
    for link in [*links, FLASHLIGHT]:
        if link not in counts:
            r.fail(f"collision.spheres.{link}", "missing required entry (sphere count of this link)")
    excluded = []
    pairs = col.get("excluded_pairs", [])
    if not isinstance(pairs, list):
        r.fail("collision.excluded_pairs", f"expected a list of [link, link] pairs, got {pairs!r}")
    for i, pair in enumerate(pairs):
        names = [*links, FLASHLIGHT, BASE_BOX]
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(x, str) for x in pair)):
            r.fail(f"collision.excluded_pairs[{i}]", f"expected [link, link], got {pair!r}")
        unknown = [x for x in pair if x not in names]
        if unknown:
            r.fail(f"collision.excluded_pairs[{i}]", f"{unknown} not among the collision links {names}")
        excluded.append((pair[0], pair[1]))
    cells = (3, 3, 2)
    if "base_box_cells" in col:
        c = r.vector(col, "base_box_cells", "collision.base_box_cells", 3)
        if not np.all((c >= 1) & (c == np.round(c))):
            r.fail("collision.base_box_cells", f"expected 3 positive integers, got {c.tolist()}")
        cells = tuple(int(x) for x in c)

    return RobotSpec(
        source=Path(path),
        name=name,
        urdf=urdf,
        root_link=root_link,
        tip_link=tip_link,
        collision_links=list(links),
        position_limits=limits,
        arm_velocity=arm_vel,
        arm_acceleration=arm_acc,
        base_type=btype,
        base_joints=base_joints,
        base_box=box,
        mount_xyz=mount_xyz,
        mount_rpy=mount_rpy,
        flashlight_radius=radius,
        flashlight_length=length,
        flashlight_link=fl_link,
        flashlight_xyz=fl_xyz,
        flashlight_rpy=fl_rpy,
        aperture_deg=aperture,
        fov_range=fov_range,
        joint_weights=weights,
        sphere_margin=margin,
        sphere_counts=counts,
        base_box_cells=cells,
        stow_pose=stow,
        joint_limits=joint_limits,
        joint_limits_file=file,
        excluded_pairs=excluded,
        flashlight_box=fl_box,
        flashlight_mesh=fl_mesh,
        flashlight_mesh_scale=fl_scale,
    )
