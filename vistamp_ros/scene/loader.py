"""Load a scene YAML file into a ``Scene`` (format: ``config/scenes/README.md``).

Every problem raises ``SceneError`` naming the file, the entry (``boxes[3] 'wall_n'``) and what is wrong.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from vistamp_ros.paths import config_dir
from vistamp_ros.scene.macros import expand_open_box, expand_wall
from vistamp_ros.scene.model import MeshObstacle, Scene, StartState, TargetRegion

_TOP = {"name", "description", "workspace", "default_robot", "boxes", "walls", "open_boxes", "spheres",
        "meshes", "target_regions", "start_states"}
_TOL = 1e-9


class SceneError(ValueError):
    """A scene file is missing or malformed."""


def scenes_dir() -> Path:
    return config_dir() / "scenes"


def builtin_scenes() -> list[str]:
    """Names of the scenes shipped in ``config/scenes``."""
    return sorted(p.stem for p in scenes_dir().glob("*.yaml"))


def resolve_scene_path(name_or_path) -> Path:
    """A bare name (no ``/``, no suffix) means ``config/scenes/<name>.yaml``; anything else is a path."""
    text = str(name_or_path)
    if "/" not in text and "\\" not in text and not text.endswith((".yaml", ".yml")):
        path = scenes_dir() / f"{text}.yaml"
        if not path.is_file():
            raise SceneError(f"no built-in scene {text!r} (have: {', '.join(builtin_scenes())}); looked for {path}")
        return path
    path = Path(text)
    if not path.is_file():
        raise SceneError(f"{path}: scene file not found")
    return path


def load_scene(name_or_path) -> Scene:
    path = resolve_scene_path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise SceneError(f"{path}: not valid YAML: {exc}") from exc
    return _Parser(path).scene(data)


class _Parser:
    def __init__(self, path: Path):
        self.path = path
        self.names: dict[str, dict[str, str]] = {}  # namespace -> name -> entry that defined it

    # -- helpers -------------------------------------------------------------------------------------------
    def fail(self, where: str, problem: str):
        raise SceneError(f"{self.path}: {where}: {problem}" if where else f"{self.path}: {problem}")

    def keys(self, entry, where: str, required: set, optional: set = frozenset()) -> dict:
        if not isinstance(entry, dict):
            self.fail(where, f"expected a mapping, got {type(entry).__name__}")
        missing = sorted(required - entry.keys())
        if missing:
            self.fail(where, f"missing key{'s' if len(missing) > 1 else ''} {', '.join(map(repr, missing))}")
        unknown = sorted(set(map(str, entry.keys())) - required - optional)
        if unknown:
            self.fail(where, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted(required | optional))})")
        return entry

    def number(self, value, where: str, what: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"{what} must be a number, got {value!r}")
        if not math.isfinite(value):
            self.fail(where, f"{what} must be finite, got {value!r}")
        return float(value)

    def vector(self, value, where: str, what: str, n: int | None = 3) -> np.ndarray:
        if not isinstance(value, (list, tuple)):
            count = f"{n} " if n else ""
            self.fail(where, f"{what} must be a list of {count}numbers, got {value!r}")
        if (n is not None and len(value) != n) or len(value) == 0:
            self.fail(where, f"{what} must have {n or 'at least 1'} numbers, got {len(value)}")
        return np.array([self.number(v, where, f"{what}[{i}]") for i, v in enumerate(value)])

    def string(self, value, where: str, what: str) -> str:
        if not isinstance(value, str) or not value:
            self.fail(where, f"{what} must be a non-empty string, got {value!r}")
        return value

    def claim(self, namespace: str, name: str, where: str):
        seen = self.names.setdefault(namespace, {})
        if name in seen:
            self.fail(where, f"duplicate name {name!r} (already used by {seen[name]})")
        seen[name] = where

    def entries(self, data: dict, section: str):
        """(label, entry) for each item of a list section; the label carries the name when there is one."""
        items = data.get(section) or []
        if not isinstance(items, list):
            self.fail(section, f"expected a list, got {type(items).__name__}")
        for i, entry in enumerate(items):
            name = entry.get("name") if isinstance(entry, dict) else None
            yield (f"{section}[{i}] {name!r}" if isinstance(name, str) else f"{section}[{i}]"), entry

    def lo_hi(self, e: dict, where: str, strict: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``lo``/``hi`` or ``center``/``size`` (exactly one of the two forms)."""
        if "lo" in e or "hi" in e:
            if "center" in e or "size" in e:
                self.fail(where, "give either lo/hi or center/size, not both")
            for k in ("lo", "hi"):
                if k not in e:
                    self.fail(where, f"missing key {k!r}")
            lo, hi = self.vector(e["lo"], where, "lo"), self.vector(e["hi"], where, "hi")
        elif "center" in e and "size" in e:
            c, s = self.vector(e["center"], where, "center"), self.vector(e["size"], where, "size")
            if np.any(s < 0):
                self.fail(where, f"size must be non-negative, got {s.tolist()}")
            lo, hi = c - s / 2, c + s / 2
        else:
            self.fail(where, "missing key 'lo'/'hi' (or 'center'/'size')")
        bad = np.nonzero(lo >= hi if strict else lo > hi)[0]
        if bad.size:
            a = "xyz"[bad[0]]
            rel = ">=" if strict else ">"
            self.fail(where, f"lo {rel} hi on {a}: {lo[bad[0]]:g} {rel} {hi[bad[0]]:g} "
                             f"(lo {lo.tolist()}, hi {hi.tolist()})")
        return lo, hi

    # -- sections ------------------------------------------------------------------------------------------
    def scene(self, data) -> Scene:
        if not isinstance(data, dict):
            self.fail("", f"top level must be a mapping, got {type(data).__name__}")
        self.keys(data, "", {"name", "workspace"}, _TOP)
        name = self.string(data["name"], "name", "name")
        ws = self.keys(data["workspace"], "workspace", {"lo", "hi"})
        ws_lo, ws_hi = self.vector(ws["lo"], "workspace", "lo"), self.vector(ws["hi"], "workspace", "hi")
        if np.any(ws_lo >= ws_hi):
            self.fail("workspace", f"empty: lo {ws_lo.tolist()} must be below hi {ws_hi.tolist()} on every axis")
        default_robot = data.get("default_robot", "")
        if default_robot != "":
            default_robot = self.string(default_robot, "default_robot", "default_robot")
        boxes, box_names = self.boxes(data)
        spheres, sphere_names = self.spheres(data)
        return Scene(
            name=name,
            workspace_lo=ws_lo,
            workspace_hi=ws_hi,
            boxes=np.array(boxes, dtype=np.float64).reshape(-1, 2, 3),
            box_names=tuple(box_names),
            spheres=np.array(spheres, dtype=np.float64).reshape(-1, 4),
            sphere_names=tuple(sphere_names),
            meshes=tuple(self.meshes(data)),
            target_regions=self.regions(data, ws_lo, ws_hi),
            start_states=self.starts(data, default_robot),
            default_robot=default_robot,
            source=str(self.path),
        )

    def boxes(self, data):
        boxes, names = [], []

        def add(name, lo, hi, where):
            self.claim("obstacle", name, where)
            boxes.append((lo, hi))
            names.append(name)

        for where, e in self.entries(data, "boxes"):
            self.keys(e, where, {"name"}, {"lo", "hi", "center", "size"})
            add(self.string(e["name"], where, "name"), *self.lo_hi(e, where), where)
        for where, e in self.entries(data, "walls"):
            self.keys(e, where, {"name", "lo", "hi"}, {"holes"})
            name = self.string(e["name"], where, "name")
            lo, hi = self.lo_hi(e, where)
            holes = []
            hole_list = e.get("holes") or []
            if not isinstance(hole_list, list):
                self.fail(where, "holes must be a list")
            for k, h in enumerate(hole_list):
                hw = f"{where} holes[{k}]" + (f" {h['name']!r}" if isinstance(h, dict) and "name" in h else "")
                self.keys(h, hw, {"span", "z"}, {"name"})
                holes.append((tuple(self.vector(h["span"], hw, "span", 2)), tuple(self.vector(h["z"], hw, "z", 2))))
            try:
                parts = expand_wall(lo, hi, holes)
            except ValueError as exc:
                self.fail(where, str(exc))
            for k, (blo, bhi) in enumerate(parts):
                add(f"{name}.{k}" if holes else name, blo, bhi, where)
        for where, e in self.entries(data, "open_boxes"):
            self.keys(e, where, {"name"}, {"lo", "hi", "center", "size", "thickness", "open"})
            name = self.string(e["name"], where, "name")
            lo, hi = self.lo_hi(e, where)
            thickness = self.number(e.get("thickness", 0.02), where, "thickness")
            open_faces = e.get("open", ["+z"])
            if not isinstance(open_faces, list) or not all(isinstance(f, str) for f in open_faces):
                self.fail(where, f"open must be a list of faces like ['+z'], got {open_faces!r}")
            try:
                plates = expand_open_box(lo, hi, thickness, open_faces)
            except ValueError as exc:
                self.fail(where, str(exc))
            for face, plo, phi in plates:
                add(f"{name}.{face}", plo, phi, where)
        return boxes, names

    def spheres(self, data):
        out, names = [], []
        for where, e in self.entries(data, "spheres"):
            self.keys(e, where, {"name", "center", "radius"})
            name = self.string(e["name"], where, "name")
            c, r = self.vector(e["center"], where, "center"), self.number(e["radius"], where, "radius")
            if not r > 0:
                self.fail(where, f"radius must be positive, got {r:g}")
            self.claim("obstacle", name, where)
            out.append([*c, r])
            names.append(name)
        return out, names

    def meshes(self, data):
        import trimesh  # only needed when a scene has meshes

        out = []
        for where, e in self.entries(data, "meshes"):
            self.keys(e, where, {"name", "file"}, {"position", "rpy", "scale"})
            name = self.string(e["name"], where, "name")
            file = self.path.parent / self.string(e["file"], where, "file")
            pos = self.vector(e.get("position", [0, 0, 0]), where, "position")
            rpy = self.vector(e.get("rpy", [0, 0, 0]), where, "rpy")
            scale = e.get("scale", 1.0)
            if isinstance(scale, list):
                scale = self.vector(scale, where, "scale")
            else:
                scale = self.number(scale, where, "scale")
            if np.any(np.asarray(scale) <= 0):
                self.fail(where, f"scale must be positive, got {scale}")
            if not file.is_file():
                self.fail(where, f"mesh file not found: {file}")
            try:
                mesh = trimesh.load(file, force="mesh")
            except Exception as exc:  # trimesh raises many types on bad files
                self.fail(where, f"cannot read mesh {file}: {exc}")
            if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
                self.fail(where, f"mesh {file} has no triangles")
            vertices = np.asarray(mesh.vertices, dtype=np.float64) * scale @ rpy_matrix(rpy).T + pos
            self.claim("obstacle", name, where)
            out.append(MeshObstacle(name, vertices, np.asarray(mesh.faces, dtype=np.int64)))
        return out

    def regions(self, data, ws_lo, ws_hi):
        out = {}
        for where, e in self.entries(data, "target_regions"):
            self.keys(e, where, {"name", "lo", "hi"}, {"group"})
            name = self.string(e["name"], where, "name")
            lo, hi = self.lo_hi(e, where, strict=False)
            group = e.get("group", "")
            if not isinstance(group, str):
                self.fail(where, f"group must be a string, got {group!r}")
            if np.any(lo < ws_lo - _TOL) or np.any(hi > ws_hi + _TOL):
                self.fail(where, f"region [{lo.tolist()}, {hi.tolist()}] is outside the workspace "
                                 f"[{ws_lo.tolist()}, {ws_hi.tolist()}]")
            self.claim("region", name, where)
            out[name] = TargetRegion(name, lo, hi, group)
        return out

    def starts(self, data, default_robot):
        out = {}
        for where, e in self.entries(data, "start_states"):
            self.keys(e, where, {"name", "q"}, {"robot"})
            name = self.string(e["name"], where, "name")
            robot = e.get("robot", default_robot)
            robot = self.string(robot, where, "robot (no default_robot given)")
            q = self.vector(e["q"], where, "q", None)
            self.claim("start", name, where)
            out[name] = StartState(name, robot, q)
        return out


def rpy_matrix(rpy) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])
