"""Occluder.segments_clear against brute force (numpy, exact rationals, trimesh) and on constructed contacts."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import trimesh.ray.ray_triangle

from vistamp_ros.scene.model import MeshObstacle, Scene
from vistamp_ros.visibility.bvh import MEDIAN_DEPTH, build_bvh
from vistamp_ros.visibility.raycast import Occluder

from .vis_reference import (box_mesh, exact_segment_blocked, numpy_segments_clear, random_scene,
                            random_segments)

WS = dict(workspace_lo=np.full(3, -10.0), workspace_hi=np.full(3, 10.0))


def scene_of(boxes=(), spheres=(), meshes=()) -> Scene:
    return Scene(name="t", boxes=np.array(boxes, float).reshape(-1, 2, 3),
                 spheres=np.array(spheres, float).reshape(-1, 4), meshes=tuple(meshes), **WS)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_scenes_match_numpy_brute_force(seed):
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    occ = Occluder(scene)
    s, e = random_segments(rng, 1500)
    ref = numpy_segments_clear(scene, s, e)
    assert 0.2 < ref.mean() < 0.9  # both outcomes well represented
    np.testing.assert_array_equal(occ.segments_clear(s, e, parallel=False), ref)
    np.testing.assert_array_equal(occ.segments_clear(s, e, parallel=True), ref)


def test_random_segments_match_exact_rationals():
    rng = np.random.default_rng(7)
    scene = random_scene(rng, n_boxes=15, n_spheres=4, n_uv=1, n_loose=15)
    occ = Occluder(scene)
    s, e = random_segments(rng, 250)
    got = occ.segments_clear(s, e)
    ref = np.array([not exact_segment_blocked(scene, a, b) for a, b in zip(s, e)])
    np.testing.assert_array_equal(got, ref)


def test_segments_from_apex_and_broadcasting():
    rng = np.random.default_rng(3)
    scene = random_scene(rng)
    occ = Occluder(scene)
    apex = np.array([0.1, -0.2, 0.3])
    ends = rng.uniform(-4, 4, (500, 3))
    ref = numpy_segments_clear(scene, np.tile(apex, (500, 1)), ends)
    np.testing.assert_array_equal(occ.segments_clear_from(apex, ends), ref)
    assert occ.segment_clear(apex, ends[0]) == ref[0]


BOX = ([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])


@pytest.mark.parametrize("start,end,clear", [
    # grazing exactly along the top face (closed box): blocked
    ([-1.0, 0.5, 1.0], [2.0, 0.5, 1.0], False),
    # along the top face plane but beside the face: clear
    ([-1.0, 1.5, 1.0], [2.0, 1.5, 1.0], True),
    # along a box edge line: blocked
    ([-1.0, 1.0, 1.0], [2.0, 1.0, 1.0], False),
    # just above the face (2^-30 m): clear
    ([-1.0, 0.5, 1.0 + 2.0**-30], [2.0, 0.5, 1.0 + 2.0**-30], True),
    # oblique, touching one corner only: blocked
    ([-1.0, -1.0, -1.0], [2.0, 2.0, 2.0], False),
    ([2.0, 0.0, 0.0], [0.0, 2.0, 0.0], False),  # through the corner (1, 1, 0) only
    # ending on the top face (target sitting on a board): clear
    ([0.5, 0.5, 3.0], [0.5, 0.5, 1.0], True),
    # ending on the box corner / edge from outside: clear
    ([3.0, 3.0, 3.0], [1.0, 1.0, 1.0], True),
    # ending 1e-6 inside the box: blocked
    ([0.5, 0.5, 3.0], [0.5, 0.5, 1.0 - 1e-6], False),
    # starting on the face and leaving it: blocked (the start is closed by default; see test_start_margin)
    ([0.5, 0.5, 1.0], [0.5, 0.7, 3.0], False),
    # starting on the face, going through the box: blocked
    ([0.5, 0.5, 1.0], [0.5, 0.5, -3.0], False),
    # both ends on the surface, through the interior: blocked
    ([0.5, 0.5, 1.0], [0.5, 0.5, 0.0], False),
    # both ends on the same face, inside the face plane: blocked (the open segment lies on the closed box)
    ([0.2, 0.2, 1.0], [0.8, 0.8, 1.0], False),
    # starting inside: blocked
    ([0.5, 0.5, 0.5], [0.5, 0.5, 3.0], False),
    # zero length: the point itself, inside / on / outside the box
    ([0.5, 0.5, 0.5], [0.5, 0.5, 0.5], False),
    ([1.0, 0.5, 0.5], [1.0, 0.5, 0.5], False),
    ([1.5, 0.5, 0.5], [1.5, 0.5, 0.5], True),
])
def test_box_contacts(start, end, clear):
    scene = scene_of(boxes=[BOX])
    occ = Occluder(scene)
    assert occ.segment_clear(start, end) is clear
    assert (not exact_segment_blocked(scene, start, end)) is clear
    assert numpy_segments_clear(scene, [start], [end])[0] == clear


def test_start_margin():
    """start_margin = end_margin gives the symmetric test: both end contacts are ignored."""
    scene = scene_of(boxes=[BOX], spheres=[[3.0, 0.5, 0.5, 0.5]])
    occ = Occluder(scene, start_margin=1e-9)
    assert occ.segment_clear([0.5, 0.5, 1.0], [0.5, 0.7, 3.0])  # leaves the face
    assert occ.segment_clear([1.0, 0.5, 0.5], [2.5, 0.5, 0.5])  # face of the box to the surface of the ball
    assert not occ.segment_clear([0.5, 0.5, 1.0], [0.5, 0.5, -3.0])  # through the box
    assert not Occluder(scene).segment_clear([1.0, 0.5, 0.5], [2.5, 0.5, 0.5])
    rng = np.random.default_rng(8)
    s, e = random_segments(rng, 500)
    s[:250] = np.clip(s[:250], 0.0, 1.0)  # many starts on / in the box
    np.testing.assert_array_equal(occ.segments_clear(s, e), numpy_segments_clear(scene, s, e, t0=1e-9))
    with pytest.raises(ValueError, match="start_margin"):
        Occluder(scene, start_margin=-1.0)


def test_grazing_segments_along_random_box_faces():
    """Segments lying in a face plane: blocked iff they meet the closed face; decided exactly."""
    rng = np.random.default_rng(11)
    lo = np.round(rng.uniform(-2, 2, (20, 3)), 3)
    hi = lo + np.round(rng.uniform(0.1, 1.0, (20, 3)), 3)
    scene = scene_of(boxes=np.stack([lo, hi], axis=1))
    occ = Occluder(scene)
    starts, ends = [], []
    for _ in range(400):
        b = rng.integers(20)
        axis, side = rng.integers(3), rng.integers(2)
        plane = (hi if side else lo)[b, axis]
        p = rng.uniform(lo[b] - 0.5, hi[b] + 0.5, (2, 3))
        p[:, axis] = plane
        starts.append(p[0])
        ends.append(p[1])
    starts, ends = np.array(starts), np.array(ends)
    got = occ.segments_clear(starts, ends)
    ref = np.array([not exact_segment_blocked(scene, a, b) for a, b in zip(starts, ends)])
    np.testing.assert_array_equal(got, ref)
    assert 0.1 < got.mean() < 0.9


def test_sphere_contacts():
    scene = scene_of(spheres=[[0.0, 0.0, 0.0, 1.0]])
    occ = Occluder(scene)
    assert not occ.segment_clear([-2, 0, 0], [2, 0, 0])
    assert not occ.segment_clear([-2, 1.0, 0], [2, 1.0, 0])  # tangent: touches the closed ball
    assert occ.segment_clear([-2, 1.0 + 1e-9, 0], [2, 1.0 + 1e-9, 0])
    assert occ.segment_clear([-3, 0, 0], [-1.5, 0, 0])  # stops before the ball
    assert not occ.segment_clear([0.5, 0, 0], [0.5, 0, 0])  # zero length inside
    assert occ.segment_clear([1.5, 0, 0], [1.5, 0, 0])  # zero length outside
    # ending on the surface, from outside: clear (end contact), even for rounded surface points
    rng = np.random.default_rng(5)
    u = rng.normal(size=(300, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    on_surface = u * 1.0
    outside = u * 3.0
    assert occ.segments_clear(outside, on_surface).all()
    # ... but to the far side of the ball: blocked
    assert not occ.segments_clear(outside, -on_surface).any()


def test_mesh_edges_vertices_and_coplanar():
    v, f = box_mesh([0, 0, 0], [1, 1, 1])
    scene = scene_of(meshes=[MeshObstacle("cube", v, f)])
    occ = Occluder(scene)
    cases = [
        ([-1.0, 0.5, 0.5], [2.0, 0.5, 0.5], False),  # through two faces, exactly on the diagonals' split edge
        ([-1.0, 0.25, 0.25], [2.0, 0.25, 0.25], False),
        ([0.5, 0.5, 3.0], [0.5, 0.5, -3.0], False),  # through the shared diagonal edge of top and bottom
        ([-1.0, -1.0, -1.0], [0.0, 0.0, 0.0], True),  # ends at a vertex
        ([-1.0, -1.0, -1.0], [2.0, 2.0, 2.0], False),  # through two vertices
        ([-1.0, 0.5, 1.0], [2.0, 0.5, 1.0], False),  # coplanar with the top face, crossing it
        ([-1.0, 1.5, 1.0], [2.0, 1.5, 1.0], True),  # coplanar, beside it
        ([0.5, 0.5, 3.0], [0.5, 0.5, 1.0], True),  # ends on the top face
        ([0.5, 0.5, 0.5], [0.5, 0.5, 0.5], True),  # zero length, inside the hollow surface
        ([0.5, 0.5, 1.0], [0.5, 0.5, 1.0], False),  # zero length, on the surface
        ([0.2, 0.3, 0.4], [0.6, 0.7, 0.8], True),  # inside a hollow mesh: the surface is all there is
    ]
    for start, end, clear in cases:
        assert occ.segment_clear(start, end) is clear, (start, end)
        assert (not exact_segment_blocked(scene, start, end)) is clear, (start, end)


def test_end_points_on_triangles_are_not_occluded():
    rng = np.random.default_rng(2)
    tri = rng.normal(size=(50, 3, 3))
    scene = scene_of(meshes=[MeshObstacle("soup", tri.reshape(-1, 3), np.arange(150).reshape(-1, 3))])
    occ = Occluder(scene)
    w = rng.dirichlet([1, 1, 1], size=50)
    on = np.einsum("ij,ijk->ik", w, tri)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    far = on + 5.0 * n
    clear = occ.segments_clear(far, on)
    ref = numpy_segments_clear(scene, far, on)
    np.testing.assert_array_equal(clear, ref)
    # the own triangle never blocks: single-triangle scenes
    for k in range(50):
        single = scene_of(meshes=[MeshObstacle("t", tri[k], np.array([[0, 1, 2]]))])
        assert Occluder(single).segment_clear(far[k], on[k])
        assert not Occluder(single).segment_clear(far[k], on[k] - 1e-6 * n[k])


def test_against_trimesh_ray_engine():
    """Independent check for triangles: trimesh's own (float64, tolerance 1e-13) ray-triangle code."""
    rng = np.random.default_rng(4)
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    cube = trimesh.creation.box(extents=[0.6, 0.6, 0.6],
                                transform=trimesh.transformations.translation_matrix([1.6, 0, 0]))
    mesh = trimesh.util.concatenate([mesh, cube])
    scene = scene_of(meshes=[MeshObstacle("tm", np.asarray(mesh.vertices), np.asarray(mesh.faces))])
    occ = Occluder(scene)
    n = 600
    s = rng.uniform(-2.2, 2.2, (n, 3))
    e = rng.uniform(-2.2, 2.2, (n, 3))
    d = e - s
    length = np.linalg.norm(d, axis=1)
    engine = trimesh.ray.ray_triangle.RayMeshIntersector(mesh)  # float64 (mesh.ray may be embree, float32)
    tri_idx, ray_idx, loc = engine.intersects_id(s, d / length[:, None], multiple_hits=True,
                                                  return_locations=True)
    dist = np.einsum("ij,ij->i", loc - s[ray_idx], d[ray_idx] / length[ray_idx, None])
    blocked = np.zeros(n, bool)
    hit_inside = (dist >= 1e-9 * length[ray_idx]) & (dist <= (1 - 1e-9) * length[ray_idx])
    blocked[ray_idx[hit_inside]] = True
    ours = ~occ.segments_clear(s, e)
    assert 0.25 < ours.mean() < 0.9
    differ = np.flatnonzero(ours != blocked)
    assert len(differ) <= n // 100  # trimesh's tolerances may flip a near-tie or two
    for i in differ:  # ... and there the exact rational decision sides with us
        assert exact_segment_blocked(scene, s[i], e[i]) == ours[i]


def test_empty_scene_and_input_errors():
    occ = Occluder(scene_of())
    assert occ.n_primitives == 0
    assert occ.segments_clear(np.zeros((3, 3)), np.ones((3, 3))).all()
    assert occ.segments_clear(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0,)
    with pytest.raises(ValueError, match="shape"):
        occ.segments_clear(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="differ"):
        occ.segments_clear(np.zeros((3, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="finite"):
        occ.segments_clear([[0, 0, np.nan]], [[1, 1, 1]])
    with pytest.raises(ValueError, match="single point"):
        occ.segments_clear_from(np.zeros((2, 3)), np.ones((2, 3)))


def test_bad_scene_geometry_is_reported():
    bad = Scene(name="bad", boxes=np.array([[[0, 0, 0], [1, 1, 1]], [[0, 0, 0], [1, -1, 1]]], float),
                box_names=("ok", "shelf"), **WS)
    with pytest.raises(ValueError, match=r"boxes\[1\] 'shelf'"):
        Occluder(bad)
    with pytest.raises(ValueError, match=r"spheres\[0\]"):
        Occluder(scene_of(spheres=[[0, 0, 0, -1]]))


def test_bvh_structure():
    rng = np.random.default_rng(0)
    lo = rng.uniform(-5, 5, (500, 3))
    hi = lo + rng.uniform(0, 1, (500, 3))
    lo[:4] = -5.0  # a few huge primitives
    hi[:4] = 5.0
    bvh = build_bvh(lo, hi, max_leaf=4)
    assert sorted(bvh.order.tolist()) == list(range(500))
    seen = np.zeros(500, int)
    for node in range(bvh.n_nodes):
        if bvh.left[node] < 0:
            assert 1 <= bvh.count[node] <= 4
            idx = bvh.order[bvh.start[node]:bvh.start[node] + bvh.count[node]]
            seen[idx] += 1
            assert np.all(bvh.lo[node] <= lo[idx]) and np.all(bvh.hi[node] >= hi[idx])
        else:
            for c in (bvh.left[node], bvh.left[node] + 1):
                assert np.all(bvh.lo[node] <= bvh.lo[c]) and np.all(bvh.hi[node] >= bvh.hi[c])
    assert np.all(seen == 1)
    assert build_bvh(np.zeros((0, 3)), np.zeros((0, 3))).n_nodes == 0


def test_bvh_depth_stays_bounded_on_nested_boxes():
    """Nested boxes make SAH peel one primitive per level; the median fallback bounds the depth."""
    k = np.arange(1, 301, dtype=float)[:, None]
    lo, hi = -k * np.ones(3) * [1.0, 1.0, 1.0], k * np.ones(3) * [1.0, 1.01, 1.02]
    bvh = build_bvh(lo, hi)
    assert bvh.depth <= MEDIAN_DEPTH + int(np.ceil(np.log2(300))) + 1
    # a scene of thin nested shells (meshes) is still answered correctly
    meshes = [MeshObstacle(f"shell{i}", *box_mesh(-s * np.ones(3), s * np.ones(3))) for i, s in
              enumerate(np.linspace(0.1, 3.0, 60))]
    scene = scene_of(meshes=meshes)
    rng = np.random.default_rng(1)
    s, e = random_segments(rng, 300, max_len=0.3)
    np.testing.assert_array_equal(Occluder(scene).segments_clear(s, e), numpy_segments_clear(scene, s, e))


@pytest.mark.parametrize("clutter", [dict(n_boxes=10, n_spheres=2, n_uv=1, n_loose=10), dict()], ids=["sparse", "dense"])
def test_clear_matrix_matches_segments_clear(clutter):
    """Every (start, end) pair, from compact and from spread-out start sets (short and overflowing candidate
    lists), serial and parallel: the same answers as the per-segment BVH walk and the numpy brute force."""
    rng = np.random.default_rng(5)
    scene = random_scene(rng, **clutter)
    occ = Occluder(scene)
    answers = []
    for spread in (0.05, 0.4, 2.0):
        centre = rng.uniform(-2.5, 2.5, 3)
        starts = centre + rng.uniform(-spread, spread, (40, 3))
        ends = rng.uniform(-3.5, 3.5, (70, 3))
        ref = occ.segments_clear(np.repeat(starts, len(ends), axis=0), np.tile(ends, (len(starts), 1)))
        ref = ref.reshape(len(starts), len(ends))
        np.testing.assert_array_equal(occ.clear_matrix(starts, ends, parallel=False), ref)
        np.testing.assert_array_equal(occ.clear_matrix(starts, ends, parallel=True), ref)
        brute = numpy_segments_clear(scene, np.repeat(starts[:5], len(ends), axis=0), np.tile(ends, (5, 1)))
        np.testing.assert_array_equal(ref[:5].ravel(), brute)
        answers.append(ref.mean())
    assert all(0.05 < a < 0.98 for a in answers)
    assert occ.clear_matrix(np.zeros((0, 3)), ends).shape == (0, len(ends))


def test_clear_pairs_packed_is_the_symmetric_pair_relation():
    rng = np.random.default_rng(8)
    scene = random_scene(rng, n_boxes=25, n_spheres=3, n_uv=1, n_loose=20)
    occ = Occluder(scene)
    pts = rng.uniform(-3.0, 3.0, (90, 3))
    pad = rng.uniform(0.0, 0.3, 90)
    reach = 2.0
    packed, n_clear, n_tested = occ.clear_pairs_packed(pts, pad, reach)
    bits = np.unpackbits(packed, axis=1, count=90).astype(bool)
    i, j = np.triu_indices(90, 1)
    near = np.linalg.norm(pts[i] - pts[j], axis=1) <= reach + pad[i] + pad[j]
    expect = np.zeros((90, 90), dtype=bool)
    expect[i[near], j[near]] = occ.segments_clear(pts[i[near]], pts[j[near]])
    expect |= expect.T
    np.testing.assert_array_equal(bits, expect)
    assert n_tested == near.sum() and n_clear == expect.sum() // 2 and 0 < n_clear < n_tested < len(i)
    everything, _, tested_all = occ.clear_pairs_packed(pts, pad, np.inf)
    assert tested_all == len(i) and np.unpackbits(everything, axis=1, count=90).sum() >= bits.sum()
    with pytest.raises(ValueError, match="pad has"):
        occ.clear_pairs_packed(pts, pad[:3], reach)
