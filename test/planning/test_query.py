"""Query: the per-query object. Counters, the trusted start's exact fallback, the deadline, another start."""

from __future__ import annotations

import time

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.query import Query

from .conftest import make_query, valid_states


def test_counters_count_the_work(cell_world):
    query = make_query(cell_world)
    qs = valid_states(cell_world, np.random.default_rng(1), 5)
    assert query.valid(qs[0])
    query.valid_many(qs)
    query.edge_valid(qs[0], qs[1])
    query.sees(qs[0])
    query.seeing(qs, 2)
    query.fraction(qs[0])
    c = query.counters
    assert (c.state_checks, c.edge_checks, c.fov_checks) == (6, 1, 1 + 5 + 1)
    c.add_time("x", 0.5)
    c.add_time("x", 0.25)
    assert query.counters.as_dict()["time_x"] == 0.75


def _start_only_fast_rejects(cell_world, rng):
    """A state the sphere model calls colliding but the exact meshes clear."""
    for _ in range(200):
        for q in cell_world.sample(rng, 256):
            if not cell_world.fast.state_valid(q) and cell_world.exact.state_valid(q):
                return q
    pytest.skip("no state between the tiers found")


def test_trusted_start_falls_back_to_the_exact_checker(cell_world):
    rng = np.random.default_rng(2)
    start = _start_only_fast_rejects(cell_world, rng)
    query = make_query(cell_world, start=start)
    np.testing.assert_array_equal(query.trusted_start, start)
    others = valid_states(cell_world, rng, 40)
    exact = [bool(cell_world.exact.edge_valid(start, b, cell_world.edge_resolution)) for b in others]
    assert [query.edge_valid(start, b) for b in others] == exact
    assert any(exact)  # some edges leave the trusted start
    assert not any(cell_world.fast.edge_valid(start, b, cell_world.edge_resolution) for b in others)
    assert make_query(cell_world, start=others[0]).trusted_start is None  # a start the fast tier accepts


def test_from_start_shares_the_goal_rng_deadline_and_counters(cell_world):
    qs = valid_states(cell_world, np.random.default_rng(3), 2)
    query = make_query(cell_world, start=qs[0], target=Sphere(np.ones(3), 0.1), deadline=time.perf_counter() + 60)
    other = query.from_start(qs[1], arm_window=(np.zeros(6), np.ones(6)))
    assert other.goal is query.goal and other.rng is query.rng and other.counters is query.counters
    assert other.deadline == query.deadline and other.arm_window is not None and query.arm_window is None
    np.testing.assert_array_equal(other.start, qs[1])


def test_expired_follows_the_deadline(cell_world):
    assert not make_query(cell_world, deadline=time.perf_counter() + 60).expired()
    assert make_query(cell_world, deadline=time.perf_counter() - 1e-3).expired()
    query = Query.make(cell_world, np.zeros(6), Sphere(np.zeros(3), 0.1), 0.5, np.random.default_rng(0), 0.0,
                       accept_margin=0.0)
    assert query.goal.threshold == 0.5 and query.expired()


def test_near_misses_are_kept_and_scored_exactly(cell_world):
    """Beams the 100-point pre-test passes but the exact test refuses are kept (the latest 32): a failed query's
    message reports the best of them."""
    from vistamp_ros.geometry.primitives import Cone
    from vistamp_ros.planning.query import NEAR_MISSES_KEPT
    from vistamp_ros.visibility.fov import visible_fraction_exact

    target = Sphere(np.array([0.6, 0.0, 1.4]), 0.1)
    query = make_query(cell_world, target=target, alpha=0.95)
    assert query.best_near_miss() is None
    fov = cell_world.fov
    # a beam along x whose cone covers the ball only partly at this distance: between alpha - 0.15 and alpha
    rng = np.random.default_rng(0)
    apexes, fractions = [], []
    for d in rng.uniform(0.9, 1.3, 400):
        apex = target.center - [d, 0.0, 0.0]
        f = visible_fraction_exact(Cone(apex, np.array([1.0, 0.0, 0.0]), fov), target, cell_world.occluder)
        if 0.82 < f < 0.94:
            apexes.append(apex), fractions.append(f)
    assert len(apexes) > NEAR_MISSES_KEPT
    apexes = np.array(apexes)
    axes = np.tile([1.0, 0.0, 0.0], (len(apexes), 1))
    assert len(query.seeing_beams(apexes, axes, limit=1)) == 0
    misses = query.counters.near_misses
    assert 0 < len(misses) <= NEAR_MISSES_KEPT
    kept = [visible_fraction_exact(Cone(a, x, fov), target, cell_world.occluder) for a, x in misses]
    assert query.best_near_miss() == max(kept) < query.goal.threshold
    assert query.counters.seeing_beams == 0
    # a beam that does see it is counted (a failed query says how many views it placed beside "0 goal states")
    lit = [d for d in np.linspace(1.2, 2.8, 17) if visible_fraction_exact(
        Cone(target.center - [d, 0.0, 0.0], np.array([1.0, 0.0, 0.0]), fov), target, cell_world.occluder) >= 0.99]
    assert lit
    seen = query.seeing_beams(target.center - [[lit[0], 0.0, 0.0]], np.array([[1.0, 0.0, 0.0]]), limit=1)
    assert len(seen) == 1 and query.counters.seeing_beams == 1 and query.counters.as_dict()["seeing_beams"] == 1
