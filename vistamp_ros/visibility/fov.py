"""The alpha-relaxed visibility test: how much of a target ball does a placed beam light?

Definition (the paper's, and the reference implementation's): with ``S`` sample points spread uniformly in
the target ball, a point is *visible* from a cone when it is inside the FOV solid (``geometry.cone``: in front
of the apex, within range and within the half-angle) and the segment apex -> point is clear
(``Occluder.segments_clear``). The visible fraction is (#visible) / S; the beam *sees* the target when the
fraction is >= alpha (0.75 in the paper, S = 100).

Samples are given in the unit ball (``unit_samples``, (S, 3)) and mapped to the target as ``c + r * s``, so
one fixed set serves every target and every cone (deterministic, comparable scores).

``visible_fraction_exact`` is the verification variant: the same exact geometric predicate evaluated on a dense
fixed low-discrepancy set (a Halton sequence mapped volume-preservingly into the ball, 4096 points by
default). "Exact" refers to the per-point predicate; the fraction itself is a quadrature of the visible
volume with an error of the order of 1/S (about 1e-3 for 4096 points), not a closed-form volume.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..geometry.primitives import Cone, FieldOfView, Sphere
from . import kernels as K
from .raycast import Occluder

PARALLEL_MIN_CONES = 64


def ball_samples(n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
    """(n, 3) points uniform in the unit ball: a uniform direction (normalised Gaussian) times U^(1/3)
    (the radius CDF of a uniform ball is rho^3). Deterministic for a given seed / generator state."""
    if n < 1:
        raise ValueError(f"need n >= 1 samples, got {n}")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    g = rng.normal(size=(n, 3))
    norm = np.linalg.norm(g, axis=1)
    while np.any(norm == 0.0):  # probability zero; keeps the map well defined
        bad = norm == 0.0
        g[bad] = rng.normal(size=(int(bad.sum()), 3))
        norm = np.linalg.norm(g, axis=1)
    return g / norm[:, None] * rng.random(n)[:, None] ** (1.0 / 3.0)


def _radical_inverse(i: np.ndarray, base: int) -> np.ndarray:
    out = np.zeros(len(i))
    f = 1.0 / base
    i = i.copy()
    while np.any(i > 0):
        out += f * (i % base)
        i //= base
        f /= base
    return out


@lru_cache(maxsize=8)
def _halton_ball(n: int) -> np.ndarray:
    idx = np.arange(1, n + 1, dtype=np.int64)
    u1, u2, u3 = _radical_inverse(idx, 2), _radical_inverse(idx, 3), _radical_inverse(idx, 5)
    rho = u1 ** (1.0 / 3.0)  # volume-preserving map cube -> ball: radius, cos(polar), azimuth
    z = 1.0 - 2.0 * u2
    s = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = 2.0 * np.pi * u3
    pts = np.column_stack([rho * s * np.cos(phi), rho * s * np.sin(phi), rho * z])
    pts.setflags(write=False)
    return pts


def exact_samples(n: int = 4096) -> np.ndarray:
    """The fixed dense unit-ball point set of ``visible_fraction_exact`` (read-only, (n, 3))."""
    if n < 1:
        raise ValueError(f"need n >= 1 samples, got {n}")
    return _halton_ball(int(n))


def _unit(unit_samples) -> np.ndarray:
    u = np.ascontiguousarray(unit_samples, dtype=np.float64)
    if u.ndim != 2 or u.shape[1] != 3 or len(u) == 0:
        raise ValueError(f"unit_samples must have shape (S, 3) with S >= 1, got {np.shape(unit_samples)}")
    return u


def _unit_axes(axes: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(axes, axis=1)
    if not np.all(n > 0):
        raise ValueError("cone axes must be non-zero")
    return np.ascontiguousarray(axes / n[:, None])


def _counts(apexes, axes, fov: FieldOfView, sphere: Sphere, occluder: Occluder, unit, need: int,
            parallel: bool) -> np.ndarray:
    if not (np.isfinite(sphere.radius) and sphere.radius >= 0.0 and np.all(np.isfinite(sphere.center))):
        raise ValueError(f"target sphere needs a finite centre and radius >= 0, got {sphere}")
    out = np.empty(len(apexes), dtype=np.int64)
    kernel = K.visible_counts_parallel if parallel else K.visible_counts_serial
    kernel(occluder.geom, apexes, axes, float(fov.half_angle), float(fov.range),
           np.ascontiguousarray(sphere.center, dtype=np.float64), float(sphere.radius), unit,
           occluder.t0, occluder.t1, need, out)
    return out


def visible_count(cone: Cone, sphere: Sphere, occluder: Occluder, unit_samples) -> int:
    """Number of visible sample points (see the module docstring)."""
    unit = _unit(unit_samples)
    return int(_counts(cone.apex.reshape(1, 3), cone.axis.reshape(1, 3), cone.fov, sphere, occluder, unit, -1,
                       False)[0])


def visible_fraction(cone: Cone, sphere: Sphere, occluder: Occluder, unit_samples) -> float:
    """Fraction of the points ``sphere.center + sphere.radius * unit_samples`` that the beam lights."""
    unit = _unit(unit_samples)
    return visible_count(cone, sphere, occluder, unit) / len(unit)


def required_count(alpha: float, n: int) -> int:
    """The smallest k with k / n >= alpha (as float division, so ``sees`` agrees with ``visible_fraction``)."""
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must be in [0, 1], got {alpha}")
    k = int(np.ceil(alpha * n))
    while k > 0 and (k - 1) / n >= alpha:
        k -= 1
    while k <= n and k / n < alpha:
        k += 1
    return k


def sees(cone: Cone, sphere: Sphere, occluder: Occluder, alpha: float, unit_samples) -> bool:
    """``visible_fraction(...) >= alpha``, stopping as soon as the outcome is certain (enough points seen, or
    too few left to reach alpha)."""
    unit = _unit(unit_samples)
    need = required_count(alpha, len(unit))
    count = _counts(cone.apex.reshape(1, 3), cone.axis.reshape(1, 3), cone.fov, sphere, occluder, unit, need,
                    False)[0]
    return bool(count >= need)


def visible_fractions(apexes, axes, fov: FieldOfView, sphere: Sphere, occluder: Occluder, unit_samples,
                      parallel: bool | None = None) -> np.ndarray:
    """(N,) visible fractions of N beams (apexes (N, 3), axes (N, 3), non-unit axes are normalised) sharing
    one FOV shape, against one target ball. ``parallel=None`` uses threads for N >= 64."""
    apexes = np.ascontiguousarray(apexes, dtype=np.float64).reshape(-1, 3)
    axes = np.asarray(axes, dtype=np.float64).reshape(-1, 3)
    if apexes.shape != axes.shape:
        raise ValueError(f"apexes {apexes.shape} and axes {axes.shape} differ in shape")
    if not (np.all(np.isfinite(apexes)) and np.all(np.isfinite(axes))):
        raise ValueError("apexes and axes must be finite")
    unit = _unit(unit_samples)
    if len(apexes) == 0:
        return np.zeros(0)
    if parallel is None:
        parallel = len(apexes) >= PARALLEL_MIN_CONES
    return _counts(apexes, _unit_axes(axes), fov, sphere, occluder, unit, -1, parallel) / len(unit)


def sees_many(apexes, axes, fov: FieldOfView, sphere: Sphere, occluder: Occluder, alpha: float, unit_samples,
              parallel: bool | None = None) -> np.ndarray:
    """(N,) bool ``sees`` for many beams, with the per-beam early exit."""
    apexes = np.ascontiguousarray(apexes, dtype=np.float64).reshape(-1, 3)
    axes = np.asarray(axes, dtype=np.float64).reshape(-1, 3)
    if apexes.shape != axes.shape:
        raise ValueError(f"apexes {apexes.shape} and axes {axes.shape} differ in shape")
    unit = _unit(unit_samples)
    need = required_count(alpha, len(unit))
    if len(apexes) == 0:
        return np.zeros(0, dtype=bool)
    if parallel is None:
        parallel = len(apexes) >= PARALLEL_MIN_CONES
    return _counts(apexes, _unit_axes(axes), fov, sphere, occluder, unit, need, parallel) >= need


def sees_exact(cone: Cone, sphere: Sphere, occluder: Occluder, alpha: float, n: int = 4096) -> bool:
    """``visible_fraction_exact(...) >= alpha``, with ``sees``' early exit."""
    if n < 2000:
        raise ValueError(f"sees_exact needs n >= 2000 points, got {n}")
    return sees(cone, sphere, occluder, alpha, exact_samples(n))


def visible_fraction_exact(cone: Cone, sphere: Sphere, occluder: Occluder, n: int = 4096) -> float:
    """Verification score: ``visible_fraction`` on the fixed dense set ``exact_samples(n)`` (see module)."""
    if n < 2000:
        raise ValueError(f"visible_fraction_exact needs n >= 2000 points, got {n}")
    return visible_fraction(cone, sphere, occluder, exact_samples(n))


# The dense sample is not rotation-invariant: the share an aimed beam lights at one distance varies with the axis by
# up to ~0.005 (measured over random axes); the bounds are taken at threshold - this slack so they hold for any axis.
AIMED_BOUNDS_SLACK = 0.01


def aimed_distance_bounds(radius: float, fov: FieldOfView, threshold: float, n: int = 4096) -> tuple[float, float]:
    """[d_lo, d_hi]: the apex distances from the ball's centre at which a beam *aimed at the centre* can light
    ``threshold`` of the ball under the verifier's definition (the dense fixed sample of ``visible_fraction_exact``),
    ignoring occlusion. (d_lo, d_hi) with d_lo > d_hi when no distance can.

    With the apex at distance d on the -z side, a sample point r * u is in the cone when r u_z + d > 0 and
    |r u_xy| <= (r u_z + d) tan(theta), and in range when |r u + d z| <= h. The share in the cone grows with d and
    the share in range shrinks, so d_lo (the least d with ``threshold`` in the cone) and d_hi (the greatest with
    ``threshold`` in range) are found by bisection, computed with the axis along z and ``AIMED_BOUNDS_SLACK`` off the
    threshold (the sample is not rotation-invariant); any aimed beam that sees the target has d in [d_lo, d_hi].
    For alpha < 1 this is wider than [r / sin(theta), h - r], the distances at which the whole ball fits: a 30 deg
    beam lights 77 % of a ball from 0.87 r / sin(theta) (double room, seed 5151, trial 30: solved only from there).
    """
    return _aimed_bounds(float(radius), float(fov.half_angle), float(fov.range),
                         max(0.0, float(threshold) - AIMED_BOUNDS_SLACK), int(n))


@lru_cache(maxsize=4096)
def _aimed_bounds(r: float, half_angle: float, beam_range: float, threshold: float, n: int) -> tuple[float, float]:
    u = exact_samples(n)
    need = int(np.ceil(threshold * n - 1e-9))
    tan = np.tan(half_angle)
    lateral, along = r * np.hypot(u[:, 0], u[:, 1]), r * u[:, 2]

    def in_cone(d: float) -> int:
        return int(np.count_nonzero((along + d > 0) & (lateral <= (along + d) * tan)))

    def in_range(d: float) -> int:
        return int(np.count_nonzero(lateral ** 2 + (along + d) ** 2 <= beam_range ** 2))

    if r <= 0.0:
        return 0.0, beam_range
    lo, hi = 0.0, r / np.sin(half_angle) + r  # the whole ball is in the cone from r / sin(theta)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if in_cone(mid) >= need else (mid, hi)
    d_lo = float(hi)
    lo, hi = 0.0, beam_range + r  # nothing is in range beyond h + r
    if in_range(0.0) < need:
        return d_lo, -1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if in_range(mid) >= need else (lo, mid)
    return d_lo, float(lo)
