"""A minimal URDF reader: the joint chain between two links and the collision geometry of its links.

Only what the planner needs is read: for every joint its type, parent/child link, origin (xyz + rpy), axis and
limits; for every link its collision elements (mesh file, scale, origin, or a box/cylinder/sphere primitive).
`package://<pkg>/<rest>` URIs are resolved against (1) the ament index, if ROS is installed, (2) the
`cmeel.prefix/share/<pkg>` tree of an installed Python distribution named `<pkg>` (this is where the
`example-robot-data` wheel puts its robots), (3) an ancestor directory of the URDF file named `<pkg>`, (4) the
packages vendored in `config/robots/<pkg>` (ur_description's URDFs and collision meshes). A mesh that none of them
has is an error naming the mesh and the directories searched.

URDF conventions used (ROS REP 103 / urdfdom): the origin of a joint is the pose of the child link frame in the
parent link frame at q = 0, ``T = Trans(xyz) * Rz(yaw) * Ry(pitch) * Rx(roll)`` (fixed-axis roll-pitch-yaw), and
the joint's motion is applied after that origin, about/along ``axis`` expressed in the child frame.
"""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


class UrdfError(ValueError):
    """The URDF file is missing, malformed or lacks a requested link/joint."""


def rpy_matrix(rpy) -> np.ndarray:
    """Rotation of URDF fixed-axis roll/pitch/yaw: ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def pose_matrix(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(4,4) homogeneous transform from a translation and URDF roll/pitch/yaw."""
    T = np.eye(4)
    T[:3, :3] = rpy_matrix(rpy)
    T[:3, 3] = np.asarray(xyz, dtype=np.float64).reshape(3)
    return T


@dataclass
class UrdfJoint:
    name: str
    type: str  # revolute | continuous | prismatic | fixed (others are rejected when used)
    parent: str
    child: str
    origin: np.ndarray  # (4,4)
    axis: np.ndarray  # (3,) unit
    lower: float = -np.inf
    upper: float = np.inf
    velocity: float = np.inf


@dataclass
class UrdfCollision:
    kind: str  # mesh | box | cylinder | sphere
    origin: np.ndarray  # (4,4) pose of the geometry in the link frame
    filename: str = ""  # resolved absolute path for meshes
    scale: np.ndarray = field(default_factory=lambda: np.ones(3))
    size: np.ndarray = field(default_factory=lambda: np.zeros(3))  # box size / (radius, length, 0) / (radius,0,0)


@dataclass
class Urdf:
    path: Path
    name: str
    joints: dict[str, UrdfJoint]
    collisions: dict[str, list[UrdfCollision]]  # link name -> collision elements
    links: tuple[str, ...]

    def chain(self, root: str, tip: str) -> list[UrdfJoint]:
        """Joints from `root` link down to `tip` link, in order (raises UrdfError if tip is not below root)."""
        by_child = {j.child: j for j in self.joints.values()}
        for link in (root, tip):
            if link not in self.links:
                raise UrdfError(f"{self.path}: no link named {link!r}")
        out: list[UrdfJoint] = []
        link = tip
        while link != root:
            joint = by_child.get(link)
            if joint is None:
                raise UrdfError(f"{self.path}: link {tip!r} is not below link {root!r}")
            out.append(joint)
            link = joint.parent
        return out[::-1]


def _floats(text: str | None, n: int, what: str, path: Path) -> np.ndarray:
    if text is None:
        return np.zeros(n)
    try:
        vals = np.array([float(v) for v in text.split()])
    except ValueError as exc:
        raise UrdfError(f"{path}: {what}: not numbers: {text!r}") from exc
    if vals.shape != (n,) or not np.all(np.isfinite(vals)):
        raise UrdfError(f"{path}: {what}: expected {n} finite numbers, got {text!r}")
    return vals


def _origin(elem, what: str, path: Path) -> np.ndarray:
    o = elem.find("origin")
    if o is None:
        return np.eye(4)
    return pose_matrix(_floats(o.get("xyz"), 3, f"{what} origin xyz", path), _floats(o.get("rpy"), 3, f"{what} rpy", path))


def package_share(package: str) -> Path | None:
    """Share directory of `package`: ament index first, then a pip distribution's `cmeel.prefix/share/<package>`."""
    try:  # a ROS install
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(package))
    except Exception:
        pass
    try:
        dist = importlib.metadata.distribution(package)
    except importlib.metadata.PackageNotFoundError:
        return None
    share = Path(str(dist.locate_file(f"cmeel.prefix/share/{package}")))
    return share if share.is_dir() else None


def resolve_uri(uri: str, relative_to: Path | None = None) -> Path:
    """Absolute path of a `package://`, `file://` or plain (possibly relative) file reference."""
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://") :].partition("/")
        share = package_share(package)
        if share is None and relative_to is not None:
            for parent in Path(relative_to).resolve().parents:
                if parent.name == package:
                    share = parent
                    break
        if share is None:
            from vistamp_ros.paths import config_dir

            vendored = config_dir() / "robots" / package
            share = vendored if vendored.is_dir() else None
        if share is None:
            raise UrdfError(f"cannot resolve {uri!r}: no ROS package, Python distribution or vendored package "
                            f"(config/robots/<name>) named {package!r}")
        return share / rest
    if uri.startswith("file://"):
        uri = uri[len("file://") :]
    p = Path(uri).expanduser()
    if not p.is_absolute() and relative_to is not None:
        p = Path(relative_to).parent / p
    return p


def load_urdf(path: Path) -> Urdf:
    """Parse `path`; mesh filenames come back resolved (existence is checked by the mesh loader)."""
    path = Path(path)
    if not path.is_file():
        raise UrdfError(f"URDF file not found: {path}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise UrdfError(f"{path}: not valid XML: {exc}") from exc
    if root.tag != "robot":
        raise UrdfError(f"{path}: root element is <{root.tag}>, expected <robot>")
    links = tuple(link.get("name", "") for link in root.findall("link"))
    joints: dict[str, UrdfJoint] = {}
    for j in root.findall("joint"):
        name = j.get("name", "")
        what = f"joint {name!r}"
        parent, child = j.find("parent"), j.find("child")
        if parent is None or child is None:
            raise UrdfError(f"{path}: {what} lacks <parent> or <child>")
        axis = _floats(j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0", 3, f"{what} axis", path)
        if np.linalg.norm(axis) == 0:
            raise UrdfError(f"{path}: {what} has a zero axis")
        lim = j.find("limit")
        lower, upper, vel = -np.inf, np.inf, np.inf
        if lim is not None:
            if j.get("type") != "continuous":  # a continuous joint's <limit> has no position limits (URDF spec)
                lower = float(lim.get("lower", "0"))
                upper = float(lim.get("upper", "0"))
            vel = float(lim.get("velocity", "inf"))
        joints[name] = UrdfJoint(
            name=name,
            type=j.get("type", ""),
            parent=parent.get("link", ""),
            child=child.get("link", ""),
            origin=_origin(j, what, path),
            axis=axis / np.linalg.norm(axis),
            lower=lower,
            upper=upper,
            velocity=vel,
        )
    collisions: dict[str, list[UrdfCollision]] = {}
    for link in root.findall("link"):
        lname = link.get("name", "")
        items = []
        for c in link.findall("collision"):
            what = f"link {lname!r} collision"
            geom = c.find("geometry")
            if geom is None or len(geom) == 0:
                raise UrdfError(f"{path}: {what} has no geometry")
            g = geom[0]
            origin = _origin(c, what, path)
            if g.tag == "mesh":
                fname = str(resolve_uri(g.get("filename", ""), relative_to=path))
                scale = _floats(g.get("scale"), 3, f"{what} scale", path) if g.get("scale") else np.ones(3)
                items.append(UrdfCollision("mesh", origin, filename=fname, scale=scale))
            elif g.tag == "box":
                items.append(UrdfCollision("box", origin, size=_floats(g.get("size"), 3, f"{what} box", path)))
            elif g.tag == "cylinder":
                size = np.array([float(g.get("radius", "nan")), float(g.get("length", "nan")), 0.0])
                items.append(UrdfCollision("cylinder", origin, size=size))
            elif g.tag == "sphere":
                items.append(UrdfCollision("sphere", origin, size=np.array([float(g.get("radius", "nan")), 0, 0])))
            else:
                raise UrdfError(f"{path}: {what}: unsupported geometry <{g.tag}>")
        collisions[lname] = items
    return Urdf(path=path, name=root.get("name", ""), joints=joints, collisions=collisions, links=links)
