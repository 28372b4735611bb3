"""VisIK (vis_ik.py) against its plain definition: every candidate of the look-at segment tested in order of
C-space distance to the seed; on the UR5 cell with targets on the shelves."""

from __future__ import annotations

import time

import numpy as np
import pytest

from vistamp_ros.planning.algorithms.vis_ik import VisIKOptions, look_at_segment, vis_ik
from vistamp_ros.robot.ik import ik_flashlight

from ..conftest import make_query
from ..test_lift import shelf_targets

ALPHA = 0.75


def _vis_ik_plainly(query, seed_q, rng, options):
    """VisIK written out: every candidate tested by ``Query.sees`` in order of C-space distance to the seed."""
    cell_world, target = query.world, query.target
    apex = cell_world.beam(seed_q).apex
    v = (target.center - apex) / np.linalg.norm(target.center - apex)
    t_near, t_far = look_at_segment(apex, target, cell_world.fov.half_angle, cell_world.fov.range)
    if t_near > t_far:
        return None
    positions = target.center - np.linspace(t_near, t_far, options.n_steps)[:, None] * v
    positions = positions[cell_world.reach.contains(positions)]
    sols = [s for p in positions
            if len(s := ik_flashlight(cell_world.robot, p, v, rng, n_base_samples=options.n_base_samples,
                                      n_roll=options.n_roll, variants="one"))]
    if not sols:
        return None
    cands = np.concatenate(sols)
    cands = cands[np.argsort(cell_world.distance(cands, seed_q[None, :]), kind="stable")[: options.max_candidates]]
    return next((q for q in cands if query.valid(q) and query.sees(q)), None)


def test_vis_ik_returns_the_nearest_seeing_solution(cell_world):
    rng = np.random.default_rng(4)
    options = VisIKOptions()
    outcomes = set()
    for k, target in enumerate(shelf_targets(rng, 25)):
        seed_q = cell_world.sample(rng, 1)[0]
        got = vis_ik(make_query(cell_world, target=target, alpha=ALPHA, seed=k), seed_q, options)
        want = _vis_ik_plainly(make_query(cell_world, target=target, alpha=ALPHA), seed_q, np.random.default_rng(k),
                               options)
        assert (got is None) == (want is None)
        if got is not None:
            np.testing.assert_array_equal(got, want)
        outcomes.add(got is None)
    assert outcomes == {True, False}


def test_look_at_segment_keeps_the_ball_in_the_cone_and_in_range():
    from vistamp_ros.geometry.primitives import Sphere

    target = Sphere(np.zeros(3), 0.1)
    t_near, t_far = look_at_segment(np.ones(3), target, np.deg2rad(5.0), 3.0)
    assert t_near == pytest.approx(0.1 / np.sin(np.deg2rad(5.0)))  # tangent cone (the authors used tan: too close)
    assert t_far == pytest.approx(2.9)


def test_vis_ik_gives_up_at_the_deadline(cell_world):
    rng = np.random.default_rng(6)
    for target in shelf_targets(rng, 10):
        seed_q = cell_world.sample(rng, 1)[0]
        if vis_ik(make_query(cell_world, target=target), seed_q) is None:
            continue
        late = make_query(cell_world, target=target, deadline=time.perf_counter() - 1.0)
        assert vis_ik(late, seed_q) is None and late.counters.ik_calls == 0
        return
    pytest.fail("no target VisIK solves: the test has nothing to check")
