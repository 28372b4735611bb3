"""bench.kernel_timings runs and reports sane numbers (no speed is asserted), and the synthetic scene is sound."""

from __future__ import annotations

import numpy as np

from vistamp_ros.visibility.bench import kernel_timings, synthetic_scene, uv_sphere


def test_kernel_timings_smoke():
    scene = synthetic_scene(n_boxes=20, n_meshes=1)
    res = kernel_timings(scene, n_segments=2000, n_cones=50, min_time=0.01)
    assert res["n_boxes"] == 20 and res["n_triangles"] == 224 and res["n_spheres"] == 2
    for key in ("segments_per_s_serial", "segments_per_s_parallel", "visible_fraction_calls_per_s",
                "segments_per_cpu_s_serial", "batched_cones_per_cpu_s_serial",
                "sees_calls_per_s", "batched_cones_per_s_serial", "batched_cones_per_s_parallel"):
        assert res[key] > 0.0, key
    assert 0.0 < res["segment_clear_fraction"] <= 1.0
    assert 0.0 <= res["batched_mean_fraction"] <= 1.0


def test_uv_sphere_is_closed_and_on_the_sphere():
    v, f = uv_sphere([1.0, 2.0, 3.0], 0.5)
    np.testing.assert_allclose(np.linalg.norm(v - [1, 2, 3], axis=1), 0.5)
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # every edge shared by exactly two faces: watertight
    # outward orientation: signed volume positive
    tri = v[f] - [1, 2, 3]
    vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6
    assert 0.8 * 4 / 3 * np.pi * 0.125 < vol < 4 / 3 * np.pi * 0.125
