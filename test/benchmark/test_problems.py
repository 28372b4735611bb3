"""Problem sets: deterministic from the seed, saved / loaded identically, radii = brute-force clearance, PRM starts
valid and outside the windows room, cell targets = enclosing sphere of two standing, non-overlapping objects."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest

from vistamp_ros.benchmark.clearance import scene_clearance
from vistamp_ros.benchmark.problems import (EXCLUDED_START_XY, MUG, PEN_HOLDER, ProblemSet, balanced_indices,
                                            generate_cell_problems, generate_sim_problems)
from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.collision.fast import FastChecker
from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


@pytest.fixture(scope="module")
def room():
    robot, scene = load_robot("ur5_mobile"), load_scene("double_room")
    return robot, scene, FastChecker(robot, scene), ExactChecker(robot, scene)


@pytest.fixture(scope="module")
def sim(room):
    robot, scene, fast, exact = room
    return generate_sim_problems(robot, scene, 24, seed=7, fast=fast, exact=exact)


def _dump(ps: ProblemSet):
    return {"meta": ps.meta, "trials": [asdict(t) for t in ps.trials]}


def test_deterministic_prefix_stable_and_seed_dependent(room, sim):
    robot, scene, fast, exact = room
    again = generate_sim_problems(robot, scene, 10, seed=7, fast=fast, exact=exact)
    assert [asdict(t) for t in again.trials] == [asdict(t) for t in sim.trials[:10]]
    other = generate_sim_problems(robot, scene, 3, seed=8, fast=fast, exact=exact)
    assert [t.center for t in other.trials] != [t.center for t in sim.trials[:3]]


def test_save_load_roundtrip(sim, tmp_path):
    path = sim.save(tmp_path / "p.json")
    loaded = ProblemSet.load(path)
    assert _dump(loaded) == _dump(sim)
    assert loaded.trials[3].target.radius == sim.trials[3].radius
    np.testing.assert_array_equal(loaded.trials[3].target.center, sim.trials[3].center)


def test_regions_groups_and_balanced_subset(room, sim):
    _robot, scene, _f, _e = room
    for t in sim.trials:
        reg = scene.target_regions[t.region]
        assert t.group == reg.group in ("window", "door")
        assert np.all(np.asarray(t.center) >= reg.lo) and np.all(np.asarray(t.center) <= reg.hi)
    idx = balanced_indices(sim, 3)
    picked = [t for t in sim.trials if t.index in idx]
    assert sorted(t.group for t in picked) == ["door"] * 3 + ["window"] * 3
    assert idx == sorted(idx)


def _brute_force_clearance(scene, p, window=0.3, h=0.002):
    """Min distance from p to points densely sampled on every obstacle surface within a cube around p."""
    best = np.inf
    lo_w, hi_w = p - window, p + window
    for lo, hi in scene.boxes:
        for axis in range(3):
            for side in (lo, hi):
                a, b = [k for k in range(3) if k != axis]
                ra = np.arange(max(lo[a], lo_w[a]), min(hi[a], hi_w[a]) + h, h)
                rb = np.arange(max(lo[b], lo_w[b]), min(hi[b], hi_w[b]) + h, h)
                if len(ra) == 0 or len(rb) == 0 or not (lo_w[axis] <= side[axis] <= hi_w[axis]):
                    continue
                A, B = np.meshgrid(np.minimum(ra, hi[a]), np.minimum(rb, hi[b]))
                pts = np.empty((A.size, 3))
                pts[:, axis], pts[:, a], pts[:, b] = side[axis], A.ravel(), B.ravel()
                best = min(best, np.linalg.norm(pts - p, axis=1).min())
    for c in scene.spheres:
        k = np.arange(200_000) + 0.5
        phi, z = np.pi * (1 + 5**0.5) * k, 1 - 2 * k / len(k)
        u = np.stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z], axis=1)
        best = min(best, np.linalg.norm(c[:3] + c[3] * u - p, axis=1).min())
    for tri in scene.all_triangles():
        s, t = np.meshgrid(np.linspace(0, 1, 300), np.linspace(0, 1, 300))
        m = (s + t) <= 1
        pts = tri[0] + s[m][:, None] * (tri[1] - tri[0]) + t[m][:, None] * (tri[2] - tri[0])
        best = min(best, np.linalg.norm(pts - p, axis=1).min())
    return best


def test_radius_equals_brute_force_clearance(room, sim):
    _robot, scene, _f, _e = room
    for t in sim.trials[:12]:
        c = np.asarray(t.center)
        brute = _brute_force_clearance(scene, c)
        assert t.clearance == pytest.approx(brute, abs=2e-3)
        assert t.radius == pytest.approx(min(t.clearance, sim.meta["radius_cap"]))
        assert t.radius >= sim.meta["radius_floor"]


def test_clearance_to_balls_and_mesh_triangles():
    scene = load_scene("tiny")
    rng = np.random.default_rng(3)
    ball = scene.spheres[0]
    mesh_c = scene.meshes[0].vertices.mean(axis=0)
    pts = [ball[:3] + (ball[3] + rng.uniform(0.01, 0.2)) * v / np.linalg.norm(v) for v in rng.normal(size=(3, 3))]
    pts += [mesh_c + rng.uniform(-0.4, 0.4, 3) + [0, 0, 0.3] for _ in range(3)]
    for p in pts:
        assert scene_clearance(scene, p[None])[0] == pytest.approx(_brute_force_clearance(scene, p), abs=2e-3)


def test_prm_starts_valid_and_outside_windows_room(room, sim):
    _robot, _scene, fast, exact = room
    (xlo, ylo), (xhi, yhi) = EXCLUDED_START_XY["double_room"]
    starts = np.array([t.start_prm for t in sim.trials])
    assert np.all(fast.states_valid(starts))
    assert all(exact.state_valid(q) for q in starts)
    inside = (starts[:, 0] >= xlo) & (starts[:, 0] <= xhi) & (starts[:, 1] >= ylo) & (starts[:, 1] <= yhi)
    assert not inside.any()
    assert len({tuple(q) for q in starts}) == len(starts)  # random, one per trial
    corridor = load_scene("double_room").start_states["corridor"].q
    assert all(np.array_equal(t.start_rrt, corridor) for t in sim.trials)


def test_cell_pairs_stand_on_their_surface_and_sphere_encloses_them():
    robot, scene = load_robot("ur5_fixed"), load_scene("ur5_cell")
    ps = generate_cell_problems(robot, scene, 8, seed=1)
    home = scene.start_states["home"].q
    assert _dump(ps) == _dump(generate_cell_problems(robot, scene, 8, seed=1))
    for t in ps.trials:
        reg = scene.target_regions[t.region]
        boxes = [np.array([o["lo"], o["hi"]]) for o in t.objects]
        assert [o["name"] for o in t.objects] == [MUG[0], PEN_HOLDER[0]]
        for b, (_n, size) in zip(boxes, (MUG, PEN_HOLDER)):
            np.testing.assert_allclose(b[1] - b[0], size, atol=1e-12)
            assert b[0][2] == pytest.approx(reg.lo[2])
            assert np.all(b[0][:2] >= reg.lo[:2] - 1e-12) and np.all(b[1][:2] <= reg.hi[:2] + 1e-12)
        a, b = boxes
        assert np.linalg.norm(a.mean(axis=0)[:2] - b.mean(axis=0)[:2]) <= ps.meta["max_gap"]
        assert np.any((a[1] <= b[0]) | (b[1] <= a[0]))  # separated along some axis
        corners = np.array([[bx[i][0], bx[j][1], bx[k][2]] for bx in boxes for i in (0, 1) for j in (0, 1)
                            for k in (0, 1)])
        ref = minimum_enclosing_sphere(corners)
        np.testing.assert_allclose(t.center, ref.center, atol=1e-9)
        assert t.radius == pytest.approx(ref.radius)
        assert np.all(np.linalg.norm(corners - t.center, axis=1) <= t.radius + 1e-9)
        assert np.array_equal(t.start_rrt, home) and np.array_equal(t.start_prm, home)
