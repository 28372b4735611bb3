"""The flashlight's field of view as a solid, and exact containment tests against it.

The FOV solid (the "spherical-cap cone"): for a beam with apex ``a``, unit axis ``u``, half-angle ``theta``
(0 < theta < pi/2) and range ``h`` it is

    F = { x : angle(u, x - a) <= theta  and  |x - a| <= h },

i.e. the infinite closed cone intersected with the ball of radius ``h`` around the apex (so the far end is a
spherical cap, not a flat disc). F is convex (an intersection of two convex sets, since theta < pi/2). The apex
itself has no direction; ``points_in_cone`` treats it as *not* inside (a point must be strictly in front of the
apex to be lit), which does not change any volume or containment statement.

``sphere_in_cone`` decides ``B(c, r) subset F`` exactly. With ``d = c - a``, ``L = |d|``, ``phi = angle(u, d)``:

* ball in the infinite cone  <=>  L > r  and  phi + asin(r / L) <= theta.
  (Seen from the apex the ball subtends the half-angle asin(r/L) around the direction d; it fits iff that
  whole angular disc lies within theta of the axis. If L <= r the ball contains the apex and cannot fit.)
* ball in the range ball     <=>  L + r <= h   (the farthest ball point from the apex is at distance L + r).
"""

from __future__ import annotations

import numpy as np

from .primitives import Cone, Sphere


def _angle_between(u: np.ndarray, d: np.ndarray) -> float:
    """Angle between two non-zero 3-vectors, accurate also near 0 and pi (atan2 of |u x d| and u.d)."""
    return float(np.arctan2(np.linalg.norm(np.cross(u, d)), np.dot(u, d)))


def sphere_in_cone(cone: Cone, sphere: Sphere) -> bool:
    """True iff the whole closed ball ``sphere`` lies in the FOV solid of ``cone`` (see the module docstring:
    inside the half-angle cone *and* within ``cone.fov.range`` of the apex). A zero radius tests the centre."""
    r = float(sphere.radius)
    if r < 0.0:
        raise ValueError(f"sphere radius must be >= 0, got {r}")
    d = sphere.center - cone.apex
    dist = float(np.linalg.norm(d))
    if not dist > r:
        return False
    if dist + r > cone.fov.range:
        return False
    return _angle_between(cone.axis, d) + float(np.arcsin(r / dist)) <= cone.fov.half_angle


def ball_may_meet_cone(apex, axis, half_angle: float, range: float, center, radius: float,
                       margin: float = 1e-9) -> bool:
    """Conservative disjointness filter: False only when the ball certainly misses the FOV solid.

    The ball misses it if it is beyond the range (L - r > h) or entirely outside the angular cone
    (L > r and phi - asin(r / L) > theta). ``margin`` (radians / metres) keeps the filter on the safe side of
    rounding, so a caller may skip per-point work when it returns False.
    """
    apex = np.asarray(apex, dtype=np.float64)
    d = np.asarray(center, dtype=np.float64) - apex
    dist = float(np.linalg.norm(d))
    if dist - radius > range + margin:
        return False
    if dist <= radius:
        return True
    u = np.asarray(axis, dtype=np.float64)
    u = u / np.linalg.norm(u)
    return _angle_between(u, d) - float(np.arcsin(radius / dist)) <= half_angle + margin


def points_in_cone(apex, axis, half_angle: float, range: float, points) -> np.ndarray:
    """(N,) bool: which rows of ``points`` (N, 3) lie in the FOV solid (closed; the apex itself excluded).

    Test: with ``d = p - apex``, ``0 < |d| <= range`` and ``u . d >= |d| cos(half_angle)`` (u the unit axis).
    """
    apex = np.asarray(apex, dtype=np.float64).reshape(3)
    u = np.asarray(axis, dtype=np.float64).reshape(3)
    n = np.linalg.norm(u)
    if not n > 0:
        raise ValueError("cone axis must be non-zero")
    u = u / n
    if not 0.0 < half_angle < np.pi / 2:
        raise ValueError(f"half-angle must be in (0, pi/2), got {half_angle}")
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    d = pts - apex
    # explicit left-to-right component sums: the same arithmetic as the numba kernels in visibility/
    dist = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    along = d[:, 0] * u[0] + d[:, 1] * u[1] + d[:, 2] * u[2]
    return (dist > 0.0) & (dist <= range) & (along >= dist * np.cos(half_angle))


def look_at_rotation(apex, target, roll: float = 0.0) -> np.ndarray:
    """Rotation matrix (3, 3), columns = the beam frame's x, y, z axes in the world, with z pointing from
    ``apex`` to ``target``.

    The roll reference: x0 is the world z axis projected perpendicular to the beam ("up" in the image), or the
    world x axis when the beam is within ~8 deg of vertical; y0 = z cross x0. ``roll`` then rotates (x0, y0)
    about z by ``roll`` radians. The result is a proper rotation (orthonormal, det = +1).
    """
    apex = np.asarray(apex, dtype=np.float64).reshape(3)
    target = np.asarray(target, dtype=np.float64).reshape(3)
    z = target - apex
    n = np.linalg.norm(z)
    if not n > 0:
        raise ValueError("look_at_rotation: apex and target coincide")
    z = z / n
    ref = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    x0 = ref - np.dot(ref, z) * z
    x0 /= np.linalg.norm(x0)
    y0 = np.cross(z, x0)
    c, s = np.cos(roll), np.sin(roll)
    x = c * x0 + s * y0
    y = -s * x0 + c * y0
    return np.column_stack([x, y, z])
