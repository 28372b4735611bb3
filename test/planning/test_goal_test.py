"""GoalTest, the one definition of "this beam sees the target", against its plain written-out definitions, in the
door room."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.goal_test import ALPHA_TEST_POINTS, GoalTest, alpha_test_points
from vistamp_ros.robot.ik import ik_flashlight
from vistamp_ros.visibility.fov import visible_fraction, visible_fraction_exact

from .conftest import make_query


def _targets(mobile_world, rng, n, r_max=0.4):
    lo, hi = mobile_world.scene.workspace_lo, mobile_world.scene.workspace_hi
    return [Sphere(lo + rng.random(3) * (hi - lo), float(rng.uniform(0.05, r_max))) for _ in range(n)]


@pytest.mark.parametrize("share", [0.0, 0.3, 0.75, 1.0])
def test_first_with_line_of_sight_equals_the_first_passing_fraction(mobile_world, share):
    rng = np.random.default_rng(7)
    answers = set()
    for _ in range(60):
        target = _targets(mobile_world, rng, 1)[0]
        goal = GoalTest(target, 0.75, mobile_world.fov, mobile_world.occluder)
        apexes = target.center + rng.normal(0.0, 1.5, (6, 3))
        fractions = [goal.line_of_sight_fraction(a) for a in apexes]
        want = next((k for k, f in enumerate(fractions) if f >= share), -1)
        assert goal.first_with_line_of_sight(apexes, share) == want
        answers.add(min(want, 1))
    assert answers == ({0} if share == 0.0 else {-1, 0, 1})  # none, the first and a later apex all occur


def _sees_plainly(mobile_world, q, target, alpha):
    """Goal acceptance written out: the full 100-point fraction at alpha - 0.15, then the exact fraction at
    alpha + 0.02."""
    cone = mobile_world.beam(q)
    if visible_fraction(cone, target, mobile_world.occluder, alpha_test_points()) < alpha - 0.15:
        return False
    return visible_fraction_exact(cone, target, mobile_world.occluder) >= min(1.0, alpha + 0.02)


@pytest.mark.parametrize("alpha", [0.1, 0.75, 1.0])
def test_seeing_equals_sees_in_order(mobile_world, alpha):
    rng = np.random.default_rng(10)
    total = 0
    for target in _targets(mobile_world, rng, 25, r_max=0.3):
        query = make_query(mobile_world, target=target, alpha=alpha)
        d = rng.normal(size=3)
        apex = target.center + 1.2 * d / np.linalg.norm(d)
        aimed = ik_flashlight(mobile_world.robot, apex, target.center - apex, rng, 4, 4, variants="one")[:30]
        Q = np.concatenate([aimed, mobile_world.sample(rng, 10)])[rng.permutation(len(aimed) + 10)]
        want = [i for i, q in enumerate(Q) if _sees_plainly(mobile_world, q, target, alpha)]
        for limit in (1, 3, 40):
            assert query.seeing(Q, limit).tolist() == want[:limit]
        assert [i for i, q in enumerate(Q) if query.sees(q)] == want
        total += len(want)
    assert total >= 10


def test_in_beam_keeps_nearly_every_beam_that_sees_and_drops_most_that_do_not(mobile_world):
    """The occlusion-free cone filter over 25 points is a heuristic with a 0.2 slack, not a proof: measured on aimed,
    slightly perturbed beams it keeps >= 99 % of the beams the goal test accepts and drops a share of the blind ones."""
    rng = np.random.default_rng(14)
    kept = seen = dropped = blind = 0
    for target in _targets(mobile_world, rng, 40, r_max=0.3):
        goal = GoalTest(target, 0.75, mobile_world.fov, mobile_world.occluder)
        d = rng.normal(size=(30, 3))
        apexes = target.center + rng.uniform(0.5, 2.5, (30, 1)) * d / np.linalg.norm(d, axis=1)[:, None]
        axes = target.center - apexes + rng.normal(0.0, 0.15, (30, 3))
        axes /= np.linalg.norm(axes, axis=1)[:, None]  # unit axes, as FK gives them
        passing = goal.in_beam(apexes, axes)
        seeing = np.zeros(len(apexes), dtype=bool)
        seeing[goal.seeing_beams(apexes, axes, len(apexes))] = True
        kept += int(np.count_nonzero(passing & seeing))
        seen += int(np.count_nonzero(seeing))
        dropped += int(np.count_nonzero(~passing & ~seeing))
        blind += int(np.count_nonzero(~seeing))
    assert seen > 50 and blind > 50
    assert kept >= 0.99 * seen
    assert dropped >= 0.2 * blind  # (most blind beams here are occluded, which this filter ignores)


def test_threshold_and_margins():
    target = Sphere(np.zeros(3), 0.1)
    occluder = None  # not used by these properties
    assert GoalTest(target, 0.75, None, occluder).threshold == pytest.approx(0.77)
    assert GoalTest(target, 0.99, None, occluder).threshold == 1.0
    assert GoalTest(target, 0.75, None, occluder, accept_margin=0.0).threshold == 0.75
    goal = GoalTest(Sphere(np.array([1.0, 2.0, 3.0]), 0.5), 0.75, None, occluder)
    assert goal.target_points.shape == (ALPHA_TEST_POINTS, 3)
    np.testing.assert_allclose(goal.target_points, [1.0, 2.0, 3.0] + 0.5 * alpha_test_points())
    assert not alpha_test_points().flags.writeable
