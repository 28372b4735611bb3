"""What counts as a goal: "the beam placed at this state sees at least alpha of the target" (paper Sec. III-A).

The paper's alpha-relaxed test lights ``ALPHA_TEST_POINTS`` = 100 fixed points of the target ball and accepts when a
share >= alpha of them is inside the cone and unoccluded. Our planners accept on the *exact* predicate instead (the
same per-point test on a dense fixed set of 4096 points, ``visibility.fov.sees_exact``), so that the independent
verifier, which draws its own dense sample, confirms the goals they return. The 100-point test stays as the cheap
necessary filter in front of it. Every slack between those tests and alpha is a named field of ``GoalTest`` here:

* ``accept_margin`` (0.02): goals are accepted at alpha + 0.02 on the planners' dense sample. The verifier's own
  dense sample has a sampling std of ~0.01 about the true lit volume, so a goal accepted exactly at alpha would be
  rejected about half the time when it is borderline.
* ``goal_prefilter_margin`` (0.15): the 100-point test runs at alpha - 0.15 before the exact test of a candidate
  goal (IK solutions, VisIK, RRT nodes). 100 points have a std of up to 0.05; 3 std keeps the filter from dropping
  beams that the exact test would accept, while dropping most beams that see nothing.
* ``stored_prefilter_margin`` (0.1): the same filter at alpha - 0.1 on the FOVs stored at roadmap nodes (the scan
  runs over thousands of them; they already passed ``in_beam``, so a tighter cut costs fewer exact tests).
* ``beam_filter_points`` (25) and ``beam_filter_slack`` (0.2): ``in_beam``, the occlusion-free cone test over every
  stored FOV, counts how many of 25 of the 100 points lie in the cone and keeps beams with at least
  floor((alpha - 0.2) * 25) of them: occlusion only lowers the count, and 25 points have a std of up to 0.1, so
  the 0.2 slack keeps nearly every beam the goal test would accept (a heuristic, not a proof: see its test).
* ``node_prefilter_margin`` (0.1): the RRT baseline's 100-point fraction at every new node must reach alpha - 0.1
  before the two-stage test runs (its nodes are random states, nearly all blind).

A ``GoalTest`` is made per query (it holds the target) and is immutable; it counts nothing (``Query`` does).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from vistamp_ros.geometry.primitives import Cone, FieldOfView, Sphere
from vistamp_ros.visibility.fov import (ball_samples, required_count, sees_exact, sees_many, visible_fraction,
                                       visible_fraction_exact)
from vistamp_ros.visibility.kernels import cone_point_counts

# The authors' alpha-relaxed test draws 100 points in the target ball (reference implementation notes).
ALPHA_TEST_POINTS = 100
# The seed of that fixed point set: one set for every target and cone, so scores are comparable across queries.
ALPHA_TEST_SEED = 20240611


@lru_cache(maxsize=1)
def alpha_test_points() -> np.ndarray:
    """The fixed (100, 3) unit-ball sample of the alpha-relaxed test (read-only)."""
    points = ball_samples(ALPHA_TEST_POINTS, np.random.default_rng(ALPHA_TEST_SEED))
    points.setflags(write=False)
    return points


@dataclass(frozen=True)
class GoalTest:
    """The one definition of "this beam sees the target" for one query (see the module docstring)."""

    target: Sphere
    alpha: float
    fov: FieldOfView
    occluder: object  # visibility.raycast.Occluder of the world the query runs in
    accept_margin: float = 0.02
    goal_prefilter_margin: float = 0.15
    stored_prefilter_margin: float = 0.1
    beam_filter_points: int = 25
    beam_filter_slack: float = 0.2
    node_prefilter_margin: float = 0.1
    unit_points: np.ndarray = field(default_factory=alpha_test_points, repr=False)

    def __post_init__(self) -> None:
        points = np.ascontiguousarray(self.target.center + self.target.radius * self.unit_points)
        object.__setattr__(self, "_points", points)

    @property
    def threshold(self) -> float:
        """The share of the dense sample a goal must light: alpha + ``accept_margin`` (at most 1)."""
        return min(1.0, self.alpha + self.accept_margin)

    @property
    def target_points(self) -> np.ndarray:
        """The 100 test points placed in the target ball."""
        return self._points

    # ----- the test ----------------------------------------------------------------------------------------------
    def seeing_beams(self, apexes: np.ndarray, axes: np.ndarray, limit: int,
                     prefilter_margin: float | None = None, near_misses: list | None = None) -> np.ndarray:
        """Indices (ascending) of the first ``limit`` placed beams that see the target: the 100-point test at
        alpha - ``prefilter_margin`` (default ``goal_prefilter_margin``) on all of them in one batch (early exit
        per beam), then the exact test at ``threshold`` (early exit) in order on the beams that pass it.
        ``near_misses``: a list that gets (apex, axis) of each beam passing the first test but not the second."""
        apexes = np.asarray(apexes, dtype=np.float64).reshape(-1, 3)
        axes = np.asarray(axes, dtype=np.float64).reshape(-1, 3)
        if len(apexes) == 0 or limit <= 0:
            return np.zeros(0, dtype=np.int64)
        margin = self.goal_prefilter_margin if prefilter_margin is None else prefilter_margin
        cheap = sees_many(apexes, axes, self.fov, self.target, self.occluder, max(0.0, self.alpha - margin),
                          self.unit_points)
        found = []
        for i in np.flatnonzero(cheap):
            if sees_exact(Cone(apexes[i], axes[i], self.fov), self.target, self.occluder, self.threshold):
                found.append(int(i))
                if len(found) >= limit:
                    break
            elif near_misses is not None:
                near_misses.append((apexes[i].copy(), axes[i].copy()))
        return np.asarray(found, dtype=np.int64)

    def fraction(self, cone: Cone) -> float:
        """The paper's alpha-relaxed score: visible share of the 100 fixed points."""
        return visible_fraction(cone, self.target, self.occluder, self.unit_points)

    def exact_fraction(self, cone: Cone) -> float:
        """The verifier's score of a cone (dense fixed sample)."""
        return visible_fraction_exact(cone, self.target, self.occluder)

    def in_beam(self, apexes: np.ndarray, axes: np.ndarray) -> np.ndarray:
        """Cheap filter for many beams (apexes (N, 3), unit axes (N, 3)) at once, occlusion ignored (see
        ``beam_filter_points``): True where the beam may see the target."""
        stride = max(1, len(self.unit_points) // self.beam_filter_points)
        points = np.ascontiguousarray(self._points[::stride])
        inside = np.empty(len(apexes), dtype=np.int64)
        cone_point_counts(points, np.ascontiguousarray(apexes, dtype=np.float64),
                          np.ascontiguousarray(axes, dtype=np.float64), float(np.cos(self.fov.half_angle)),
                          float(self.fov.range), inside)
        return inside >= max(1, int(np.floor((self.alpha - self.beam_filter_slack) * len(points))))

    # ----- FOV-RRT's "is close" oracle -----------------------------------------------------------------------------
    def line_of_sight_fraction(self, apex: np.ndarray) -> float:
        """Share of the 100 target points whose segment from ``apex`` is clear and within range (beam ignored):
        the paper shoots rays from FK(c') to the points of P_S."""
        points = self._points
        in_range = np.linalg.norm(points - apex, axis=1) <= self.fov.range
        if not np.any(in_range):
            return 0.0
        clear = self.occluder.segments_clear_from(apex, points[in_range])
        return float(np.count_nonzero(clear)) / len(points)

    def first_with_line_of_sight(self, apexes: np.ndarray, share: float) -> int:
        """Index of the first apex whose ``line_of_sight_fraction`` is >= ``share``, -1 if none (one kernel call,
        each apex stopping once its answer is known)."""
        return self.occluder.first_seeing(apexes, self._points, self.fov.range,
                                          required_count(share, len(self._points)))
