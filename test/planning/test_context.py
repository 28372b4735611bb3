"""PlanningContext helpers the RRT loops call per node, against their plain definitions, in the door room."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext, acceptance_threshold
from vistamp_ros.planning.tree import SearchTree
from vistamp_ros.robot.ik import ik_flashlight
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene
from vistamp_ros.visibility.fov import visible_fraction, visible_fraction_exact


@pytest.fixture(scope="module")
def ctx():
    return PlanningContext(load_robot("ur5_mobile"), load_scene("double_room"))


@pytest.mark.parametrize("share", [0.0, 0.3, 0.75, 1.0])
def test_first_with_line_of_sight_equals_the_first_passing_fraction(ctx, share):
    rng = np.random.default_rng(7)
    lo, hi = ctx.scene.workspace_lo, ctx.scene.workspace_hi
    answers = set()
    for _ in range(60):
        target = Sphere(lo + rng.random(3) * (hi - lo), float(rng.uniform(0.05, 0.4)))
        apexes = target.center + rng.normal(0.0, 1.5, (6, 3))
        fractions = [ctx.line_of_sight_fraction(a, target) for a in apexes]
        want = next((k for k, f in enumerate(fractions) if f >= share), -1)
        assert ctx.first_with_line_of_sight(apexes, target, share) == want
        answers.add(min(want, 1))
    assert answers == ({0} if share == 0.0 else {-1, 0, 1})  # none, the first and a later apex all occur


def test_tree_nearest_is_the_weighted_argmin():
    rng = np.random.default_rng(8)
    weights = rng.uniform(0.2, 2.0, 9)
    tree = SearchTree(rng.normal(size=9), weights)
    for _ in range(700):
        tree.add(rng.normal(size=9), 0)
    for q in rng.normal(size=(200, 9)):
        d = np.linalg.norm((tree.nodes - q) * weights, axis=1)
        assert np.isclose(d[tree.nearest(q)], d.min(), rtol=1e-12)


def test_apex_and_mount_equal_the_beam_and_the_mount(ctx):
    rng = np.random.default_rng(9)
    for q in ctx.sample(rng, 50):
        apex, mount = ctx.apex_and_mount(q)
        np.testing.assert_allclose(apex, ctx.beam(q).apex, atol=1e-12)
        np.testing.assert_allclose(mount, ctx.arm_mount(q), atol=1e-12)


def _sees_plainly(ctx, q, target, alpha):
    """Goal acceptance written out: the full 100-point fraction at alpha - 0.15, then the exact fraction."""
    cone = ctx.beam(q)
    if visible_fraction(cone, target, ctx.occluder, ctx.alpha_samples) < alpha - 0.15:
        return False
    return visible_fraction_exact(cone, target, ctx.occluder) >= acceptance_threshold(alpha)


@pytest.mark.parametrize("alpha", [0.1, 0.75, 1.0])
def test_seeing_equals_sees_in_order(ctx, alpha):
    rng = np.random.default_rng(10)
    lo, hi = ctx.scene.workspace_lo, ctx.scene.workspace_hi
    total = 0
    for _ in range(25):
        target = Sphere(lo + rng.random(3) * (hi - lo), float(rng.uniform(0.05, 0.3)))
        d = rng.normal(size=3)
        apex = target.center + 1.2 * d / np.linalg.norm(d)
        aimed = ik_flashlight(ctx.robot, apex, target.center - apex, rng, 4, 4, variants="one")[:30]
        Q = np.concatenate([aimed, ctx.sample(rng, 10)])[rng.permutation(len(aimed) + 10)]
        want = [i for i, q in enumerate(Q) if _sees_plainly(ctx, q, target, alpha)]
        for limit in (1, 3, 40):
            assert ctx.seeing(Q, target, alpha, limit).tolist() == want[:limit]
        assert [i for i, q in enumerate(Q) if ctx.sees(q, target, alpha)] == want
        total += len(want)
    assert total >= 10
