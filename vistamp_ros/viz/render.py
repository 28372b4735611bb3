"""Render a scene (and optionally robot states, flashlight cones, target spheres) to a PNG with matplotlib.

The figure has two panels: a 3D perspective (tall walls translucent, perimeter walls hidden) and a top-down plan
(boxes shaded by their top height). Everything 3D goes into one ``Poly3DCollection`` so matplotlib's painter's
sort sees all faces together.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import colormaps  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.patches import Circle, Patch, Rectangle  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402

from vistamp_ros.scene.model import Scene  # noqa: E402
from vistamp_ros.viz.shapes import box_edges, box_faces, cone_outline_points, cone_quads, sphere_quads  # noqa: E402

WALL = (0.55, 0.60, 0.66)
FURNITURE = (0.80, 0.62, 0.38)
MESH = (0.45, 0.45, 0.50)
ROBOT = (0.20, 0.40, 0.75)
CONE = (1.00, 0.85, 0.10)
TARGET = (0.85, 0.10, 0.10)


def _as_cone(c):
    """(apex, axis, half_angle, range) from a geometry.primitives.Cone or a 4-tuple."""
    if hasattr(c, "fov"):
        return np.asarray(c.apex, float), np.asarray(c.axis, float), c.fov.half_angle, c.fov.range
    apex, axis, half_angle, range_ = c
    return np.asarray(apex, float), np.asarray(axis, float), float(half_angle), float(range_)


def _as_sphere(t):
    if hasattr(t, "radius"):
        return np.asarray(t.center, float), float(t.radius)
    t = np.asarray(t, float).reshape(4)
    return t[:3], float(t[3])


def box_kinds(scene: Scene) -> np.ndarray:
    """Per box: 0 = perimeter wall, 1 = room wall (drawn translucent), 2 = anything else.

    Walls are boxes named ``wall*`` / ``perimeter*`` (the built-in scenes' convention, which covers the pieces
    a ``walls`` block expands into) or thin (<= 0.25 m) and tall (>= 75 % of the workspace height) ones;
    a wall touching the workspace's side boundary is a perimeter wall.
    """
    lo, hi = scene.boxes[:, 0], scene.boxes[:, 1]
    named = np.array([n.startswith(("wall", "perimeter")) for n in scene.box_names], dtype=bool)
    thin = np.min(hi[:, :2] - lo[:, :2], axis=1) <= 0.25
    tall = hi[:, 2] - lo[:, 2] >= 0.75 * (scene.workspace_hi[2] - scene.workspace_lo[2])
    wall = named | (thin & tall)
    touches = np.any(np.isclose(lo[:, :2], scene.workspace_lo[:2]) | np.isclose(hi[:, :2], scene.workspace_hi[:2]), 1)
    return np.where(wall & touches, 0, np.where(wall, 1, 2))


def content_bounds(scene: Scene, extra_points=(), pad: float = 0.4) -> np.ndarray:
    """(2, 3) box around everything but the perimeter walls (plus ``extra_points``), padded, inside the workspace."""
    pts = [scene.boxes[box_kinds(scene) != 0].reshape(-1, 3)]
    pts += [m.vertices for m in scene.meshes]
    pts += [np.r_[c[:3] - c[3], c[:3] + c[3]].reshape(2, 3) for c in scene.spheres]
    pts += [np.stack([r.lo, r.hi]) for r in scene.target_regions.values()]
    pts += [np.asarray(p, float).reshape(-1, 3) for p in extra_points]
    pts = np.concatenate([p for p in pts if len(p)] or [np.stack([scene.workspace_lo, scene.workspace_hi])])
    lo = np.maximum(pts.min(axis=0) - pad, scene.workspace_lo)
    hi = np.minimum(pts.max(axis=0) + pad, scene.workspace_hi)
    lo[2], hi[2] = scene.workspace_lo[2], max(hi[2], scene.workspace_lo[2] + 1e-3)
    return np.stack([lo, hi])


def robot_triangles(robot, q) -> list[np.ndarray]:
    """World-frame (F, 3, 3) triangles of each collision link of ``robot`` at ``q``."""
    from vistamp_ros.robot.kinematics import link_poses

    poses = link_poses(robot, np.asarray(q, float))
    out = []
    for pose, (verts, faces) in zip(poses, robot.link_meshes):
        world = np.asarray(verts, float) @ pose[:3, :3].T + pose[:3, 3]
        out.append(world[np.asarray(faces)])
    return out


def _region_colors(scene: Scene) -> dict[str, tuple]:
    groups = sorted({r.group for r in scene.target_regions.values()})
    cmap = colormaps["tab10"]
    return {g: cmap(i % 10) for i, g in enumerate(groups)}


def render_scene(scene: Scene, path, robot=None, states=(), cones=(), targets=(), view=(30.0, -60.0),
                 bounds=None, title: str | None = None, dpi: int = 100) -> Path:
    """Write a PNG of ``scene`` to ``path`` and return the path.

    ``states``: configurations of ``robot`` (needs ``robot.link_meshes`` and ``robot.kinematics.link_poses``);
    ``cones``: ``Cone`` objects or ``(apex, axis, half_angle, range)``; ``targets``: ``Sphere`` or ``(x, y, z, r)``;
    ``view``: (elevation, azimuth) of the 3D panel in degrees; ``bounds``: (2, 3) crop of the 3D panel (default:
    everything but the perimeter walls, see ``content_bounds``). The plan always shows the whole workspace.
    """
    states = [np.asarray(q, float) for q in states]
    if states and robot is None:
        raise ValueError("render_scene: states given without a robot")
    cones = [_as_cone(c) for c in cones]
    targets = [_as_sphere(t) for t in targets]
    links = [robot_triangles(robot, q) for q in states]
    if bounds is None:
        extra = [t.reshape(-1, 3) for per_link in links for t in per_link]
        extra += [c - r for c, r in targets] + [c + r for c, r in targets] + [c[0] for c in cones]
        bounds = content_bounds(scene, extra)
    lo, hi = np.asarray(bounds, float)

    fig = plt.figure(figsize=(16, 8))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    _draw_3d(ax3, scene, links, cones, targets, lo, hi, view)
    _draw_plan(ax2, scene, links, cones, targets, scene.workspace_lo, scene.workspace_hi)
    fig.suptitle(title or f"{scene.name}  ({len(scene.boxes)} boxes, {len(scene.spheres)} spheres, "
                          f"{len(scene.meshes)} meshes, {len(scene.target_regions)} target regions)")
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.07, top=0.92, wspace=0.12)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _draw_3d(ax, scene, links, cones, targets, lo, hi, view):
    polys, faces, edges = [], [], []
    kinds = box_kinds(scene)
    for (blo, bhi), kind in zip(scene.boxes, kinds):
        if kind == 0:
            continue  # perimeter walls would hide everything
        quads = box_faces(blo, bhi)
        polys.extend(quads)
        color = (*WALL, 0.16) if kind == 1 else (*FURNITURE, 0.55)
        faces.extend([color] * 6)
        edges.extend([(0.25, 0.25, 0.3, 0.5)] * 6)
    for m in scene.meshes:
        polys.extend(m.triangles)
        faces.extend([(*MESH, 0.8)] * len(m.faces))
        edges.extend([(0.2, 0.2, 0.2, 0.6)] * len(m.faces))
    for c in scene.spheres:
        quads = sphere_quads(c[:3], c[3])
        polys.extend(quads)
        faces.extend([(*MESH, 0.6)] * len(quads))
        edges.extend([(0, 0, 0, 0)] * len(quads))
    for k, per_link in enumerate(links):
        shade = 1.0 - 0.5 * (len(links) - 1 - k) / max(len(links) - 1, 1)  # earlier states fainter
        for tris in per_link:
            polys.extend(tris)
            faces.extend([(*ROBOT, 0.95 * shade)] * len(tris))
            edges.extend([(0, 0, 0, 0)] * len(tris))
    for apex, axis, half_angle, range_ in cones:
        quads = cone_quads(apex, axis, half_angle, range_)
        polys.extend(quads)
        faces.extend([(*CONE, 0.22)] * len(quads))
        edges.extend([(0, 0, 0, 0)] * len(quads))
    for center, radius in targets:
        quads = sphere_quads(center, radius)
        polys.extend(quads)
        faces.extend([(*TARGET, 0.9)] * len(quads))
        edges.extend([(0, 0, 0, 0)] * len(quads))
    if polys:
        # all quads: matplotlib pads mixed-size polygon lists with uninitialised values (autoscale breaks)
        quads = np.stack([p if len(p) == 4 else np.concatenate([p, p[-1:]]) for p in polys])
        coll = Poly3DCollection(quads, facecolors=faces, edgecolors=edges, linewidths=0.3, axlim_clip=True)
        ax.add_collection3d(coll, autolim=False)
    colors = _region_colors(scene)
    for r in scene.target_regions.values():
        ax.add_collection3d(Line3DCollection(box_edges(r.lo, r.hi), colors=[colors[r.group]], linewidths=0.8,
                                             linestyles="--"), autolim=False)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.view_init(elev=view[0], azim=view[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def _draw_plan(ax, scene, links, cones, targets, lo, hi):
    kinds = box_kinds(scene)
    top = scene.boxes[:, 1, 2] if len(scene.boxes) else np.zeros(0)
    cmap = colormaps["YlOrBr"]
    z0, z1 = scene.workspace_lo[2], scene.workspace_hi[2]
    on_floor = scene.boxes[:, 0, 2] <= z0 + 0.05 if len(scene.boxes) else np.zeros(0, dtype=bool)
    # walls hanging above the floor (lintels) first and pale, so doorways show as gaps; then low to high boxes
    order = np.lexsort((top, ~((kinds == 1) & ~on_floor)))
    for i in order:
        (blo, bhi), kind = scene.boxes[i], kinds[i]
        if kind == 0:
            face, edge = (0.85, 0.85, 0.85, 0.6), (0.6, 0.6, 0.6, 0.8)
        elif kind == 1:
            face, edge = ((*WALL, 1.0), (0.2, 0.2, 0.25, 1.0)) if on_floor[i] else ((*WALL, 0.3), (*WALL, 0.6))
        else:
            face, edge = cmap(0.25 + 0.75 * (top[i] - z0) / (z1 - z0)), (0.3, 0.2, 0.1, 0.9)
        ax.add_patch(Rectangle(blo[:2], *(bhi[:2] - blo[:2]), facecolor=face, edgecolor=edge, linewidth=0.4))
    for m in scene.meshes:
        ax.add_collection(PolyCollection(m.triangles[:, :, :2], facecolors=(*MESH, 0.5), edgecolors="k",
                                         linewidths=0.3))
    for c in scene.spheres:
        ax.add_patch(Circle(c[:2], c[3], facecolor=(*MESH, 0.5), edgecolor="k", linewidth=0.5))
    colors = _region_colors(scene)
    for r in scene.target_regions.values():
        ax.add_patch(Rectangle(r.lo[:2], *(r.hi[:2] - r.lo[:2]), fill=False, edgecolor=colors[r.group],
                               linestyle="--", linewidth=0.9))
    for apex, axis, half_angle, range_ in cones:
        from scipy.spatial import ConvexHull

        pts = cone_outline_points(apex, axis, half_angle, range_)[:, :2]
        hull = pts[ConvexHull(pts).vertices]
        ax.add_patch(plt.Polygon(hull, facecolor=(*CONE, 0.35), edgecolor=(0.8, 0.6, 0.0), linewidth=0.8))
        ax.plot(*apex[:2], marker="o", color=(0.8, 0.6, 0.0), markersize=3)
    for per_link in links:  # over the cones, so the robot stays visible
        tris = np.concatenate(per_link)
        ax.add_collection(PolyCollection(tris[:, :, :2], facecolors=(*ROBOT, 0.5), edgecolors="none"))
    for center, radius in targets:
        ax.add_patch(Circle(center[:2], max(radius, 0.02), facecolor=(*TARGET, 0.9), edgecolor="k", linewidth=0.5))
    handles = [Patch(facecolor="none", edgecolor=colors[g], linestyle="--", label=f"targets: {g or 'regions'}")
               for g in colors]
    handles += [Patch(color=WALL, label="walls"), Patch(color=cmap(0.6), label="other boxes (by top height)")]
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.8)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("plan (top-down)")
