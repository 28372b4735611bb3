"""The exact tier's clearance tables: the distance bound they rest on holds, and the checker answers exactly as it
does without them, on random states and at the pair's contact boundary."""

import coal
import numpy as np
import pytest

from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.robot.kinematics import link_poses_batch
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


@pytest.fixture(scope="module", params=[("ur5_mobile", "double_room"), ("ur5_fixed", "ur5_cell")], ids=["mobile", "fixed"])
def world(request):
    robot, scene = load_robot(request.param[0]), load_scene(request.param[1])
    return robot, scene, ExactChecker(robot, scene), ExactChecker(robot, scene, clearance_cells=0)


def _forearm_wrist2(robot, exact):
    names = list(robot.link_names)
    p = [i for i, (a, b) in enumerate(exact._pairs) if {names[a], names[b]} == {"forearm_link", "wrist_2_link"}]
    assert p and p[0] in exact.clearance, "the forearm - wrist 2 pair must have a table (two wrist joints apart)"
    return p[0], exact.clearance[p[0]]


def _distance(exact, q, a, b):
    P = link_poses_batch(exact.robot, q[None])[0]
    tf = [coal.Transform3s(np.ascontiguousarray(P[k, :3, :3]), np.ascontiguousarray(P[k, :3, 3])) for k in (a, b)]
    return coal.distance(exact.link_geoms[a], tf[0], exact.link_geoms[b], tf[1], coal.DistanceRequest(),
                         coal.DistanceResult())


def test_tables_cover_the_two_joint_pairs_only(world):
    robot, _, exact, plain = world
    assert plain.clearance == {}
    frames, qidx = np.asarray(robot.link_frame), np.asarray(robot.chain_qidx)
    for p, (a, b) in enumerate(exact._pairs):
        lo, hi = sorted((frames[a], frames[b]))
        assert (p in exact.clearance) == (int(np.count_nonzero(qidx[lo:hi] >= 0)) == 2)


def test_distance_moves_no_faster_than_the_bound(world):
    """|d(q) - d(centre)| <= |e1| r1 + |e2| r2 for states spread over the cells, the inequality every certificate
    rests on (random joints elsewhere: the pair's relative pose must not depend on them)."""
    robot, _, exact, _ = world
    p, table = _forearm_wrist2(robot, exact)
    a, b = exact._pairs[p]
    rng = np.random.default_rng(4)
    Q = rng.uniform(robot.lower, robot.upper, (150, robot.dof))
    k1, e1 = table._cells(Q[:, table.q1])
    k2, e2 = table._cells(Q[:, table.q2])
    assert np.all(e1 <= table.h / 2 + 1e-12) and np.all(e2 <= table.h / 2 + 1e-12)
    table.certified(Q)  # fills the cells
    centre = table.table[k1, k2]
    for q, dc, bound in zip(Q, centre, e1 * table.r1 + e2 * table.r2):
        d = _distance(exact, q, a, b)
        if d > 0 and dc > 0:  # coal reports penetration as <= 0 without a depth: only separated states compare
            assert abs(d - dc) <= bound + 1e-9


def test_certified_states_are_apart_and_contacts_are_not_certified(world):
    """Sample the two wrist joints densely around the pair's contacts: every certified state is apart on the
    meshes, and some states really collide (so the table is exercised at its edge)."""
    robot, _, exact, _ = world
    p, table = _forearm_wrist2(robot, exact)
    a, b = exact._pairs[p]
    rng = np.random.default_rng(9)
    Q = np.tile(np.clip(np.zeros(robot.dof), robot.lower, robot.upper), (3000, 1))
    Q[:, table.q1] = rng.uniform(-np.pi, np.pi, 3000)
    Q[:, table.q2] = rng.uniform(-np.pi, np.pi, 3000)
    cert = table.certified(Q)
    P = link_poses_batch(robot, Q)
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    hits = 0
    for n in range(len(Q)):
        ta = coal.Transform3s(np.ascontiguousarray(P[n, a, :3, :3]), np.ascontiguousarray(P[n, a, :3, 3]))
        tb = coal.Transform3s(np.ascontiguousarray(P[n, b, :3, :3]), np.ascontiguousarray(P[n, b, :3, 3]))
        res.clear()
        hit = coal.collide(exact.link_geoms[a], ta, exact.link_geoms[b], tb, req, res) > 0
        hits += hit
        assert not (hit and cert[n])
    assert hits > 10 and 0.5 < cert.mean() < 1.0


def test_checker_answers_as_without_tables(world):
    """states_valid and first_invalid_segment with and without tables, on random states, near-contact wrist
    motions and paths through them."""
    robot, _, exact, plain = world
    p, table = _forearm_wrist2(robot, exact)
    rng = np.random.default_rng(2)
    Q = rng.uniform(robot.lower, robot.upper, (1500, robot.dof))
    if robot.n_base:
        Q[:, :2] = rng.uniform(-2.25, 2.25, (1500, 2))
    np.testing.assert_array_equal(exact.states_valid(Q), plain.states_valid(Q))
    # the wrist pair's own contacts: sweep wrist 1 and 2 with the rest of a free state held
    free = Q[plain.states_valid(Q)]
    W = np.repeat(free[:20], 150, axis=0)
    W[:, table.q1] = rng.uniform(-np.pi, np.pi, len(W))
    W[:, table.q2] = rng.uniform(-np.pi, np.pi, len(W))
    a, b = exact.states_valid(W), plain.states_valid(W)
    np.testing.assert_array_equal(a, b)
    assert 0 < np.count_nonzero(~b) < len(b)
    found = []
    for k in range(40):
        path = np.repeat(free[k:k + 1], 4, axis=0)
        path[1:, table.q1] += rng.uniform(-3, 3, 3)
        path[1:, table.q2] += rng.uniform(-3, 3, 3)
        path = np.clip(path, robot.lower, robot.upper)
        found.append(exact.first_invalid_segment(path))
        assert found[-1] == plain.first_invalid_segment(path)
    assert -1 in found and len(set(found)) > 2  # free paths and paths failing at different segments


def test_full_tables_are_cached_per_model_and_match_the_lazy_fill(world, tmp_path, monkeypatch):
    """A precomputed table is stored once, loaded without a distance call, equals the lazily filled one cell by
    cell, and a changed mesh gets a file of its own (small grids keep this cheap)."""
    from vistamp_ros.collision.clearance import clearance_tables

    monkeypatch.setenv("VISTAMP_CACHE_DIR", str(tmp_path))
    robot, _, exact, _ = world
    p, _ = _forearm_wrist2(robot, exact)
    pairs, meshes = exact._pairs[[p]], list(robot.link_meshes)
    built = clearance_tables(robot, pairs, exact.link_geoms, meshes, cells=12)[0]
    assert built.n_computed == 144 and len(list(tmp_path.glob("clearance-*.npy"))) == 1
    loaded = clearance_tables(robot, pairs, exact.link_geoms, meshes, cells=12)[0]
    assert loaded.n_computed == 0
    lazy = clearance_tables(robot, pairs, exact.link_geoms, meshes, cells=12, precompute=False)[0]
    assert np.isnan(lazy.table).all()
    k = np.arange(144)
    Q = np.zeros((144, robot.dof))
    Q[:, lazy.q1], Q[:, lazy.q2] = (k // 12) * lazy.h, (k % 12) * lazy.h
    lazy.certified(Q)
    np.testing.assert_array_equal(lazy.table, loaded.table)
    np.testing.assert_array_equal(built.table, loaded.table)
    b = pairs[0, 1]
    meshes[b] = (np.asarray(meshes[b][0]) * 1.01, meshes[b][1])
    clearance_tables(robot, pairs, exact.link_geoms, meshes, cells=12)
    assert len(list(tmp_path.glob("clearance-*.npy"))) == 2
