"""The cheap prefilters in front of the exact tests: they may only skip work, never change a verdict.

* exact tier: the oriented-box separating-axis test (``exact._obbs_apart``) against coal on the same boxes; the
  fused link-box / workspace kernel against plain numpy; whole ``ExactChecker`` verdicts against coal called on
  every (link, object) and listed self pair with no prefilter and no clearance table;
* fast tier: the per-link bounding-ball skip against a numpy brute force over every cover ball.
"""

import coal
import numpy as np
import pytest

from vistamp_ros.collision.exact import ExactChecker, _boxes_in_workspace, _obbs_apart, _tf
from vistamp_ros.collision.fast import FastChecker
from vistamp_ros.robot.kinematics import link_poses_batch
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


@pytest.fixture(scope="module")
def cell():
    robot, scene = load_robot("ur5_fixed"), load_scene("ur5_cell")
    return robot, scene


def _rotation(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_oriented_box_test_agrees_with_coal():
    rng = np.random.default_rng(3)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    apart_seen = touching_seen = 0
    for _ in range(3000):
        ha, hb = rng.uniform(0.01, 0.3, 3), rng.uniform(0.01, 0.3, 3)
        Ra, Rb = _rotation(rng), (_rotation(rng) if rng.random() < 0.8 else np.eye(3))
        ca, cb = rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.5, 0.5, 3)
        res.clear()
        d = coal.distance(coal.Box(*(2 * ha)), coal.Transform3s(Ra, ca), coal.Box(*(2 * hb)),
                          coal.Transform3s(Rb, cb), req, res)
        apart = _obbs_apart(Ra, ca, ha, Rb, cb, hb)
        if d <= 0.0:
            assert not apart, "boxes in contact were called apart"
            touching_seen += 1
        elif d > 1e-6:  # for boxes the 15 axes are exact: disjoint boxes have a separating axis among them
            assert apart, f"boxes {d:.2e} m apart were not separated"
            apart_seen += 1
    assert apart_seen > 300 and touching_seen > 300


def test_link_boxes_and_workspace_kernel_matches_numpy(cell):
    robot, scene = cell
    exact = ExactChecker(robot, scene)
    rng = np.random.default_rng(4)
    P = np.ascontiguousarray(link_poses_batch(robot, rng.uniform(robot.lower, robot.upper, (400, robot.dof))))
    ws_lo, ws_hi = np.array([-0.6, -0.7, 0.05]), np.array([0.7, 0.6, 1.1])  # tight: many states poke out
    lo, hi, c, ok, all_lo, all_hi = _boxes_in_workspace(P, exact._lc, exact._lh, exact._has_geom,
                                                         exact._hull_pts, exact._hull_start, ws_lo, ws_hi,
                                                         exact.floor_exempt)
    R, t = P[:, :, :3, :3], P[:, :, :3, 3]
    c_ref = np.einsum("nlij,lj->nli", R, exact._lc) + t
    h_ref = np.einsum("nlij,lj->nli", np.abs(R), exact._lh)
    np.testing.assert_allclose(c, c_ref, atol=1e-12)
    np.testing.assert_allclose(lo, c_ref - h_ref, atol=1e-12)
    np.testing.assert_allclose(hi, c_ref + h_ref, atol=1e-12)
    g = exact._has_geom
    np.testing.assert_allclose(all_lo, (c_ref - h_ref)[:, g].min(axis=(0, 1)), atol=1e-12)
    np.testing.assert_allclose(all_hi, (c_ref + h_ref)[:, g].max(axis=(0, 1)), atol=1e-12)
    ok_ref = np.ones(len(P), dtype=bool)
    for lk in range(P.shape[1]):
        hull = exact._hull_pts[exact._hull_start[lk]:exact._hull_start[lk + 1]]
        if not len(hull):
            continue
        w = np.einsum("nij,vj->nvi", R[:, lk], hull) + t[:, lk, None, :]
        floor = -np.inf if exact.floor_exempt[lk] else ws_lo[2]
        ok_ref &= np.all((w <= ws_hi) & (w[..., :2] >= ws_lo[:2]).all(-1, keepdims=True) & (w[..., 2:] >= floor),
                         axis=(1, 2))
    np.testing.assert_array_equal(ok, ok_ref)
    assert 0.1 < ok.mean() < 0.9


def _coal_everywhere(exact, robot, Q):
    """Verdicts of coal on every (link, object) and every listed self pair, plus the hull workspace test."""
    P = link_poses_batch(robot, Q)
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    out = exact._link_boxes(P)[3]  # the workspace part, checked against numpy above
    for n in range(len(Q)):
        if not out[n]:
            continue
        for lk, g in enumerate(exact.link_geoms):
            if g is None:
                continue
            for og, otf in zip(exact.obj_geoms, exact.obj_tfs):
                res.clear()
                if coal.collide(g, _tf(P[n, lk]), og, otf, req, res):
                    out[n] = False
        for a, b in exact._pairs:
            if exact.link_geoms[a] is None or exact.link_geoms[b] is None:
                continue
            res.clear()
            if coal.collide(exact.link_geoms[a], _tf(P[n, a]), exact.link_geoms[b], _tf(P[n, b]), req, res):
                out[n] = False
    return out


def test_exact_verdicts_equal_coal_without_prefilters(cell):
    robot, scene = cell
    exact = ExactChecker(robot, scene, clearance_cells=0)  # no clearance tables: only the box prefilters skip work
    rng = np.random.default_rng(5)
    Q = rng.uniform(robot.lower, robot.upper, (300, robot.dof))
    Q[150:, 1] = rng.uniform(-np.pi, 0.0, 150)  # upper arm raised: the arm meets shelves rather than the floor
    got = exact.states_valid(Q)
    np.testing.assert_array_equal(got, _coal_everywhere(exact, robot, Q))
    assert 0.1 < got.mean() < 0.9


def test_fast_link_ball_skip_matches_brute_force(cell):
    """Environment part of the fast tier (no self pairs) against every cover ball vs every box and the workspace."""
    robot, scene = cell
    fast = FastChecker(robot, scene, self_collision=False)
    r = fast._robot
    assert len(r["rbox_c"]) == 0 and len(scene.spheres) == 0 and len(scene.meshes) == 0  # balls vs boxes only
    rng = np.random.default_rng(6)
    Q = rng.uniform(robot.lower, robot.upper, (3000, robot.dof))
    Q[1500:, 1] = rng.uniform(-np.pi, 0.0, 1500)
    P = link_poses_batch(robot, Q)
    owner = np.repeat(np.arange(len(r["link_start"]) - 1), np.diff(r["link_start"]))
    sph = r["sph"]
    Ps = P[:, owner]
    centres = np.einsum("nsij,sj->nsi", Ps[:, :, :3, :3], sph[:, :3]) + Ps[:, :, :3, 3]
    rad = sph[:, 3]
    lo, hi = np.asarray(scene.workspace_lo), np.asarray(scene.workspace_hi)
    inside = np.all(centres + rad[:, None] <= hi, axis=2) & np.all(centres[..., :2] - rad[:, None] >= lo[:2], axis=2)
    inside &= ~r["floor"] | (centres[..., 2] - rad >= lo[2])
    boxes = np.asarray(scene.boxes).reshape(-1, 2, 3)
    gap = np.maximum(0.0, np.maximum(boxes[None, None, :, 0] - centres[:, :, None],
                                     centres[:, :, None] - boxes[None, None, :, 1]))
    touch = np.any(np.sum(gap * gap, axis=3) <= rad[None, :, None] ** 2, axis=2)
    expect = np.all(inside & ~touch, axis=1)
    np.testing.assert_array_equal(fast.states_valid(Q), expect)
    assert 0.1 < expect.mean() < 0.9
