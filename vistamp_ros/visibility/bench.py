"""Throughput of the visibility kernels (for reports; tests never assert speeds).

``kernel_timings(scene)`` measures, on random queries inside the scene's workspace:

* ``segments_per_s_serial`` / ``segments_per_s_parallel``: ``Occluder.segments_clear`` on ``n_segments``
  random segments (start uniform in the workspace, end at a uniform direction and a length uniform in
  [0.2, ``max_length``]);
* ``visible_fraction_calls_per_s``: single ``visible_fraction`` calls (100 samples) on random beams aimed at
  random targets (the beam axis points at the target, so most samples are in the cone);
* ``sees_calls_per_s``: the same with ``sees`` (alpha = 0.75, early exit);
* ``batched_cones_per_s_serial`` / ``_parallel``: ``visible_fractions`` on many cones vs one sphere.

Rates are per wall-clock second; single-thread paths also get a ``..._per_cpu_s`` figure (items per CPU second of
this process), which stays meaningful when other jobs share the machine.

Run ``python -m vistamp_ros.visibility.bench`` for the synthetic scene of ``synthetic_scene()``.
"""

from __future__ import annotations

import time

import numpy as np

from ..geometry.primitives import Cone, FieldOfView, Sphere
from ..scene.model import MeshObstacle, Scene
from .fov import ball_samples, sees, visible_fraction, visible_fractions
from .raycast import Occluder


def uv_sphere(center, radius: float, n_lat: int = 8, n_lon: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """A closed triangulated sphere: vertices (V, 3), faces (2 n_lon (n_lat - 1), 3)."""
    lat = np.linspace(0.0, np.pi, n_lat + 1)[1:-1]
    lon = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)
    ring = np.stack([np.outer(np.sin(lat), np.cos(lon)), np.outer(np.sin(lat), np.sin(lon)),
                     np.repeat(np.cos(lat)[:, None], n_lon, axis=1)], axis=-1).reshape(-1, 3)
    verts = np.concatenate([[[0, 0, 1]], ring, [[0, 0, -1]]]) * radius + np.asarray(center, dtype=float)
    faces = []
    for j in range(n_lon):
        faces.append((0, 1 + j, 1 + (j + 1) % n_lon))
    for i in range(n_lat - 2):
        for j in range(n_lon):
            a, b = 1 + i * n_lon + j, 1 + i * n_lon + (j + 1) % n_lon
            c, d = a + n_lon, b + n_lon
            faces += [(a, c, b), (b, c, d)]
    south = len(verts) - 1
    base = 1 + (n_lat - 2) * n_lon
    for j in range(n_lon):
        faces.append((south, base + (j + 1) % n_lon, base + j))
    return verts, np.asarray(faces, dtype=np.int64)


def synthetic_scene(n_boxes: int = 100, n_meshes: int = 5, rng: np.random.Generator | int = 0) -> Scene:
    """A 10 x 10 x 2.5 m room: 4 walls + floor-standing shelves / crates (n_boxes boxes in all), 2 balls and
    ``n_meshes`` triangulated spheres of 224 triangles each (5 -> 1120 triangles)."""
    rng = np.random.default_rng(rng)
    lo_ws, hi_ws = np.array([-5.0, -5.0, 0.0]), np.array([5.0, 5.0, 2.5])
    walls = [([-5.0, -5.0, 0.0], [-4.9, 5.0, 2.5]), ([4.9, -5.0, 0.0], [5.0, 5.0, 2.5]),
             ([-5.0, -5.0, 0.0], [5.0, -4.9, 2.5]), ([-5.0, 4.9, 0.0], [5.0, 5.0, 2.5])]
    boxes = [np.array(w) for w in walls]
    while len(boxes) < n_boxes:
        size = rng.uniform([0.05, 0.05, 0.02], [1.0, 1.0, 1.2])
        lo = np.append(rng.uniform(-4.8, 4.8 - size[:2]), rng.uniform(0.0, 2.4 - size[2]))
        boxes.append(np.stack([lo, lo + size]))
    meshes = []
    for k in range(n_meshes):
        v, f = uv_sphere(rng.uniform([-4, -4, 0.4], [4, 4, 2.0]), rng.uniform(0.2, 0.5))
        meshes.append(MeshObstacle(f"ball_mesh_{k}", v, f))
    spheres = np.column_stack([rng.uniform([-4, -4, 0.3], [4, 4, 2.0], (2, 3)), rng.uniform(0.1, 0.3, 2)])
    return Scene(name="synthetic", workspace_lo=lo_ws, workspace_hi=hi_ws, boxes=np.array(boxes),
                 box_names=tuple(f"box_{i}" for i in range(len(boxes))), spheres=spheres,
                 sphere_names=("s0", "s1"), meshes=tuple(meshes))


def _rate(fn, n_items: int, min_time: float = 0.3) -> tuple[float, float]:
    """(items per wall-clock second, items per CPU second of this process)."""
    fn()  # warm-up / JIT
    reps, t0, c0 = 0, time.perf_counter(), time.process_time()
    while True:
        fn()
        reps += 1
        dt = time.perf_counter() - t0
        if dt >= min_time:
            return reps * n_items / dt, reps * n_items / max(time.process_time() - c0, 1e-9)


def kernel_timings(scene: Scene, n_segments: int = 200_000, n_cones: int = 2000, max_length: float = 3.0,
                   fov: FieldOfView | None = None, rng: np.random.Generator | int = 0,
                   min_time: float = 0.3) -> dict:
    """Items per second of the occlusion and visibility kernels on ``scene`` (see the module docstring)."""
    rng = np.random.default_rng(rng)
    fov = fov or FieldOfView()
    occ = Occluder(scene)
    lo, hi = np.asarray(scene.workspace_lo, float), np.asarray(scene.workspace_hi, float)
    starts = rng.uniform(lo, hi, (n_segments, 3))
    dirs = rng.normal(size=(n_segments, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    ends = starts + dirs * rng.uniform(0.2, max_length, (n_segments, 1))
    clear = occ.segments_clear(starts, ends, parallel=False)

    unit = ball_samples(100, np.random.default_rng(1))
    target = Sphere(rng.uniform(lo + 1.0, hi - np.array([1.0, 1.0, 0.5])), 0.1)
    apexes = target.center + rng.normal(size=(n_cones, 3)) * 1.0
    axes = target.center - apexes
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    axes += rng.normal(size=axes.shape) * 0.05  # not all exactly aimed
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    cones = [Cone(a, u, fov) for a, u in zip(apexes[:200], axes[:200])]
    it = iter(range(10**12))

    def one_vf():
        visible_fraction(cones[next(it) % len(cones)], target, occ, unit)

    def one_sees():
        sees(cones[next(it) % len(cones)], target, occ, 0.75, unit)

    fr = visible_fractions(apexes, axes, fov, target, occ, unit)
    res = {
        "scene": scene.name,
        "n_boxes": occ.n_boxes, "n_spheres": occ.n_spheres, "n_triangles": occ.n_triangles,
        "bvh_nodes": occ.bvh.n_nodes, "bvh_depth": occ.bvh.depth,
        "segment_clear_fraction": float(clear.mean()),
        "batched_mean_fraction": float(fr.mean()),
    }
    timed = {
        "segments_per_s_serial": (lambda: occ.segments_clear(starts, ends, parallel=False), n_segments),
        "segments_per_s_parallel": (lambda: occ.segments_clear(starts, ends, parallel=True), n_segments),
        "visible_fraction_calls_per_s": (one_vf, 1),
        "sees_calls_per_s": (one_sees, 1),
        "batched_cones_per_s_serial": (
            lambda: visible_fractions(apexes, axes, fov, target, occ, unit, parallel=False), n_cones),
        "batched_cones_per_s_parallel": (
            lambda: visible_fractions(apexes, axes, fov, target, occ, unit, parallel=True), n_cones),
    }
    for key, (fn, n_items) in timed.items():
        wall, cpu = _rate(fn, n_items, min_time)
        res[key] = wall
        if key.endswith("serial") or key.endswith("calls_per_s"):
            res[key.replace("per_s", "per_cpu_s")] = cpu  # load-independent figure for single-thread paths
    return res


def main() -> None:  # pragma: no cover - manual tool
    res = kernel_timings(synthetic_scene())
    for k, v in res.items():
        print(f"{k:32s} {v:,.1f}" if isinstance(v, float) else f"{k:32s} {v}")


if __name__ == "__main__":  # pragma: no cover
    main()
