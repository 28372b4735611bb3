"""Goal lifting (lift.py) and VisIK (vis_ik.py) decide visibility once per beam position: checked here against
the plain per-state definitions, on the UR5 cell (fixed arm, real meshes) with targets on the shelves."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.vis_ik import VisIKOptions, look_at_segment, vis_ik
from vistamp_ros.robot.ik import ik_flashlight
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

ALPHA = 0.75


@pytest.fixture(scope="module")
def ctx():
    return PlanningContext(load_robot("ur5_fixed"), load_scene("ur5_cell"))


def _targets(ctx, rng, n):
    """Balls in front of the arm, at shelf and table heights, some behind clutter."""
    out = []
    while len(out) < n:
        c = np.array([rng.uniform(-0.7, 0.7), rng.uniform(0.3, 0.8), rng.uniform(0.0, 0.9)])
        out.append(Sphere(c, float(rng.uniform(0.03, 0.08))))
    return out


def _positions(ctx, target, rng, n):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    return target.center + rng.uniform(0.35, 0.9, (n, 1)) * d


def test_beam_of_a_position_is_the_beam_of_every_solution(ctx):
    """The claim both solvers rest on: IK solutions of (p, v) put the beam apex at p along v."""
    rng = np.random.default_rng(1)
    n = 0
    for target in _targets(ctx, rng, 10):
        for p in _positions(ctx, target, rng, 6):
            v = (target.center - p) / np.linalg.norm(target.center - p)
            sols = ik_flashlight(ctx.robot, p, v, rng, n_roll=4, variants="one")
            for q in sols:
                cone = ctx.beam(q)
                np.testing.assert_allclose(cone.apex, p, atol=1e-9)
                np.testing.assert_allclose(cone.axis / np.linalg.norm(cone.axis), v, atol=1e-9)
                n += 1
    assert n > 50


def test_lift_keeps_exactly_the_seeing_solutions_of_seeing_positions(ctx):
    """Goals are valid states that ``ctx.sees``; a position whose beam fails yields no state that sees, and
    costs no IK call."""
    rng = np.random.default_rng(2)
    opts = LiftOptions(stop_after_goals=0)
    n_goals = n_blind = 0
    for target in _targets(ctx, rng, 12):
        positions = _positions(ctx, target, rng, 8)
        ctx.counters = type(ctx.counters)()
        goals = lift_positions(ctx, positions, target, ALPHA, np.random.default_rng(3), opts)
        for q in goals:
            assert ctx.valid(q) and ctx.sees(q, target, ALPHA)
        seeing_positions = 0
        for p in positions:
            v = (target.center - p) / np.linalg.norm(target.center - p)
            if ctx.beam_sees(p, v, target, ALPHA):
                seeing_positions += 1
                continue
            sols = ik_flashlight(ctx.robot, p, v, rng, n_roll=opts.n_roll, variants="one")
            free = sols[ctx.valid_many(sols)] if len(sols) else sols
            assert not any(ctx.sees(q, target, ALPHA) for q in free)
            n_blind += 1
        assert ctx.counters.ik_calls == seeing_positions
        n_goals += len(goals)
    assert n_goals > 0 and n_blind > 0


def _vis_ik_plainly(ctx, seed_q, target, rng, options):
    """VisIK written out: every candidate tested by ``ctx.sees`` in order of C-space distance to the seed."""
    apex = ctx.beam(seed_q).apex
    v = (target.center - apex) / np.linalg.norm(target.center - apex)
    t_near, t_far = look_at_segment(apex, target, ctx.fov.half_angle, ctx.fov.range)
    if t_near > t_far:
        return None
    positions = target.center - np.linspace(t_near, t_far, options.n_steps)[:, None] * v
    positions = positions[ctx.reach().contains(positions)]
    sols = [s for p in positions
            if len(s := ik_flashlight(ctx.robot, p, v, rng, n_base_samples=options.n_base_samples,
                                      n_roll=options.n_roll, variants="one"))]
    if not sols:
        return None
    cands = np.concatenate(sols)
    cands = cands[np.argsort(ctx.distance(cands, seed_q[None, :]), kind="stable")[: options.max_candidates]]
    return next((q for q in cands if ctx.valid(q) and ctx.sees(q, target, ALPHA)), None)


def test_vis_ik_returns_the_nearest_seeing_solution(ctx):
    rng = np.random.default_rng(4)
    options = VisIKOptions()
    outcomes = set()
    for k, target in enumerate(_targets(ctx, rng, 25)):
        seed_q = ctx.sample(rng, 1)[0]
        got = vis_ik(ctx, seed_q, target, ALPHA, np.random.default_rng(k), options)
        want = _vis_ik_plainly(ctx, seed_q, target, np.random.default_rng(k), options)
        assert (got is None) == (want is None)
        if got is not None:
            np.testing.assert_array_equal(got, want)
        outcomes.add(got is None)
    assert outcomes == {True, False}
