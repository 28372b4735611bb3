"""Small geometric value types shared by every layer of the planning core.

All positions are metres in the planning (world) frame, float64 numpy arrays of shape (3,).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _vec3(value) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64).reshape(3)
    return arr


@dataclass(frozen=True)
class Sphere:
    """A ball {x : |x - center| <= radius}: the paper's target approximation P_S."""

    center: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3(self.center))
        object.__setattr__(self, "radius", float(self.radius))

    def volume(self) -> float:
        return 4.0 / 3.0 * np.pi * self.radius**3


@dataclass(frozen=True)
class FieldOfView:
    """A conic beam: apex at the flashlight, axis along its z, half-angle theta, range h.

    The paper (Sec. V) uses h = 3 m and a full aperture gamma of about 30 deg in simulation
    (10 deg in the physical cell), i.e. theta = gamma / 2.
    """

    half_angle: float = np.deg2rad(15.0)
    range: float = 3.0

    def __post_init__(self) -> None:
        if not (0.0 < self.half_angle < np.pi / 2):
            raise ValueError(f"FOV half-angle must be in (0, pi/2) rad, got {self.half_angle}")
        if not (self.range > 0.0 and np.isfinite(self.range)):
            raise ValueError(f"FOV range must be positive and finite, got {self.range}")

    @staticmethod
    def from_aperture_deg(aperture_deg: float, range_m: float = 3.0) -> "FieldOfView":
        return FieldOfView(half_angle=np.deg2rad(aperture_deg) / 2.0, range=range_m)


@dataclass(frozen=True)
class Cone:
    """One placed beam: apex (3,), unit axis (3,), and the FOV shape."""

    apex: np.ndarray
    axis: np.ndarray
    fov: FieldOfView = field(default_factory=FieldOfView)

    def __post_init__(self) -> None:
        axis = _vec3(self.axis)
        norm = np.linalg.norm(axis)
        if not norm > 0:
            raise ValueError("cone axis must be non-zero")
        object.__setattr__(self, "apex", _vec3(self.apex))
        object.__setattr__(self, "axis", axis / norm)
