"""Goal lifting (lift.py) decides visibility once per beam position: checked here against the plain per-state
definitions, on the UR5 cell (fixed arm, real meshes) with targets on the shelves."""

from __future__ import annotations

import math
import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.robot.ik import ik_flashlight

from .conftest import make_query

ALPHA = 0.75


def shelf_targets(rng, n):
    """Balls in front of the arm, at shelf and table heights, some behind clutter."""
    out = []
    while len(out) < n:
        c = np.array([rng.uniform(-0.7, 0.7), rng.uniform(0.3, 0.8), rng.uniform(0.0, 0.9)])
        out.append(Sphere(c, float(rng.uniform(0.03, 0.08))))
    return out


def positions_around(target, rng, n):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    return target.center + rng.uniform(0.35, 0.9, (n, 1)) * d


def test_beam_of_a_position_is_the_beam_of_every_solution(cell_world):
    """The claim lifting and VisIK rest on: IK solutions of (p, v) put the beam apex at p along v."""
    rng = np.random.default_rng(1)
    n = 0
    for target in shelf_targets(rng, 10):
        for p in positions_around(target, rng, 6):
            v = (target.center - p) / np.linalg.norm(target.center - p)
            sols = ik_flashlight(cell_world.robot, p, v, rng, n_roll=4, variants="one")
            for q in sols:
                cone = cell_world.beam(q)
                np.testing.assert_allclose(cone.apex, p, atol=1e-9)
                np.testing.assert_allclose(cone.axis / np.linalg.norm(cone.axis), v, atol=1e-9)
                n += 1
    assert n > 50


def test_lift_keeps_exactly_the_seeing_solutions_of_seeing_positions(cell_world):
    """Goals are valid states that ``Query.sees``; a position whose beam fails yields no state that sees, and
    costs no IK call."""
    rng = np.random.default_rng(2)
    opts = LiftOptions(stop_after_goals=0)
    n_goals = n_blind = 0
    for target in shelf_targets(rng, 12):
        positions = positions_around(target, rng, 8)
        query = make_query(cell_world, target=target, alpha=ALPHA, seed=3)
        goals = lift_positions(query, positions, opts)
        for q in goals:
            assert query.valid(q) and query.sees(q)
        seeing_positions = 0
        for p in positions:
            v = (target.center - p) / np.linalg.norm(target.center - p)
            if query.beam_sees(p, v):
                seeing_positions += 1
                continue
            sols = ik_flashlight(cell_world.robot, p, v, rng, n_roll=opts.n_roll, variants="one")
            free = sols[query.valid_many(sols)] if len(sols) else sols
            assert not any(query.sees(q) for q in free)
            n_blind += 1
        assert query.counters.ik_calls == seeing_positions
        n_goals += len(goals)
    assert n_goals > 0 and n_blind > 0


def test_lift_stops_at_the_deadline(cell_world):
    rng = np.random.default_rng(5)
    target = shelf_targets(rng, 1)[0]
    positions = positions_around(target, rng, 40)
    late = make_query(cell_world, target=target, deadline=time.perf_counter() - 1.0)
    assert len(lift_positions(late, positions, LiftOptions(stop_after_goals=0))) == 0
    assert late.counters.ik_calls == 0
    on_time = make_query(cell_world, target=target, deadline=math.inf)
    lift_positions(on_time, positions, LiftOptions(stop_after_goals=0))
    assert on_time.counters.ik_calls > 0
