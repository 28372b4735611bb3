"""The robot's collision geometry, per collision link, in link frames.

* `link_meshes[l] = (vertices (V,3), faces (F,3))`: the URDF collision meshes (STL via trimesh, URDF collision
  origin and scale applied; URDF box/cylinder/sphere primitives are meshed), the base box (mobile) and the tool:
  the flashlight cylinder (a 32-sided prism inscribed in the cylinder: 0.12 mm inside it at most, well below the
  sphere margin), or its box or mesh (robot file `flashlight.box` / `flashlight.mesh`).
* A conservative sphere cover of every link (`sphere_cover.py`: every surface point of the mesh is inside the union
  of the link's spheres): `spheres_link (S,)`, `spheres_local (S,3)` (link frame), `spheres_radius (S,)`,
  `spheres_frame (S,)` (chain frame, for the kernels). Covers are computed once and cached on disk
  (``$VISTAMP_CACHE_DIR`` or ``~/.cache/vistamp_ros``), keyed by the mesh bytes and the parameters.
* `link_boxes: dict[link index -> (centre (3,), half_extents (3,))]`: links that are exactly boxes in their frame
  (the base box). A box's sphere cover must overshoot its faces (3x3x2 grid: by 7.3 cm); a checker should test
  these links as oriented boxes where it can.
* `self_collision_pairs (P,2)`: see `self_collision_pairs()`.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from vistamp_ros.robot.spec import BASE_BOX, FLASHLIGHT, RobotError
from vistamp_ros.robot.sphere_cover import box_cover, cover_mesh

_COVER_VERSION = b"cover-v1"  # bump when sphere_cover.py changes what it computes (invalidates disk caches)


def _mesh_of_link(robot, link: str):
    import trimesh

    items = robot.urdf.collisions.get(link, [])
    if not items:
        raise RobotError(f"{robot.source}: arm.collision_links: link {link!r} has no collision geometry in {robot.urdf_path}")
    parts = []
    for item in items:
        if item.kind == "mesh":
            if not Path(item.filename).is_file():
                raise RobotError(f"{robot.source}: arm.urdf: collision mesh of {link!r} not found: {item.filename}")
            m = trimesh.load(item.filename, force="mesh", process=False)
            m.apply_scale(item.scale) if np.allclose(item.scale, item.scale[0]) else m.apply_transform(np.diag([*item.scale, 1.0]))
        elif item.kind == "box":
            m = trimesh.creation.box(extents=item.size)
        elif item.kind == "cylinder":
            m = trimesh.creation.cylinder(radius=item.size[0], height=item.size[1], sections=32)
        else:
            m = trimesh.creation.icosphere(subdivisions=3, radius=item.size[0])
        m.apply_transform(item.origin)
        parts.append(m)
    mesh = trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def _box_mesh(size):
    import trimesh

    m = trimesh.creation.box(extents=size)
    m.apply_translation([0.0, 0.0, size[2] / 2.0])
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def _flashlight_mesh(robot):
    """The tool's geometry in the tip-link frame, placed by ``robot.flashlight_mount`` (its base; +z the beam): a
    cylinder of the flashlight's radius and length, a box standing on its base face, or a mesh file."""
    import trimesh

    spec = robot.spec
    if spec.flashlight_mesh is not None:
        m = trimesh.load(spec.flashlight_mesh, force="mesh", process=False)
        m.apply_transform(np.diag([*spec.flashlight_mesh_scale, 1.0]))
    elif spec.flashlight_box is not None:
        m = trimesh.creation.box(extents=spec.flashlight_box)
        m.apply_translation([0.0, 0.0, spec.flashlight_box[2] / 2.0])
    else:
        m = trimesh.creation.cylinder(radius=spec.flashlight_radius, height=spec.flashlight_length, sections=32)
        m.apply_translation([0.0, 0.0, spec.flashlight_length / 2.0])
    m.apply_transform(robot.flashlight_mount)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def cache_root() -> Path:
    """Where robot-model tables (sphere covers, pair and clearance tables) are cached on disk."""
    return Path(os.environ.get("VISTAMP_CACHE_DIR", Path.home() / ".cache" / "vistamp_ros"))


def write_cache_file(path: Path, write) -> None:
    """Store a cache file atomically: ``write(tmp)`` to a per-process temporary name with the same suffix, then
    rename it over ``path`` (concurrent writers of one key leave one whole file). An unwritable cache only costs
    time: errors are ignored."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp{path.suffix}")
        write(tmp)
        os.replace(tmp, path)
    except OSError:
        pass


def cached_cover(vertices, faces, n: int, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """`cover_mesh` through an on-disk cache (a miss or an unwritable cache only costs time)."""
    h = hashlib.sha256(_COVER_VERSION)
    for arr in (np.ascontiguousarray(vertices, np.float64), np.ascontiguousarray(faces, np.int64)):
        h.update(arr.tobytes())
    h.update(np.array([n, margin], dtype=np.float64).tobytes())
    path = cache_root() / f"spheres-{h.hexdigest()[:24]}.npz"
    try:
        with np.load(path) as z:
            return z["centres"].copy(), z["radii"].copy()
    except (OSError, KeyError, ValueError):
        pass
    centres, radii = cover_mesh(vertices, faces, n, margin)
    write_cache_file(path, lambda tmp: np.savez(tmp, centres=centres, radii=radii))
    return centres, radii


def self_collision_pairs(robot) -> np.ndarray:
    """Link pairs (i < j, indices into `robot.link_names`) that a checker must test against each other.

    Excluded, with the reason:
    * kinematically adjacent links (joined by one joint, touching at it by design): base_box - base_link (the
      mount; the base_link mesh even dips 3 mm into the box top), base_link - shoulder_link, ..., wrist_3_link -
      flashlight (bolted to the flange);
    * the robot file's ``collision.excluded_pairs``: pairs shown not to meet for that arm and tool (the UR5 files
      list theirs with the proofs, test_collision_model.py::test_excluded_pairs_never_meet, which checks every
      shipped robot's list) or whose sphere covers overlap in every state while the meshes meet only where another
      checked pair already does (base_link - upper_arm_link: only with the arm swung down through the plane it
      stands on).
    Everything else is checked, e.g. base_box - upper_arm_link (the arm swung down beside the base) and
    shoulder_link - forearm_link (forearm folded back). Note that forearm_link - wrist_2_link are only ~1.4 cm
    apart in most states, so their sphere covers overlap in ~3/4 of random states (exact meshes: ~5 %).
    """
    names = list(robot.link_names)
    excluded = set()
    chain_order = [names[i] for i in np.argsort(np.asarray(robot.link_frame), kind="stable")]
    for a, b in zip(chain_order, chain_order[1:]):
        excluded.add(frozenset((a, b)))
    for a, b in robot.spec.excluded_pairs:
        excluded.add(frozenset((a, b)))
    pairs = [(i, j) for i in range(len(names)) for j in range(i + 1, len(names)) if frozenset((names[i], names[j])) not in excluded]
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def attach(robot) -> None:
    """Build and set the collision attributes of `robot` (called by RobotModel.__init__)."""
    spec = robot.spec
    meshes, link_boxes = [], {}
    sl, sc, sr = [], [], []
    for li, name in enumerate(robot.link_names):
        if name == BASE_BOX:
            size = np.asarray(robot.base_box_size)
            meshes.append(_box_mesh(size))
            centre = np.array([0.0, 0.0, size[2] / 2.0])
            link_boxes[li] = (centre, size / 2.0)
            c, r = box_cover(centre, size, spec.base_box_cells, spec.sphere_margin)
        else:
            if name == FLASHLIGHT:
                v, f = _flashlight_mesh(robot)
            else:
                v, f = _mesh_of_link(robot, name)
            meshes.append((v, f))
            c, r = cached_cover(v, f, spec.sphere_counts[name], spec.sphere_margin)
        sl.append(np.full(len(r), li, dtype=np.int64)), sc.append(c), sr.append(r)
    for v, f in meshes:
        v.setflags(write=False), f.setflags(write=False)
    robot.link_meshes = meshes
    robot.link_boxes = link_boxes
    robot.spheres_link = _ro(np.concatenate(sl))
    robot.spheres_local = _ro(np.concatenate(sc))
    robot.spheres_radius = _ro(np.concatenate(sr))
    robot.spheres_frame = _ro(np.asarray(robot.link_frame)[robot.spheres_link])
    robot.self_collision_pairs = _ro(self_collision_pairs(robot))


def _ro(a):
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a
