"""The alpha-relaxed visibility test against a per-point brute force, and its properties."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.geometry.cone import sphere_in_cone
from vistamp_ros.geometry.primitives import Cone, FieldOfView, Sphere
from vistamp_ros.scene.model import Scene
from vistamp_ros.visibility.fov import (ball_samples, exact_samples, required_count, sees, sees_many,
                                        visible_count, visible_fraction, visible_fraction_exact,
                                        visible_fractions)
from vistamp_ros.visibility.raycast import Occluder

from .vis_reference import numpy_segments_clear, random_scene

WS = dict(workspace_lo=np.full(3, -10.0), workspace_hi=np.full(3, 10.0))
EMPTY = Scene(name="empty", **WS)


def brute_count(cone: Cone, sphere: Sphere, scene: Scene, unit) -> tuple[int, int]:
    """(visible count, number of near-ties) by a per-point loop: angle by arccos, segment by numpy brute force."""
    count, ties = 0, 0
    for s in unit:
        p = sphere.center + sphere.radius * s
        d = p - cone.apex
        dist = np.linalg.norm(d)
        if dist == 0.0:
            continue
        ang = np.arccos(np.clip(d @ cone.axis / dist, -1.0, 1.0))
        ties += abs(ang - cone.fov.half_angle) < 1e-10 or abs(dist - cone.fov.range) < 1e-10
        if ang <= cone.fov.half_angle and dist <= cone.fov.range:
            count += bool(numpy_segments_clear(scene, [cone.apex], [p])[0])
    return count, ties


def aimed_cones(rng, sphere: Sphere, n: int, fov: FieldOfView, spread=0.15, dist=(0.5, 3.5)):
    dirs = rng.normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    apexes = sphere.center + dirs * rng.uniform(*dist, (n, 1))
    axes = sphere.center - apexes
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    axes += rng.normal(scale=spread, size=axes.shape)
    return [Cone(a, u, fov) for a, u in zip(apexes, axes)]


def _fractions_checked_against_brute_force(rng, scene, rounds: int, skip_ties: bool) -> np.ndarray:
    """Cones aimed at random balls: count, fraction and ``sees`` at 0.5 must match the brute force; returns the
    brute-force fractions. Near-ties (a point within 1e-10 of the cone's edge or range) fail unless skipped."""
    occ = Occluder(scene)
    unit = ball_samples(100, rng)
    fractions = []
    for _ in range(rounds):
        sphere = Sphere(rng.uniform(-2, 2, 3), rng.uniform(0.1, 0.5))
        fov = FieldOfView(rng.uniform(0.1, 0.5), rng.uniform(1.5, 3.5))
        for cone in aimed_cones(rng, sphere, 6, fov):
            ref, ties = brute_count(cone, sphere, scene, unit)
            if ties and skip_ties:
                continue
            assert ties == 0
            assert visible_count(cone, sphere, occ, unit) == ref
            assert visible_fraction(cone, sphere, occ, unit) == ref / 100
            assert sees(cone, sphere, occ, 0.5, unit) == (ref >= 50)
            fractions.append(ref / 100)
    return np.array(fractions)


@pytest.mark.parametrize("seed", [0, 1])
def test_visible_fraction_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    fractions = _fractions_checked_against_brute_force(rng, random_scene(rng, n_boxes=40, extent=2.5), 4, False)
    assert (fractions == 0).any() and (fractions > 0.5).any() and ((fractions > 0) & (fractions < 1)).any()


def test_samples_outside_the_unit_ball_are_handled():
    """The whole-ball rejection uses the samples' actual extent, so any point set gives the per-point answer."""
    rng = np.random.default_rng(12)
    scene = random_scene(rng, n_boxes=20, extent=2.5)
    occ = Occluder(scene)
    unit = ball_samples(60, rng) * 3.0
    sphere = Sphere([0.0, 0.0, 0.0], 0.3)
    hits = 0
    for cone in aimed_cones(rng, sphere, 40, FieldOfView(0.15, 2.0), spread=0.3):
        ref, ties = brute_count(cone, sphere, scene, unit)
        assert ties == 0 and visible_count(cone, sphere, occ, unit) == ref
        hits += ref > 0
    assert hits > 3


def test_batched_matches_single_and_sees():
    rng = np.random.default_rng(5)
    scene = random_scene(rng, n_boxes=40, extent=2.5)
    occ = Occluder(scene)
    unit = ball_samples(100, rng)
    sphere = Sphere([0.3, -0.2, 0.1], 0.3)
    fov = FieldOfView(0.3, 3.0)
    cones = aimed_cones(rng, sphere, 300, fov)
    apexes = np.array([c.apex for c in cones])
    axes = np.array([c.axis for c in cones]) * rng.uniform(0.5, 2.0, (300, 1))  # non-unit axes are fine
    single = np.array([visible_fraction(c, sphere, occ, unit) for c in cones])
    np.testing.assert_array_equal(visible_fractions(apexes, axes, fov, sphere, occ, unit, parallel=False), single)
    np.testing.assert_array_equal(visible_fractions(apexes, axes, fov, sphere, occ, unit, parallel=True), single)
    assert len(np.unique(single)) > 10
    for alpha in (0.0, 0.01, 0.3, 0.5, 0.75, 0.99, 1.0):
        expect = single >= alpha
        got = np.array([sees(c, sphere, occ, alpha, unit) for c in cones])
        np.testing.assert_array_equal(got, expect)
        np.testing.assert_array_equal(sees_many(apexes, axes, fov, sphere, occ, alpha, unit), expect)


def test_inside_cone_without_obstacles_is_fully_visible():
    rng = np.random.default_rng(2)
    occ = Occluder(EMPTY)
    unit = ball_samples(100, rng)
    n_checked = 0
    for _ in range(300):
        sphere = Sphere(rng.normal(size=3), rng.uniform(0.05, 0.5))
        cone = aimed_cones(rng, sphere, 1, FieldOfView(rng.uniform(0.2, 0.6), 3.0), spread=0.1)[0]
        if sphere_in_cone(cone, sphere):
            n_checked += 1
            assert visible_fraction(cone, sphere, occ, unit) == 1.0
            assert visible_fraction_exact(cone, sphere, occ) == 1.0
    assert n_checked > 30


def test_wall_between_apex_and_sphere_hides_everything():
    wall = Scene(name="wall", boxes=np.array([[[0.9, -5.0, -5.0], [1.0, 5.0, 5.0]]]), **WS)
    occ = Occluder(wall)
    sphere = Sphere([2.0, 0.0, 0.0], 0.3)
    cone = Cone([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], FieldOfView(0.3, 3.0))
    assert sphere_in_cone(cone, sphere)
    unit = ball_samples(100, 0)
    assert visible_fraction(cone, sphere, occ, unit) == 0.0
    assert visible_fraction_exact(cone, sphere, occ) == 0.0
    assert not sees(cone, sphere, occ, 0.01, unit)
    # the same beam from the sphere's side of the wall sees it all
    cone2 = Cone([1.1, 0.0, 0.0], [1.0, 0.0, 0.0], FieldOfView(0.5, 3.0))
    assert sphere_in_cone(cone2, sphere) and visible_fraction(cone2, sphere, occ, unit) == 1.0


def test_target_resting_on_a_board_is_visible():
    """Sample points on the board's top face (z = 1 exactly) are not hidden by that face."""
    board = Scene(name="board", boxes=np.array([[[-1.0, -1.0, 0.8], [1.0, 1.0, 1.0]]]), **WS)
    occ = Occluder(board)
    sphere = Sphere([0.0, 0.0, 1.2], 0.2)  # touches the board at (0, 0, 1)
    cone = Cone([0.0, -1.0, 2.5], np.array([0.0, 1.0, -1.3]), FieldOfView(0.35, 3.0))
    unit = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.5]])
    assert visible_count(cone, sphere, occ, unit) == 3


def test_exact_half_occlusion_and_range_lens():
    # a half-plane blocker between apex and ball: rays to points with x < 0 cross it
    blocker = Scene(name="half", boxes=np.array([[[-10.0, -10.0, -1.5], [0.0, 10.0, -1.0]]]), **WS)
    sphere = Sphere([0.0, 0.0, 0.0], 0.5)
    cone = Cone([0.0, 0.0, -2.0], [0.0, 0.0, 1.0], FieldOfView(np.deg2rad(20), 3.0))
    assert sphere_in_cone(cone, sphere)
    assert visible_fraction_exact(Cone(cone.apex, cone.axis, cone.fov), sphere, Occluder(blocker)) == \
        pytest.approx(0.5, abs=0.01)
    # range cut: ball centre exactly at the range, no obstacles: fraction = lens volume / ball volume
    R, r, d = 3.0, 0.5, 3.0
    lens = np.pi * (R + r - d) ** 2 * (d**2 + 2 * d * r - 3 * r**2 + 2 * d * R + 6 * r * R - 3 * R**2) / (12 * d)
    cone = Cone([0.0, 0.0, -3.0], [0.0, 0.0, 1.0], FieldOfView(np.deg2rad(40), R))
    got = visible_fraction_exact(cone, sphere, Occluder(EMPTY))
    assert got == pytest.approx(lens / sphere.volume(), abs=0.01)


def test_required_count():
    for n in (1, 7, 100, 4096):
        for alpha in np.concatenate([np.linspace(0, 1, 101), [0.7, 0.07, 0.75, 1 / 3]]):
            k = required_count(alpha, n)
            assert k / n >= alpha and (k == 0 or (k - 1) / n < alpha)
    assert required_count(0.75, 100) == 75
    with pytest.raises(ValueError):
        required_count(1.5, 100)


def test_ball_samples():
    a = ball_samples(100_000, 3)
    np.testing.assert_array_equal(a, ball_samples(100_000, np.random.default_rng(3)))
    assert not np.array_equal(a, ball_samples(100_000, 4))
    rho = np.linalg.norm(a, axis=1)
    assert rho.max() <= 1.0
    assert abs(np.mean(rho < 0.5) - 0.125) < 0.005  # volume fraction of the inner half-radius ball
    assert abs(np.mean(rho**3) - 0.5) < 0.005  # rho^3 is uniform on [0, 1]
    np.testing.assert_allclose(a.mean(axis=0), 0, atol=0.01)
    with pytest.raises(ValueError):
        ball_samples(0, 1)


def test_exact_samples_are_fixed_and_uniform():
    p = exact_samples(4096)
    assert p is exact_samples(4096) and not p.flags.writeable
    rho = np.linalg.norm(p, axis=1)
    assert rho.max() <= 1.0
    assert abs(np.mean(rho < 0.5) - 0.125) < 0.01
    octants = np.bincount((p > 0).astype(int) @ [1, 2, 4], minlength=8) / len(p)
    np.testing.assert_allclose(octants, 1 / 8, atol=0.01)
    with pytest.raises(ValueError, match="2000"):
        visible_fraction_exact(Cone([0, 0, 0], [0, 0, 1]), Sphere([0, 0, 1], 0.1), Occluder(EMPTY), n=100)


def test_input_errors():
    occ = Occluder(EMPTY)
    cone = Cone([0, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="unit_samples"):
        visible_fraction(cone, Sphere([0, 0, 1], 0.1), occ, np.zeros((10, 2)))
    with pytest.raises(ValueError, match="radius"):
        visible_fraction(cone, Sphere([0, 0, 1], -0.1), occ, ball_samples(10, 0))
    with pytest.raises(ValueError, match="differ"):
        visible_fractions(np.zeros((3, 3)), np.ones((2, 3)), cone.fov, Sphere([0, 0, 1], 0.1), occ,
                          ball_samples(10, 0))
    with pytest.raises(ValueError, match="non-zero"):
        visible_fractions(np.zeros((1, 3)), np.zeros((1, 3)), cone.fov, Sphere([0, 0, 1], 0.1), occ,
                          ball_samples(10, 0))
    assert visible_fractions(np.zeros((0, 3)), np.zeros((0, 3)), cone.fov, Sphere([0, 0, 1], 0.1), occ,
                             ball_samples(10, 0)).shape == (0,)


def test_sees_exact_and_cone_point_counts():
    from vistamp_ros.visibility.fov import sees_exact
    from vistamp_ros.visibility.kernels import cone_point_counts

    rng = np.random.default_rng(8)
    scene = random_scene(rng, n_boxes=30, extent=2.5)
    occ = Occluder(scene)
    sphere = Sphere([0.2, 0.1, -0.1], 0.25)
    fov = FieldOfView(0.25, 3.0)
    cones = aimed_cones(rng, sphere, 120, fov)
    exact = np.array([visible_fraction_exact(c, sphere, occ) for c in cones])
    assert len(np.unique(exact)) > 10
    for alpha in (0.0, 0.5, 0.75, 1.0):
        got = np.array([sees_exact(c, sphere, occ, alpha) for c in cones])
        np.testing.assert_array_equal(got, exact >= alpha)
    # the cheap beam filter: a plain count of points inside each cone, no occlusion
    points = sphere.center + sphere.radius * ball_samples(40, rng)
    apexes = np.array([c.apex for c in cones])
    axes = np.array([c.axis / np.linalg.norm(c.axis) for c in cones])
    out = np.empty(len(cones), dtype=np.int64)
    cone_point_counts(points, apexes, axes, np.cos(fov.half_angle), fov.range, out)
    d = points[None] - apexes[:, None]
    dist = np.linalg.norm(d, axis=2)
    want = ((dist <= fov.range) & (np.einsum("cpk,ck->cp", d, axes) >= np.cos(fov.half_angle) * dist)).sum(axis=1)
    np.testing.assert_array_equal(out, want)
    assert len(np.unique(out)) > 5  # none, some and all of the points in some beams


def test_cone_point_counts_ball_reject_matches_brute_force():
    """The bounding-ball reject must never drop a point: random beams around, at and far from small balls."""
    from vistamp_ros.visibility.kernels import cone_point_counts

    rng = np.random.default_rng(31)
    partial = 0
    for trial in range(20):
        center, radius = rng.uniform(-1, 1, 3), rng.uniform(0.01, 0.5)
        points = center + radius * ball_samples(25, rng)
        apexes = center + rng.normal(size=(400, 3)) * rng.uniform(0.05, 3.0)
        # half the beams aimed near the ball, half anywhere
        aim = center + rng.normal(size=(400, 3)) * radius * 1.5 - apexes
        axes = np.where(np.arange(400)[:, None] % 2 == 0, aim, rng.normal(size=(400, 3)))
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        half = rng.uniform(0.02, 1.5) if trial % 4 else rng.uniform(1.6, 3.0)  # also wider than a hemisphere
        rng_max = rng.uniform(0.5, 3.0)
        out = np.empty(len(apexes), dtype=np.int64)
        cone_point_counts(points, apexes, axes, np.cos(half), rng_max, out)
        d = points[None] - apexes[:, None]
        dist = np.linalg.norm(d, axis=2)
        want = ((dist <= rng_max) & (np.einsum("cpk,ck->cp", d, axes) >= np.cos(half) * dist)).sum(axis=1)
        np.testing.assert_array_equal(out, want)
        partial += np.count_nonzero((want > 0) & (want < len(points)))
    assert partial > 100  # many beams cut the ball: the reject is exercised right at its edge


def _ball_points(rng, sphere: Sphere, n: int) -> np.ndarray:
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d[: n // 2] *= rng.uniform(0.0, 1.0, (n // 2, 1)) ** (1 / 3)  # half inside, half on the sphere
    return sphere.center + sphere.radius * d


def test_shadow_candidates_hold_every_blocker():
    """No candidate near the shadow of a ball: every segment from the apex into the ball is clear (numpy brute
    force on points inside and on the ball); a ball inside an obstacle always has that obstacle as a candidate;
    in a sparse scene the lists are mostly short, in a cluttered one they can overflow (-1: the BVH is used)."""
    from vistamp_ros.visibility import kernels as K

    rng = np.random.default_rng(11)
    stack = np.empty(K.STACK_SIZE, dtype=np.int64)
    cand = np.empty(K.SHADOW_MAX_CANDIDATES, dtype=np.int64)
    sizes = []
    for clutter in (dict(n_boxes=8, n_spheres=2, n_uv=1, n_loose=6), dict(n_boxes=80, n_spheres=8, n_uv=3,
                                                                          n_loose=200)):
        scene = random_scene(rng, extent=3.0, **clutter)
        occ = Occluder(scene)
        for _ in range(150):
            sphere = Sphere(rng.uniform(-3, 3, 3), rng.uniform(0.02, 0.6))
            apex = rng.uniform(-3, 3, 3)
            k = K.shadow_candidates(occ.geom, *apex, *sphere.center, sphere.radius, stack, cand)
            if k == 0:
                pts = _ball_points(rng, sphere, 120)
                assert numpy_segments_clear(scene, np.repeat(apex[None], len(pts), axis=0), pts, t0=0.0).all()
            sizes.append(k)
        box = scene.boxes.reshape(-1, 2, 3)[0]
        inside = Sphere(0.5 * (box[0] + box[1]), 0.01)
        assert K.shadow_candidates(occ.geom, *(box[1] + 2.0), *inside.center, inside.radius, stack, cand) != 0
    sizes = np.array(sizes)
    assert (sizes == 0).sum() > 20 and ((sizes > 0) & (sizes <= 4)).sum() > 20 and (sizes == -1).any()


@pytest.mark.parametrize("seed", [3, 4])
def test_counts_with_shadow_candidates_match_brute_force_in_sparse_scenes(seed):
    """Sparse scenes: short candidate lists, so most rays take the candidate path instead of the BVH walk."""
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, n_boxes=6, n_spheres=2, n_uv=1, n_loose=4, extent=2.5)
    fractions = _fractions_checked_against_brute_force(rng, scene, 6, True)
    assert (fractions == 1).any() and ((fractions > 0) & (fractions < 1)).any()


@pytest.mark.parametrize("aperture, radius, threshold", [(30.0, 0.09, 0.77), (10.0, 0.1, 0.77), (30.0, 0.05, 0.99),
                                                         (60.0, 0.4, 0.5)])
def test_aimed_distance_bounds_are_where_an_aimed_beam_starts_and_stops_lighting_the_share(aperture, radius,
                                                                                         threshold):
    """Aimed beams (in an empty scene, the verifier's dense sample, any axis) never light the share from outside
    [d_lo, d_hi], and do from a little inside; for a share below 1 the bounds are wider than the whole-ball ones."""
    from vistamp_ros.visibility.fov import aimed_distance_bounds

    fov = FieldOfView.from_aperture_deg(aperture, 3.0)
    occ = Occluder(EMPTY)
    ball = Sphere(np.array([0.0, 0.0, 1.0]), radius)
    d_lo, d_hi = aimed_distance_bounds(radius, fov, threshold)
    if threshold < 0.98:
        assert d_lo < radius / np.sin(fov.half_angle) and d_hi > fov.range - radius
    axes = np.vstack([np.eye(3), np.random.default_rng(0).normal(size=(12, 3))])
    for axis in axes / np.linalg.norm(axes, axis=1, keepdims=True):
        def lit(d):
            return visible_fraction_exact(Cone(ball.center - d * axis, axis, fov), ball, occ)

        assert lit(d_lo * 0.999) < threshold and lit(d_hi * 1.001) < threshold
        assert lit(d_lo * 1.05) >= threshold and lit(d_hi * 0.995) >= threshold


def test_aimed_distance_bounds_are_empty_when_the_ball_is_too_big_for_the_range():
    from vistamp_ros.visibility.fov import aimed_distance_bounds

    d_lo, d_hi = aimed_distance_bounds(2.0, FieldOfView.from_aperture_deg(30.0, 3.0), 0.9)
    assert d_lo > d_hi
