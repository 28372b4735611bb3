"""Cone containment tests against dense sampling / numerical optimisation, and look_at_rotation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from vistamp_ros.geometry.cone import ball_may_meet_cone, look_at_rotation, points_in_cone, sphere_in_cone
from vistamp_ros.geometry.primitives import Cone, FieldOfView, Sphere


def fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = np.pi * (1.0 + 5.0**0.5) * i
    s = np.sqrt(1.0 - z * z)
    return np.column_stack([s * np.cos(phi), s * np.sin(phi), z])


SURFACE = fibonacci_sphere(40000)


def angle_to_axis(apex, axis, p):
    d = np.atleast_2d(p) - apex
    return np.arctan2(np.linalg.norm(np.cross(axis, d), axis=1), d @ axis)


def surface_max(f, c, r, threshold):
    """max of f over the sphere surface |p - c| = r: dense samples, then (when the answer matters for the
    comparison with ``threshold``) local refinement of the best ones."""
    vals = f(c + r * SURFACE)
    best = float(vals.max())
    if abs(best - threshold) > 0.05 * max(1.0, abs(threshold)):
        return best
    for k in np.argsort(vals)[-2:]:
        x0 = SURFACE[k]

        def neg(w):
            return -float(f(c + r * w / np.linalg.norm(w))[0])

        res = minimize(neg, x0, method="Nelder-Mead", options=dict(xatol=1e-11, fatol=1e-14, maxiter=2000))
        best = max(best, -res.fun)
    return best


def brute_ball_in_fov(cone: Cone, sphere: Sphere) -> tuple[bool, float]:
    """(verdict, slack): inside iff the worst surface point is within angle and range (and apex not in ball)."""
    c, r = sphere.center, sphere.radius
    if np.linalg.norm(c - cone.apex) <= r:
        return False, np.inf
    max_ang = surface_max(lambda p: angle_to_axis(cone.apex, cone.axis, p), c, r, cone.fov.half_angle)
    max_dist = surface_max(lambda p: np.linalg.norm(np.atleast_2d(p) - cone.apex, axis=1), c, r, cone.fov.range)
    slack = min(abs(max_ang - cone.fov.half_angle), abs(max_dist - cone.fov.range))
    return bool(max_ang <= cone.fov.half_angle and max_dist <= cone.fov.range), slack


def random_case(rng, kind: str):
    theta = rng.uniform(np.deg2rad(5), np.deg2rad(60))
    h = rng.uniform(1.0, 5.0)
    apex = rng.uniform(-2, 2, 3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    cone = Cone(apex, axis, FieldOfView(theta, h))
    # a direction at angle phi from the axis
    perp = np.cross(axis, rng.normal(size=3))
    perp /= np.linalg.norm(perp)
    phi = rng.uniform(0, 1.2 * theta)
    direction = np.cos(phi) * axis + np.sin(phi) * perp
    L = rng.uniform(0.2, 1.1 * h)
    if kind == "random":
        r = rng.uniform(0.0, 0.6) * L
    else:  # boundary-near: put one of the two constraints within 1e-4 relative of equality
        phi = rng.uniform(0, 0.9 * theta)
        direction = np.cos(phi) * axis + np.sin(phi) * perp
        L = rng.uniform(0.3, 0.9) * h
        r_ang = L * np.sin(theta - phi)
        r_rng = h - L
        r = min(r_ang, r_rng) * (1.0 + rng.choice([-1e-4, 1e-4]))
    return cone, Sphere(apex + L * direction, r)


@pytest.mark.parametrize("kind,seed", [("random", 0), ("random", 1), ("boundary", 2), ("boundary", 3)])
def test_sphere_in_cone_matches_brute_force(kind, seed):
    rng = np.random.default_rng(seed)
    verdicts = []
    for _ in range(40):
        cone, sphere = random_case(rng, kind)
        truth, slack = brute_ball_in_fov(cone, sphere)
        if slack < 1e-9:
            continue  # a tie the brute force cannot resolve
        assert sphere_in_cone(cone, sphere) == truth, (cone, sphere)
        verdicts.append(truth)
    assert 5 < sum(verdicts) < len(verdicts) - 5  # both outcomes well represented


def test_sphere_in_cone_simple_cases():
    cone = Cone([0, 0, 0], [0, 0, 1], FieldOfView(np.deg2rad(30), 3.0))
    assert sphere_in_cone(cone, Sphere([0, 0, 2], 0.5))
    assert sphere_in_cone(cone, Sphere([0, 0, 2], 0.9))  # asin(0.45) = 26.7 deg < 30
    assert not sphere_in_cone(cone, Sphere([0, 0, 2], 1.1))  # asin(0.55) = 33.4 deg
    assert not sphere_in_cone(cone, Sphere([0, 0, 2.6], 0.5))  # 2.6 + 0.5 > 3 (range, spherical cap)
    assert sphere_in_cone(cone, Sphere([0, 0, 2.5], 0.5))  # touches the range sphere: closed
    assert not sphere_in_cone(cone, Sphere([0, 0, -2], 0.1))  # behind
    assert not sphere_in_cone(cone, Sphere([0, 0, 0.1], 0.2))  # contains the apex
    assert sphere_in_cone(cone, Sphere([0, 0, 1], 0.0))  # a point
    with pytest.raises(ValueError):
        sphere_in_cone(cone, Sphere([0, 0, 1], -0.1))


def test_points_in_cone_matches_angle_definition():
    rng = np.random.default_rng(5)
    for _ in range(20):
        apex = rng.normal(size=3)
        axis = rng.normal(size=3) * rng.uniform(0.1, 10)  # need not be unit
        theta, h = rng.uniform(0.05, 1.5), rng.uniform(0.5, 4)
        pts = apex + rng.normal(size=(3000, 3)) * 2
        got = points_in_cone(apex, axis, theta, h, pts)
        u = axis / np.linalg.norm(axis)
        ref, tie = [], []
        for p in pts:
            d = p - apex
            dist = np.linalg.norm(d)
            ang = np.arccos(np.clip(d @ u / dist, -1, 1))
            ref.append(bool(0 < dist <= h and ang <= theta))
            tie.append(abs(ang - theta) < 1e-9 or abs(dist - h) < 1e-12)
        ref, tie = np.array(ref), np.array(tie)
        np.testing.assert_array_equal(got[~tie], ref[~tie])
    assert not points_in_cone(apex, axis, theta, h, apex[None])[0]  # the apex itself
    with pytest.raises(ValueError):
        points_in_cone(apex, [0, 0, 0], theta, h, pts)


def test_sphere_in_cone_agrees_with_surface_points():
    """Ball inside => every surface sample is inside (the convex FOV contains the ball)."""
    rng = np.random.default_rng(9)
    n_inside = 0
    for _ in range(200):
        cone, sphere = random_case(rng, "random")
        if sphere_in_cone(cone, sphere):
            n_inside += 1
            pts = sphere.center + sphere.radius * SURFACE[::10]
            assert points_in_cone(cone.apex, cone.axis, cone.fov.half_angle, cone.fov.range, pts).all()
    assert n_inside > 10


def test_ball_may_meet_cone_is_conservative():
    rng = np.random.default_rng(6)
    for _ in range(300):
        cone, sphere = random_case(rng, "random")
        pts = sphere.center + sphere.radius * np.concatenate([SURFACE[::20], fibonacci_sphere(500) * 0.5])
        some_inside = points_in_cone(cone.apex, cone.axis, cone.fov.half_angle, cone.fov.range, pts).any()
        if some_inside:
            assert ball_may_meet_cone(cone.apex, cone.axis, cone.fov.half_angle, cone.fov.range,
                                      sphere.center, sphere.radius)
    far = Cone([0, 0, 0], [0, 0, 1], FieldOfView(0.2, 3.0))
    assert not ball_may_meet_cone(far.apex, far.axis, 0.2, 3.0, [0, 0, 4], 0.5)
    assert not ball_may_meet_cone(far.apex, far.axis, 0.2, 3.0, [2, 0, 1], 0.5)


def test_look_at_rotation():
    rng = np.random.default_rng(1)
    for _ in range(100):
        apex, target = rng.normal(size=3), rng.normal(size=3)
        roll = rng.uniform(-np.pi, np.pi)
        R = look_at_rotation(apex, target, roll)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        z = (target - apex) / np.linalg.norm(target - apex)
        np.testing.assert_allclose(R[:, 2], z, atol=1e-12)
        R0 = look_at_rotation(apex, target)
        c, s = np.cos(roll), np.sin(roll)
        np.testing.assert_allclose(R, R0 @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), atol=1e-12)
    # straight down / up (the reference axis switches) still gives a proper frame
    for target in ([0, 0, -1], [0, 0, 1]):
        R = look_at_rotation([0, 0, 0], target)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(R[:, 2], target, atol=1e-12)
    with pytest.raises(ValueError):
        look_at_rotation([1, 2, 3], [1, 2, 3])
